"""Minimum-time optimal control (Christ et al. 2021, constant friction) with CasADi and IPOPT.

Modules, one job each: :mod:`model` (vehicle equations), :mod:`collocation` (Legendre
coefficients), :mod:`nlp` (transcription and IPOPT), :mod:`sparse_map` (derivatives mapped over
intervals), :mod:`seed` (initial points), :mod:`solve` (one run), :mod:`verify` (fine-grid
re-evaluation), :mod:`diagnose` (failure sentences), :mod:`config` (options). The solver plugin
is :mod:`racebench.plugins.solvers.mintime`.
"""
