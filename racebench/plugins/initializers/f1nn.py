"""``f1nn``: the learned raceline initializer (a thin adapter over :mod:`racebench.f1nn`).

On a dataset track it uses the cross-validation checkpoint that held the track out; elsewhere
the all-tracks checkpoint shipped in the package. ``describe_last()`` reports the checkpoint,
variant and fold of the last line for the run's row (``seed_<key>`` columns).
"""

from __future__ import annotations

from racebench import hookimpl
from racebench.f1nn import DEFAULT_VARIANT, VARIANTS, predict_line
from racebench.options import Option, defaults
from racebench.raceline import Raceline


class F1nnInitializer:
    name = "f1nn"
    description = "F1-NN: learned expert-like line from track geometry (TCN + attention, leave-track-out checkpoints)"
    options = (
        Option("variant", str, DEFAULT_VARIANT, "study | residual (d_expert − d_mc on top of the mc line)",
               choices=VARIANTS),
        Option("checkpoint", str, "auto",
               "checkpoint file or 'auto' (held-out fold for dataset tracks, all-tracks elsewhere)"),
    )

    def __init__(self):
        self._last: dict[str, str | float] = {}

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle, options: dict | None = None) -> Raceline:
        """Raises InputError for an unusable checkpoint or one that trained on ``track``."""
        opts = {**defaults(self.options), **(options or {})}
        self._last = {}
        line = predict_line(track, vehicle.optimization_width_m, opts["variant"], opts["checkpoint"])
        self._last = {"checkpoint": line.checkpoint, "variant": line.variant, "fold": line.fold,
                      "scale": line.scale, "mc_time_s": line.mc_time_s}
        return Raceline(track, line.d_m)

    def describe_last(self) -> dict[str, str | float]:
        """{"checkpoint", "variant", "fold", "scale", "mc_time_s"} of the last ``generate``."""
        return dict(self._last)


@hookimpl
def racebench_initializers():
    return [F1nnInitializer()]
