"""The Formula 1 expert-raceline dataset: from raw telemetry to d(s) on TUM tracks.

Pipeline (one module per step): :mod:`sources` (where laps come from, pluggable through the
``racebench_telemetry_sources`` hook) → :mod:`selection` (which laps, with a reason for every
rejected one) → :mod:`cleaning` (duplicate and interpolated points) → :mod:`registration`
(similarity transform onto the TUM reference line) → :mod:`averaging` (Frenet projection,
per-lap splines, robust mean) → :mod:`files` (one dataset file per track). :mod:`build` runs
the pipeline for a track, :mod:`cli` is ``bench dataset``. The file format and the measured
quality are documented in ``docs/dataset.md``.
"""
