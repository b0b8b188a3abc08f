"""F1-NN: a learned raceline initializer (the study's network), trained on the expert dataset.

A library package: it imports racebench's core (tracks, the mc line, the dataset files) but never
the harness or the plugins. Modules, one job each:

``features``    per-sample inputs on the 2.0 m grid, domain scaling, windows
``model``       the network (TCN encoders, fusion, attention, MLP) and the loss
``lapnet``      the ``direct`` variant's network: the whole lap in one convolutional pass
``fast``        the decode step rearranged for fast inference (same numbers)
``data``        dataset tracks → training laps (expert line, mc line)
``config``      what decides a training run (plain data: no torch)
``train``       one training run (seeded, deterministic on CPU)
``crossval``    leave-3-tracks-out folds, scoring against the expert line
``checkpoint``  checkpoint files with checked metadata
``inference``   prediction of a whole lap (autoregressive, or the direct pass)
``select``      the leave-track-out rule: which checkpoint may predict a track
``api``         :func:`predict_line`: all of the above in one call
``cli``         ``bench train``

See docs/f1nn.md. Importing the package is light (no torch): :func:`predict_line` and
:class:`F1nnLine` are loaded on first use (PEP 562), so a plugin can name the variants cheaply.
"""

from racebench.f1nn.features import DEFAULT_VARIANT, VARIANTS

_LAZY = {"F1nnLine": "racebench.f1nn.api", "predict_line": "racebench.f1nn.api"}


def __getattr__(name: str):
    """``predict_line`` and ``F1nnLine`` from :mod:`racebench.f1nn.api`, imported when first asked for."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["DEFAULT_VARIANT", "F1nnLine", "VARIANTS", "predict_line"]
