"""The choices of the dataset build's options, in a module with no dependencies.

``bench dataset build`` defines its click options from these, so listing or helping the command
needs neither scipy nor pandas; the modules that use them (:mod:`~racebench.dataset.cleaning`,
:mod:`~racebench.dataset.registration`, :mod:`~racebench.dataset.build`) import them from here.
"""

KEEP_MODES = ("raw", "all")
"""raw: a lap's raw position fixes only; all: also the source's interpolated points."""
SCALE_MODES = ("free", "fixed")
"""free: estimate the telemetry's scale; fixed: use the source's units."""
LOSSES = ("centerline", "corridor")
"""Registration losses: distance to the reference line, or distance outside the corridor."""
LOSS_CHOICES = ("auto", *LOSSES)
"""auto: register with both losses and keep the one with the smaller border residual."""
