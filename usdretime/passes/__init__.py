"""A root's stack of timing passes: its record, locks and journal, bake, layer export."""
