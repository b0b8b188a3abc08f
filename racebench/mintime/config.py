"""Options of the ``mintime`` solver: a typed schema (:data:`OPTIONS`) and the resolved config.

Every option has a one-line description; an unknown key or a bad value raises
:class:`~racebench.errors.InputError` naming the option. Keys ``ipopt.<name>`` are passed to
IPOPT verbatim (numbers converted), so any IPOPT option can be tried from the CLI; the name and
value are checked against IPOPT's own option list first (:mod:`racebench.mintime.ipopt_options`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from racebench.errors import InputError
from racebench.options import Option, Profile, defaults, parse_plugin_options, profile_option
from racebench.vehicle import Vehicle

SEEDS = ("geometry", "full")
SCALINGS = ("vehicle", "tum", "none")
BUILDS = ("mapped", "sx", "mx")
COMPILES = ("auto", "on", "off")
NLP_SOLVERS = ("ipopt", "fatrop", "sqp-hpipm")
STRUCTURED = ("fatrop", "sqp-hpipm")
"""The NLP solvers that work on the stage-ordered NLP and fall back to IPOPT when they fail."""
ROW_SCALINGS = ("limits", "tum")
FATROP_LU_FACT_TOL = 0.03
"""fatrop's ``linsol_lu_fact_tol``, the absolute pivot below which its stage-wise LU of the
equality rows counts a row as depending on the states only and hands it to the stage before
(1e-5 by default). At 1e-5 it keeps pivots it cannot use: its stage Hessians then fail its
positive-definiteness check at every regularization, and its inertia-correction loop, which
has no upper bound, never ends. At 1e-3 it converges but creeps near the optimum (a primal
regularization in every iteration); at 0.03 (more rows handed back: likely the periodic lap's,
to the first stage, whose free state can eliminate them) it converges in about IPOPT's
iterations on builtin tracks at coarse steps (docs/mintime.md)."""

def _check_ipopt(name: str, value, where: str):
    """An ``ipopt.<name>`` value checked by IPOPT's own option list (CasADi imported only then)."""
    from racebench.mintime.ipopt_options import check_ipopt_option

    return check_ipopt_option(name, value, where)


def _check_hpipm(name: str, value, where: str):
    """An ``hpipm.<name>`` value whose name CasADi's hpipm interface knows (tried on a toy QP)."""
    from racebench.mintime.sqp import check_hpipm_option

    return check_hpipm_option(name, value, where)


def _check_fatrop(name: str, value, where: str):
    """A ``fatrop.<name>`` value whose name fatrop knows (tried on a toy problem; CasADi imported only then)."""
    from racebench.mintime.stages import check_fatrop_option

    return check_fatrop_option(name, value, where)


REFERENCE = Profile("reference", (
    "the NLP of TUM's opt_mintime (the public reference of Christ et al. 2021), difference by "
    "difference (docs/mintime.md, 'The reference regime'): its constraint placement, variable "
    "and row scaling, two-sided friction rows, yaw-rate bound, force-penalty unit and iteration cap; "
    "not its preprocessing of the line (track_prep=tum: with it IPOPT failed on Spielberg)"), {
    "path_points": "end", "scaling": "tum", "row_scaling": "tum", "friction_lower": "0",
    "omega_max_radps": "1.5707963267948966", "penalty_force_n": "10000",
    "max_iter": "2000",
})
PROFILES = (REFERENCE,)
"""Named option sets of ``mintime`` (``-o mintime.profile=NAME``), besides ``default``."""

