"""Built-in shots made by code, each with a sketch that plays the performer's part."""
