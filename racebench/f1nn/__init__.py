"""F1-NN: a learned raceline initializer (the study's network), trained on the expert dataset.

A library package: it imports racebench's core (tracks, the mc line, the dataset files) but never
the harness or the plugins. Modules, one job each:

``features``    per-sample inputs on the 2.0 m grid, domain scaling, windows
``model``       the network (TCN encoders, fusion, attention, MLP) and the loss
``fast``        the decode step rearranged for fast inference (same numbers)
``data``        dataset tracks → training laps (expert line, mc line)
``train``       one training run (seeded, deterministic on CPU)
``crossval``    leave-3-tracks-out folds, scoring against the expert line
``checkpoint``  checkpoint files with checked metadata
``inference``   autoregressive prediction of a whole lap
``select``      the leave-track-out rule: which checkpoint may predict a track
``api``         :func:`predict_line`: all of the above in one call
``cli``         ``bench train``

See docs/f1nn.md.
"""

from racebench.f1nn.api import DEFAULT_VARIANT, F1nnLine, predict_line
from racebench.f1nn.features import VARIANTS

__all__ = ["DEFAULT_VARIANT", "F1nnLine", "VARIANTS", "predict_line"]