OPTIONS: tuple[Option, ...] = (
    profile_option(PROFILES),
    Option("step_m", float, None, "collocation interval along the reference line [m] (default 3.0 for full-size cars, 0.3 below 1 m wheelbase)", low=0, low_open=True),
    Option("seed", str, "geometry", "how the seed line becomes IPOPT's initial point: geometry (n, ξ only) or full (all states and controls)", choices=SEEDS),
    Option("max_iter", int, 3000, "IPOPT iteration cap (hitting it fails the run with status Maximum_Iterations_Exceeded)", low=1),
    Option("max_time_s", float, math.inf, "IPOPT wall-time cap [s] (hitting it fails the run with status Maximum_WallTime_Exceeded; inf = none); with nlp_solver=fatrop or sqp-hpipm also the cap of that attempt (then IPOPT)", low=0, low_open=True, allow_inf=True),
    Option("coarse_step_m", float, 0.0, "solve first on this coarser step and warm-start the real grid from it (0 = off)", low=0),
    Option("path_points", str, "all", "where power, friction circle and load transfer are enforced: end (of each interval, as the reference) or all (also at every collocation point)", choices=("end", "all")),
    Option("build", str, "mapped", "how derivatives are built: mapped (per-interval SX derivatives mapped), sx (expand the whole NLP), mx", choices=BUILDS),
    Option("compile", str, "auto", "compiled derivatives (build=mapped): auto/on generate the interval functions to C and compile them with the system C compiler (cached; CasADi's virtual machine with a notice where none runs), off keeps the virtual machine", choices=COMPILES),
    Option("scaling", str, "vehicle", "variable scaling: vehicle (from the vehicle's limits), tum (the reference's constants) or none", choices=SCALINGS),
    Option("row_scaling", str, "limits", "scaling of the path-constraint rows: limits (power, load transfer, pedal overlap and actuator rates divided by the vehicle's limits, ours) or tum (in the scaled variables' units, load transfer in N: the reference's rows)", choices=ROW_SCALINGS),
    Option("friction_lower", float, -math.inf, "lower bound of the friction-circle rows: -inf (ours, a one-sided row) or 0 (the reference's two-sided 0 ≤ (F_x/μF_z)² + (F_y/μF_z)² ≤ 1, a second barrier term per tyre)", high=0, allow_inf=True),
    Option("omega_max_radps", float, None, "bound on the yaw rate at the grid points [rad/s] (default max(π/2, 1.5·v_max·max|κ|); the reference: π/2)", low=0, low_open=True),
    Option("track_prep", str, "ours", "the reference line solved on: ours (the track resampled to step_m, κ from its spline) or tum (re-fitted by a periodic smoothing spline, s = 10 m², sampled evenly in the spline parameter, κ from chord headings, exactly step_m per interval: the reference's preprocessing)", choices=("ours", "tum")),
    Option("penalty_force_n", float, None, "force unit of the force-rate penalty Σ(ΔF/F_n)² [N] (default m·g; the reference: 10 000 N)", low=0, low_open=True),
    Option("tol", float, 1e-7, "IPOPT convergence tolerance", low=0, low_open=True),
    Option("mu_strategy", str, "monotone", "IPOPT barrier strategy: monotone or adaptive", choices=("monotone", "adaptive")),
    Option("mu_init", float, 0.1, "IPOPT initial barrier parameter", low=0, low_open=True),
    Option("start", str, "auto", "IPOPT's barrier start: auto (a full seed's start follows its constraint violation, docs/seeds.md) or fixed (mu_init and IPOPT's default bound push for every seed)", choices=("auto", "fixed")),
    Option("penalty_steer", float, 10.0, "weight of Σ(Δδ)² [1/rad²] (control-rate smoothing)", low=0),
    Option("penalty_force", float, 0.01, "weight of Σ(ΔF/(m·g))² (control-rate smoothing of drive+brake force)", low=0),
    Option("v_guess_mps", float, None, "constant speed of the geometry seed [m/s] (default min(20, v_max/2))", low=0, low_open=True),
    Option("regrid_multipliers", bool, True, "hand the multipliers on across a change of grid too (after coarse_step_m, and warm from a solution of another step): costate rows as they are, point constraints and bounds scaled with the interval length; IPOPT's warm start at mu_init = pushes = 1e-4 while the mapped point's scaled violation is at most 2 (docs/seeds.md); false: the primal values only"),
    Option("warm_mu_init", float, 1e-3, "IPOPT mu_init of a start from primal values only: the fine solve after a coarse pass with regrid_multipliers=false, a warm start without multipliers", low=0, low_open=True),
    Option("warm_bound_push", float, 1e-3, "IPOPT bound_push/bound_frac of a start from primal values only (as warm_mu_init)", low=0, low_open=True),
    Option("verify", bool, True, "re-evaluate the solution's constraints on a 10× finer grid and record the violations"),
    Option("progress", int, 0, "show IPOPT's iterations as they run (0 = off): on a terminal in place on the progress line, else a line every N iterations; display only, the run key and results do not change", low=0, display=True),
    Option("ipopt.*", str, None, "any IPOPT option, passed through (numbers converted; name and value checked against IPOPT's own option list before the first run)", check=_check_ipopt),
    Option("nlp_solver", str, "ipopt", "the NLP solver: ipopt (MUMPS on the whole sparse KKT system), fatrop (the same NLP in stage order, Riccati recursion) or sqp-hpipm (an elastic SQP on the stage-ordered NLP, each QP solved by hpipm's Riccati recursion; slow, docs/mintime.md); the last two fall back to IPOPT with the reason in the row when they fail", choices=NLP_SOLVERS),
    Option("fatrop_stall_s", float, 30.0, "nlp_solver=fatrop: stop fatrop (and fall back to IPOPT) when it prints no new line for this long [s] (it has been seen to loop inside one iteration)", low=0, low_open=True),
    Option("fatrop.*", str, None, "any fatrop option (nlp_solver=fatrop), passed through (numbers converted; the name checked with fatrop before the first run)", check=_check_fatrop),
    Option("hpipm.*", str, None, "any option of CasADi's hpipm interface (nlp_solver=sqp-hpipm; mode, iter_max, mu0, res_*_max, …), passed through over mode=robust, iter_max=200 (numbers converted; the name checked before the first run)", check=_check_hpipm),
)
"""The solver's options (``-o mintime.<key>=<value>``), checked by the harness before any run."""

