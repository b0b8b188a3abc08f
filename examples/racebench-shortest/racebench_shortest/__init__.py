"""Example third-party racebench plugin (see plugin.py)."""
