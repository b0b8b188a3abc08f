"""``f1nn``: the learned raceline initializer (a thin adapter over :mod:`racebench.f1nn`).

On a dataset track it uses the cross-validation checkpoint that held the track out; elsewhere
the all-tracks checkpoint shipped in the package. The line's ``info`` (checkpoint, variant,
fold, scale, mc time) goes into the run's row as ``seed_*`` columns. torch is imported by the
first :meth:`F1nnInitializer.generate`, not by registering the plugin.
"""

from __future__ import annotations

from racebench import hookimpl
from racebench.f1nn import DEFAULT_VARIANT, VARIANTS
from racebench.options import Option
from racebench.raceline import Raceline


class F1nnInitializer:
    name = "f1nn"
    description = "F1-NN: learned expert-like line from track geometry (leave-track-out checkpoints)"
    options = (
        Option("variant", str, DEFAULT_VARIANT,
               "direct (default: the whole lap in one pass, no mc line) | study (autoregressive) | "
               "residual (d_expert − d_mc on top of the mc line)", choices=VARIANTS),
        Option("checkpoint", str, "auto",
               "checkpoint file or 'auto' (held-out fold for dataset tracks, all-tracks elsewhere)"),
    )

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle, options) -> Raceline:
        """Raises InputError for an unusable checkpoint or one that trained on ``track``."""
        from racebench.f1nn.api import predict_line  # torch: only when a line is predicted

        line = predict_line(track, vehicle.optimization_width_m, options["variant"], options["checkpoint"])
        return Raceline(track, line.d_m, info={"checkpoint": line.checkpoint, "variant": line.variant,
                                               "fold": line.fold, "scale": line.scale, "mc_time_s": line.mc_time_s})


@hookimpl
def racebench_initializers():
    return [F1nnInitializer()]
