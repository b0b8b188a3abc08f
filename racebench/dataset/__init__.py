"""The Formula 1 expert-raceline dataset: from raw telemetry to d(s) on TUM tracks.

Pipeline (one module per step): :mod:`sources` (where laps come from, pluggable through the
``racebench_telemetry_sources`` hook; data model in :mod:`model`) → :mod:`selection` (which
laps, with a reason for every rejected one) → :mod:`cleaning` (duplicate and interpolated
points) → :mod:`registration` (similarity transform onto the TUM reference line, centre-line
and corridor losses) → :mod:`averaging` (Frenet projection, per-lap splines, robust mean) →
:mod:`smoothing` (sampling wiggles out, line into the corridor) → :mod:`files` (one dataset
file set per track, ``load_expert_line``). :mod:`build` runs the pipeline for one track,
:mod:`quality` has the metrics and the quality table, :mod:`plot` the PNG and :mod:`cli` is
``bench dataset``. The file format and the measured quality are in ``docs/dataset.md``.
"""
