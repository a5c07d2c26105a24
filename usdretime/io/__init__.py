"""Files that appear whole or not at all (stdlib only): atomic writes, temporaries, writability."""
