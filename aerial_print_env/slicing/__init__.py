"""slicing stage."""
