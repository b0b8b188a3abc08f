"""Named argument sets of ``bench run`` (``--preset NAME``); an argument given on the command
line overrides the preset's."""

from __future__ import annotations

import os

STUDY_TRACKS = ("Austin", "Budapest", "Catalunya", "Melbourne", "MexicoCity", "Montreal", "Monza", "Sakhir",
                "SaoPaulo", "Shanghai", "Silverstone", "Spa", "Spielberg")
"""The 13 circuits of the study: the TUM database's circuits with Formula 1 race telemetry,
i.e. every track with an expert line."""

PRESETS: dict[str, dict] = {
    "study": {
        "inits": "cl,mc,f1nn,gt",
        "solvers": "mintime",
        "tracks": ",".join(f"tum:{t}" for t in STUDY_TRACKS),
        "vehicles": "f1",
        "seed_mode": "geometry,full",
        "workers": max(1, os.cpu_count() or 1),
        "options": {"mintime.step_m": "6"},
    },
}
"""``study``: the paper's benchmark (Table II): four seeds into ``mintime`` on the 13 circuits
with the ``f1`` car, both seed modes, identical solver settings (a 6 m collocation step, so the
104 solves take about an hour on 2 cores; ``-o mintime.step_m=3`` for the default grid; a given
``--step`` replaces it, as the run's grid), one
worker per core. ``f1nn`` always uses the checkpoint that held the track out (its ``auto``
checkpoint). ``options`` are ``-o`` pairs; those given on the command line win."""
