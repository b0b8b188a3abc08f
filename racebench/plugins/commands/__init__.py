"""Built-in command plugins: click commands that live beside their library."""
