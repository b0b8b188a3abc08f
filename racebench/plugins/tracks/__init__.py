"""Built-in tracks plugins."""
