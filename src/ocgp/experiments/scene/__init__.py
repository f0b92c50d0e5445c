"""Planning scenes: the scene type, the built-in families, scene files and their checks."""