OPTION_HELP: dict[str, str] = {o.name.replace("*", "<name>"): o.help for o in OPTIONS}


@dataclass(frozen=True)
class MintimeConfig:
    """Resolved options (units in the names)."""

    step_m: float
    profile: str = "default"
    """The profile the options came from (recorded; its values are already in the fields)."""
    seed: str = "geometry"
    max_iter: int = 3000
    max_time_s: float = math.inf
    coarse_step_m: float = 0.0
    build: str = "mapped"
    compile: str = "auto"
    path_points: str = "all"
    scaling: str = "vehicle"
    row_scaling: str = "limits"
    friction_lower: float = -math.inf
    omega_max_radps: float | None = None
    track_prep: str = "ours"
    penalty_force_n: float | None = None
    tol: float = 1e-7
    mu_strategy: str = "monotone"
    mu_init: float = 0.1
    start: str = "auto"
    penalty_steer: float = 10.0
    penalty_force: float = 0.01
    v_guess_mps: float = 20.0
    verify: bool = True
    regrid_multipliers: bool = True
    warm_mu_init: float = 1e-3
    warm_bound_push: float = 1e-3
    progress: int = 0
    """Show IPOPT's iterations: a line every N in a log (display only)."""
    ipopt: dict = field(default_factory=dict)
    nlp_solver: str = "ipopt"
    fatrop_stall_s: float = 30.0
    fatrop: dict = field(default_factory=dict)
    hpipm: dict = field(default_factory=dict)

    def sqp_options(self):
        """The elastic SQP's settings (:mod:`racebench.mintime.sqp`): the iteration and time caps
        of this solve, ``hpipm.*``."""
        from racebench.mintime.sqp import SqpOptions

        return SqpOptions(max_iter=self.max_iter, max_time_s=self.max_time_s, hpipm=dict(self.hpipm))

    def fatrop_options(self, start: dict | None = None) -> dict:
        """fatrop's options: iteration cap, tolerance, barrier start (``start``: IPOPT's start
        options of this solve, their fatrop namesakes taken), its LU pivot tolerance
        (:data:`FATROP_LU_FACT_TOL`), then ``fatrop.*``. fatrop has no
        wall-time cap of its own (``max_time_s`` stops its process, :mod:`racebench.mintime.stages`). ``acceptable_iter`` is set out of
        reach so that fatrop's success always means the tolerance was met."""
        opts = {"max_iter": self.max_iter, "tol": self.tol, "mu_init": self.mu_init,
                "acceptable_iter": 10 ** 9, "print_level": 5, "linsol_lu_fact_tol": FATROP_LU_FACT_TOL}
        start = {**self.ipopt, **(start or {})}
        opts.update({k: v for k, v in start.items() if k in ("mu_init", "bound_push", "bound_frac")})
        opts.update(self.fatrop)
        return opts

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
        return self.start_config(self.warm_mu_init, self.warm_bound_push)

    def start_config(self, mu_init: float, bound_push: float) -> "MintimeConfig":
        """These settings with another barrier start (options given as ``ipopt.*`` win)."""
        push = {"bound_push": bound_push, "bound_frac": bound_push}
        return replace(self, mu_init=mu_init, ipopt={**push, **self.ipopt})


def default_step_m(vehicle: Vehicle) -> float:
    """3 m for full-size cars, 0.3 m for small-scale ones (wheelbase below 1 m): about one
    wheelbase in both cases. At 0.15 m (half the roboracer's wheelbase) the path constraints at
    the collocation points (``path_points=all``) make IPOPT end in Restoration_Failed on
    builtin:roboracer-l (docs/mintime.md, Limitations)."""
    return 3.0 if vehicle.wheelbase_m >= 1.0 else 0.3


def parse_options(options: dict[str, str] | None, vehicle: Vehicle) -> MintimeConfig:
    """A :class:`MintimeConfig` from ``key → text`` pairs (this solver's own keys)."""
    return config_from_values({**defaults(OPTIONS), **parse_plugin_options("mintime", OPTIONS, options or {})}, vehicle)


def config_from_values(values: dict, vehicle: Vehicle) -> MintimeConfig:
    """A :class:`MintimeConfig` from typed option values; ``None`` defaults follow the vehicle."""
    values = dict(values)
    if values.get("step_m") is None:
        values["step_m"] = default_step_m(vehicle)
    if values.get("v_guess_mps") is None:
        values["v_guess_mps"] = min(20.0, 0.5 * vehicle.v_max_mps)
    cfg = MintimeConfig(**values)
    if cfg.coarse_step_m and cfg.coarse_step_m <= cfg.step_m:
        raise InputError(
            f"option mintime.coarse_step_m={cfg.coarse_step_m:g}: must be larger than step_m ({cfg.step_m:g})"
        )
    return cfg
