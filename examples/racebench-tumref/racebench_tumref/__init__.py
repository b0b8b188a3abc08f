"""racebench solver plugin: TUM opt_mintime from a user's checkout, seeded by racebench (see plugin.py)."""
