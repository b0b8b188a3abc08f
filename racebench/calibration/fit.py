"""Bounded least squares of vehicle parameters against lap times and speed traces.

The unknowns are the chosen parameters, scaled to [0, 1] over their bounds so that one finite
difference step suits all of them. Residuals, all dimensionless:

* per lap target: T_model / (f·T_real) − 1, where f is the **race-to-qualifying factor**: a race
  lap carries fuel (≈ 30–60 kg mid-race) and is driven to manage tyres, so the model car
  (qualifying trim, 800 kg) is fitted to lap f = 0.95 of the fastest selected race lap;
* per trace target, the features the issue judges a trace by (:mod:`racebench.calibration.compare`):
  each apex speed v_model/v_real − 1 (model minimum within ±60 m of the real apex), the top
  speed, and the lap time (f = 1), all weighted ``trace_weight``. Point-by-point speed
  differences would mostly measure where the two lines brake (the model's mc line is not the
  driver's), so they are reported (rms) but not fitted;
* optionally a weak prior per parameter, (x − x₀)/(prior·(high − low)), keeping parameters the
  data do not determine (μ against c_l·A) near the literature value x₀ of the starting vehicle.

Each evaluation is one fixed-line speed profile per target (:mod:`racebench.qss_axles`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from racebench.calibration.compare import compare_traces, speed_at_real_samples
from racebench.qss_axles import speed_profile
from racebench.calibration.params import FitSpec, apply
from racebench.calibration.targets import LapTarget, TraceTarget
from racebench.errors import InputError
from racebench.raceline import lap_time_from_speed
from racebench.vehicle import Vehicle

RACE_TO_QUALIFYING = 0.95
"""Default factor f: model lap = f × fastest selected race lap (see the module docstring)."""


@dataclass
class Prediction:
    """The model's lap (and trace residual) on one target with the fitted car."""

    track: str
    kind: str
    real_lap_s: float
    target_lap_s: float
    model_lap_s: float
    trace_rms_mps: float | None = None

    @property
    def ratio(self) -> float:
        return self.model_lap_s / self.real_lap_s


@dataclass
class FitResult:
    vehicle: Vehicle
    specs: list[FitSpec]
    values: np.ndarray
    start: np.ndarray
    predictions: list[Prediction]
    held_out: list[Prediction]
    cost: float
    nfev: int
    status: str
    race_factor: float
    prior: float
    at_bound: list[str] = field(default_factory=list)


def _model(vehicle: Vehicle, target) -> tuple[float, np.ndarray]:
    v, _ = speed_profile(target.line.kappa_radpm, target.line.ds_m, vehicle)
    return lap_time_from_speed(target.line.ds_m, v), v


def trace_on_samples(target: TraceTarget, v_line: np.ndarray) -> np.ndarray:
    """The model's speed on the target's line at the real samples' distances."""
    return speed_at_real_samples(target.line.s_line_m, v_line, target.line.length_m, target.distance_m)


def predict(vehicle: Vehicle, target, race_factor: float = RACE_TO_QUALIFYING) -> Prediction:
    lap, v = _model(vehicle, target)
    if isinstance(target, TraceTarget):
        err = trace_on_samples(target, v) - target.v_mps
        return Prediction(target.track, "trace", target.lap_time_s, target.lap_time_s, lap,
                          float(np.sqrt(np.mean(err**2))))
    return Prediction(target.track, "lap", target.lap_time_s, race_factor * target.lap_time_s, lap)


def residuals(vehicle: Vehicle, targets: Sequence[LapTarget | TraceTarget], race_factor: float,
              trace_weight: float = 1.0) -> np.ndarray:
    out = []
    for t in targets:
        lap, v = _model(vehicle, t)
        if isinstance(t, TraceTarget):
            c = compare_traces(t.distance_m, t.v_mps, trace_on_samples(t, v), t.lap_time_s, lap)
            out.append(trace_weight * np.array([a.error for a in c.apexes] + [c.top_error, c.lap_error]))
        else:
            out.append([lap / (race_factor * t.lap_time_s) - 1.0])
    return np.concatenate([np.atleast_1d(np.asarray(r, float)) for r in out])


def calibrate(vehicle: Vehicle, specs: list[FitSpec], targets: Sequence, held_out: Sequence = (), *,
              race_factor: float = RACE_TO_QUALIFYING, prior: float = 0.0, trace_weight: float = 1.0,
              max_nfev: int = 200, loss: str = "linear", f_scale: float = 0.02, progress: Callable[[int, float], None] | None = None) -> FitResult:
    """Fit ``specs`` of ``vehicle`` to ``targets``; predict ``held_out`` with the fitted car.

    The start point is the vehicle's own value, clipped into the bounds. ``progress(nfev, cost)``
    is called after every evaluation. ``prior`` > 0 adds the weak prior (fraction of the bound
    range per unit residual). ``loss="soft_l1"`` (scipy's robust loss, residuals beyond
    ``f_scale`` count linearly) keeps a circuit whose database layout differs from the one raced
    (see docs/vehicles.md) from pulling the whole car.
    """
    from scipy.optimize import least_squares

    if not specs:
        raise InputError("nothing to fit: give at least one --fit NAME=LOW:HIGH")
    if not targets:
        raise InputError("no target circuits to fit on")
    lo = np.array([s.low for s in specs])
    hi = np.array([s.high for s in specs])
    x0 = np.array([s.parameter.get(vehicle) for s in specs])
    u0 = np.clip((x0 - lo) / (hi - lo), 0.0, 1.0)
    count = [0]

    def fun(u):
        x = lo + u * (hi - lo)
        r = residuals(apply(vehicle, specs, x), targets, race_factor, trace_weight)
        if prior > 0:
            r = np.concatenate([r, (u - u0) / prior])
        count[0] += 1
        if progress:
            progress(count[0], float(0.5 * r @ r))
        return r

    sol = least_squares(fun, u0, bounds=(0.0, 1.0), diff_step=1e-3, x_scale=1.0, max_nfev=max_nfev, loss=loss, f_scale=f_scale,
                        xtol=1e-6, ftol=1e-8)
    x = lo + sol.x * (hi - lo)
    fitted = apply(vehicle, specs, x)
    at_bound = [s.name for s, u in zip(specs, sol.x) if u < 1e-3 or u > 1 - 1e-3]
    return FitResult(
        vehicle=fitted, specs=list(specs), values=x, start=lo + u0 * (hi - lo),
        predictions=[predict(fitted, t, race_factor) for t in targets],
        held_out=[predict(fitted, t, race_factor) for t in held_out],
        cost=float(sol.cost), nfev=int(sol.nfev), status=sol.message, race_factor=race_factor, prior=prior,
        at_bound=at_bound,
    )
