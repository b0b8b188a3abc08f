"""Built-in vehicles plugins."""
