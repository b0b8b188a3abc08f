"""Built-in plugins. Each module here is a plugin, registered exactly like a third-party one."""
