"""Calibrating a vehicle against real telemetry (issue 13, ``bench calibrate``).

* :mod:`~racebench.calibration.params`: the parameters that can be fitted (``mu``, ``cl_m2``, ...),
  how each reads and writes a :class:`~racebench.vehicle.Vehicle`, and ``name=low:high`` specs.
* :mod:`racebench.qss_axles` (outside this package): the speed profile in the fitting loop, the point-mass QSS
  of :mod:`racebench.qss` plus the tyre load sensitivity that :mod:`racebench.mintime` has.
* :mod:`~racebench.calibration.targets`: what is fitted to: lap times (2025 race laps) and speed
  traces (2026 Sakhir testing).
* :mod:`~racebench.calibration.fit`: bounded least squares (scipy) over those.
* :mod:`~racebench.calibration.writer`: the calibrated vehicle as TOML, with its provenance.
"""
