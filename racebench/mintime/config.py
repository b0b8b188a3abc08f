"""Options of the ``mintime`` solver: parsed from the runner's string options, validated.

Every option has a one-line description in :data:`OPTION_HELP`; an unknown key or a bad value
raises :class:`~racebench.errors.InputError` naming the option. Keys ``ipopt.<name>`` are
passed to IPOPT verbatim (numbers converted), so any IPOPT option can be tried from the CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from racebench.errors import InputError
from racebench.vehicle import Vehicle

SEEDS = ("geometry", "full")
SCALINGS = ("vehicle", "tum", "none")
BUILDS = ("mapped", "sx", "mx")

OPTION_HELP: dict[str, str] = {
    "step_m": "collocation interval along the reference line [m] (default 3.0 for full-size cars, 0.15 below 1 m wheelbase)",
    "seed": "how the seed line becomes IPOPT's initial point: geometry (n, ξ only) or full (all states and controls)",
    "max_iter": "IPOPT iteration cap (hitting it fails the run with status Maximum_Iterations_Exceeded)",
    "max_time_s": "IPOPT wall-time cap [s] (hitting it fails the run with status Maximum_WallTime_Exceeded)",
    "coarse_step_m": "solve first on this coarser step and warm-start the real grid from it (0 = off)",
    "path_points": "where power, friction circle and load transfer are enforced: end (of each interval, as the reference) or all (also at every collocation point)",
    "build": "how derivatives are built: mapped (per-interval SX derivatives mapped), sx (expand the whole NLP), mx",
    "scaling": "variable scaling: vehicle (from the vehicle's limits), tum (the reference's constants) or none",
    "tol": "IPOPT convergence tolerance",
    "mu_strategy": "IPOPT barrier strategy: monotone or adaptive",
    "mu_init": "IPOPT initial barrier parameter",
    "penalty_steer": "weight of Σ(Δδ)² [1/rad²] (control-rate smoothing)",
    "penalty_force": "weight of Σ(ΔF/(m·g))² (control-rate smoothing of drive+brake force)",
    "v_guess_mps": "constant speed of the geometry seed [m/s] (default min(20, v_max/2))",
    "warm_mu_init": "IPOPT mu_init of the fine solve after a coarse pass",
    "warm_bound_push": "IPOPT bound_push/bound_frac of the fine solve after a coarse pass",
    "verify": "re-evaluate the solution's constraints on a 10× finer grid and record the violations",
    "ipopt.<name>": "any IPOPT option, passed through",
}
"""Every key may also be written ``mintime.<key>`` (this solver only); keys scoped to another
plugin (``mincurv.<key>``) are left alone, an unknown plain key is an error."""


@dataclass(frozen=True)
class MintimeConfig:
    """Resolved options (units in the names)."""

    step_m: float
    seed: str = "geometry"
    max_iter: int = 3000
    max_time_s: float = math.inf
    coarse_step_m: float = 0.0
    build: str = "mapped"
    path_points: str = "all"
    scaling: str = "vehicle"
    tol: float = 1e-7
    mu_strategy: str = "monotone"
    mu_init: float = 0.1
    penalty_steer: float = 10.0
    penalty_force: float = 0.01
    v_guess_mps: float = 20.0
    verify: bool = True
    warm_mu_init: float = 1e-3
    warm_bound_push: float = 1e-3
    ipopt: dict = field(default_factory=dict)

    def ipopt_options(self) -> dict:
        opts = {
            "max_iter": self.max_iter, "tol": self.tol, "mu_strategy": self.mu_strategy,
            "mu_init": self.mu_init, "linear_solver": "mumps", "print_level": 0,
            "sb": "yes",
        }
        if math.isfinite(self.max_time_s):
            opts["max_wall_time"] = float(self.max_time_s)
        opts.update(self.ipopt)
        return opts

    def with_step(self, step_m: float) -> "MintimeConfig":
        return replace(self, step_m=step_m)

    def warm_config(self) -> "MintimeConfig":
        """Settings for a solve started from a nearby solution (small barrier, small bound push)."""
        push = {"bound_push": self.warm_bound_push, "bound_frac": self.warm_bound_push}
        return replace(self, mu_init=self.warm_mu_init, ipopt={**push, **self.ipopt})


def default_step_m(vehicle: Vehicle) -> float:
    """3 m for full-size cars, 0.15 m for small-scale ones (wheelbase below 1 m)."""
    return 3.0 if vehicle.wheelbase_m >= 1.0 else 0.15


def _positive(key: str, text: str, integer: bool = False, allow_zero: bool = False):
    try:
        value = int(text) if integer else float(text)
    except (TypeError, ValueError):
        kind = "an integer" if integer else "a number"
        raise InputError(f"mintime: option '{key}' must be {kind} (got {text!r})") from None
    if not math.isfinite(value) and not (key == "max_time_s" and value == math.inf):
        raise InputError(f"mintime: option '{key}' must be finite (got {text!r})")
    if value < 0 or (value == 0 and not allow_zero):
        raise InputError(f"mintime: option '{key}' must be {'≥ 0' if allow_zero else '> 0'} (got {text!r})")
    return value


def _bool(key: str, text: str) -> bool:
    low = str(text).strip().lower()
    if low in ("1", "true", "yes", "on"):
        return True
    if low in ("0", "false", "no", "off"):
        return False
    raise InputError(f"mintime: option '{key}' must be true or false (got {text!r})")


def _choice(key: str, text: str, choices) -> str:
    if text not in choices:
        raise InputError(f"mintime: option '{key}' must be one of {', '.join(choices)} (got {text!r})")
    return text


def _ipopt_value(text):
    if not isinstance(text, str):
        return text
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def parse_options(options: dict[str, str] | None, vehicle: Vehicle) -> MintimeConfig:
    """The runner's ``--option key=value`` strings as a :class:`MintimeConfig`."""
    opts = dict(options or {})
    values: dict = {"step_m": default_step_m(vehicle),
                    "v_guess_mps": min(20.0, 0.5 * vehicle.v_max_mps)}
    ipopt: dict = {}
    known = {f.name for f in fields(MintimeConfig)} - {"ipopt"}
    for raw_key, text in opts.items():
        key = raw_key.removeprefix("mintime.")
        scope = key.split(".", 1)[0] if "." in key else None
        if scope is not None and scope != "ipopt" and key == raw_key:
            continue  # scoped to another plugin (e.g. mincurv.margin_m): not ours
        if key.startswith("ipopt."):
            name = key[len("ipopt."):]
            if not name:
                raise InputError("mintime: option 'ipopt.' needs an IPOPT option name after the dot")
            ipopt[name] = _ipopt_value(text)
            continue
        if key not in known:
            raise InputError(
                f"mintime: unknown option '{key}' (known: {', '.join(sorted(OPTION_HELP))})"
            )
        if key == "seed":
            values[key] = _choice(key, text, SEEDS)
        elif key == "scaling":
            values[key] = _choice(key, text, SCALINGS)
        elif key == "mu_strategy":
            values[key] = _choice(key, text, ("monotone", "adaptive"))
        elif key == "path_points":
            values[key] = _choice(key, text, ("end", "all"))
        elif key == "build":
            values[key] = _choice(key, text, BUILDS)
        elif key == "verify":
            values[key] = _bool(key, text)
        elif key == "max_iter":
            values[key] = _positive(key, text, integer=True)
        elif key in ("coarse_step_m", "penalty_steer", "penalty_force"):
            values[key] = _positive(key, text, allow_zero=True)
        else:
            values[key] = _positive(key, text)
    cfg = MintimeConfig(ipopt=ipopt, **values)
    if cfg.coarse_step_m and cfg.coarse_step_m <= cfg.step_m:
        raise InputError(
            f"mintime: option 'coarse_step_m' ({cfg.coarse_step_m}) must be larger than step_m ({cfg.step_m})"
        )
    return cfg
