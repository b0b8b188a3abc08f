"""Transcription of the minimum-time problem into an NLP and its solution with IPOPT.

Direct orthogonal collocation (Legendre, degree 3) on the track's uniform s grid, N intervals.
Per interval k the decision variables are the state X_k at s_k, the control U_k (constant on
the interval) and the states at the d collocation points; the lap is closed by making the end
of interval N−1 the state X_0 (periodicity without extra variables). Per interval:

- collocation: h·f(X_kj, U_k, κ_kj) = Σ_r C_rj X_kr, and continuity D·X_k· = X_{k+1};
- path constraints at (X_{k+1}, U_k): power v·F_drive ≤ P_max; friction circle per wheel;
  the quasi-steady lateral load transfer γ_y; F_drive·F_brake ≈ 0 (no pedal overlap) — the
  reference's choice (``path_points=end``). With ``path_points=all`` power, friction circle and
  load transfer also hold at every collocation point, each with its own γ_y variable, so the
  tyres stay within friction between grid points too;
- actuator rates at X_k: |Δδ|/Δt ≤ δ_max/T_δ, ΔF_drive/Δt ≤ F_drive,max/T_drive,
  ΔF_brake/Δt ≥ −F_brake,max/T_brake (Δt = h·(1 − nκ)/v);
- bounds: track limits on n at the grid points (with ``optimization_width_m``), steering,
  force limits, 1 m/s ≤ v ≤ v_max, |β|, |ξ| ≤ π/2.

The path rows are divided by the vehicle's limits; ``row_scaling=tum``, ``friction_lower=0``
and ``omega_max_radps`` write them, and the yaw-rate bound, as the reference does
(docs/mintime.md, "The reference regime").

Objective: lap time Σ_k h Σ_j B_j (1 − nκ)/(v cos(ξ + β)) plus small control-rate penalties.
The whole NLP is built from one interval function mapped over N columns. ``build``:
``mapped`` (default) differentiates that small function once and maps its Jacobian and
Hessian (fast to build and to evaluate); ``sx`` expands the whole NLP to SX and lets CasADi
differentiate it (slow to build); ``mx`` differentiates the MX graph (slow to evaluate).
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from racebench.errors import RacebenchError
from racebench.mintime.collocation import Collocation, legendre
from racebench.mintime.config import STRUCTURED, MintimeConfig
from racebench.mintime.model import NU, NX, ModelFunctions, build_model
from racebench.mintime.sparse_map import build_mapped_nlp
from racebench.track import Track
from racebench.vehicle import G_MPS2, Vehicle

PEDAL_OVERLAP = 1.4e-4
"""Allowed F_drive·F_brake / (F_drive,max·F_brake,max): the reference's 20 000 N² for its car."""

COMPILE_MIN_INTERVALS = 300
"""``compile=auto`` compiles from this many intervals on: a cold compile costs about 5 s, the
compiled evaluations save about 0.15 ms per interval and iteration (docs/mintime.md), so at
~100 iterations the first run breaks even near 300 intervals; a cached build costs nothing."""


class CasadiError(RacebenchError):
    """CasADi refused the problem or IPOPT crashed; the message is CasADi's last line."""


@contextlib.contextmanager
def casadi_errors():
    """Turn a RuntimeError raised inside CasADi into a :class:`CasadiError` (and only those)."""
    try:
        yield
    except RuntimeError as exc:
        text = str(exc).strip()
        raise CasadiError(f"CasADi/IPOPT raised an error: {text.splitlines()[-1] if text else type(exc).__name__}") from None


OnIteration = Callable[[int, float, float], None]
"""``on_iteration(iteration, objective, violation)``: called by IPOPT after every iteration
(``violation``: the largest constraint violation in the NLP's scaled rows)."""


class IterationCallback(ca.Callback):
    """CasADi's ``iteration_callback``: hands each IPOPT iterate to ``on_iteration``.

    IPOPT calls it with the iterate (x, f, g, multipliers); it counts the calls and passes on
    the objective and the constraint violation. Display only: it never stops the solve.
    """

    def __init__(self, n_x: int, lbg: np.ndarray, ubg: np.ndarray):
        ca.Callback.__init__(self)
        self.n_x, self.lbg, self.ubg = n_x, lbg, ubg
        self.on_iteration: OnIteration | None = None
        self.count = 0
        self.interrupted = False
        self.construct("mintime_iteration", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        size = {"f": 1, "x": self.n_x, "lam_x": self.n_x, "g": len(self.lbg), "lam_g": len(self.lbg)}
        n = size.get(ca.nlpsol_out(i), 0)
        return ca.Sparsity.dense(n, 1) if n else ca.Sparsity(0, 0)

    def eval(self, arg):
        if self.interrupted:  # Ctrl-C (see :func:`ctrl_c_stops`): ask IPOPT to stop
            return [1]
        if self.on_iteration is not None:
            g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
            violation = float(np.max(np.maximum(self.lbg - g, 0.0) + np.maximum(g - self.ubg, 0.0), initial=0.0))
            self.on_iteration(self.count, float(arg[ca.nlpsol_out().index("f")]), violation)
        self.count += 1
        return [0]


@contextlib.contextmanager
def ctrl_c_stops(callback: IterationCallback):
    """Ctrl-C during a watched solve stops IPOPT at its next iteration, then raises
    KeyboardInterrupt. (Raised inside CasADi's callback it would end the solve as a failure,
    ``NonIpopt_Exception_Thrown``, and the interrupt would be lost.) Main thread only."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return

    def stop(_signum, _frame):
        callback.interrupted = True

    signal.signal(signal.SIGINT, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if callback.interrupted:
        raise KeyboardInterrupt


@dataclass(frozen=True)
class Scales:
    """Physical value = scale × NLP variable."""

    x: np.ndarray
    u: np.ndarray


def make_scales(mode: str, veh: Vehicle, track: Track) -> Scales:
    if mode == "none":
        return Scales(np.ones(NX), np.ones(NU))
    if mode == "tum":  # the reference implementation's constants
        return Scales(np.array([50.0, 0.5, 1.0, 5.0, 1.0]), np.array([0.5, 7500.0, 20000.0, 5000.0]))
    v_s = 0.5 * veh.v_max_mps
    omega_s = max(v_s * float(np.max(np.abs(track.kappa_radpm))) / 2.0, 0.1)
    n_s = float(np.mean(track.w_left_m + track.w_right_m)) / 2.0
    gamma_s = veh.mu * veh.mass_kg * G_MPS2 * veh.cog_height_m / (
        0.5 * (veh.track_width_front_m + veh.track_width_rear_m))
    return Scales(np.array([v_s, 0.5, omega_s, n_s, 1.0]),
                  np.array([veh.steer_max_rad, veh.drive_force_max_n, veh.brake_force_max_n, gamma_s]))


@dataclass
class Grid:
    """The discretization: N intervals of length h on the track's grid."""

    track: Track
    colloc: Collocation

    @property
    def n(self) -> int:
        return self.track.n_points

    @property
    def h_m(self) -> float:
        return self.track.step_m

    @property
    def s_colloc_m(self) -> np.ndarray:
        """(N, d) arc length of the collocation points."""
        return self.track.s_m[:, None] + self.colloc.tau[None, 1:] * self.h_m

    def kappa_colloc(self) -> np.ndarray:
        return self.track.interp(self.track.kappa_radpm, self.s_colloc_m.ravel()).reshape(self.n, -1)


@dataclass
class NlpSolution:
    """IPOPT's answer on the grid, in physical units."""

    x: np.ndarray    # (N, NX) at the grid points s_k
    u: np.ndarray    # (N, NU) on interval k
    xc: np.ndarray   # (N, d, NX) at the collocation points
    lap_time_s: float
    objective: float
    return_status: str
    success: bool
    iterations: int
    history: list[dict] = field(default_factory=list)
    timings_s: dict = field(default_factory=dict)
    w: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    nlp_solver: str = "ipopt"
    """The solver whose answer this is (``ipopt`` after a fallback)."""
    fallback_reason: str = ""
    """Why the configured structured solver's answer is not used ("" when it is)."""
    attempt_timings_s: dict = field(default_factory=dict)
    """Wall time and iterations of a structured attempt that failed (fallback only)."""


class Transcription:
    """The NLP of one track grid and vehicle; build once, solve from any initial point."""

    def __init__(self, track: Track, vehicle: Vehicle, cfg: MintimeConfig):
        t0 = time.perf_counter()
        self.vehicle, self.cfg = vehicle, cfg
        self.grid = Grid(track, legendre(3))
        d = self.grid.colloc.degree
        # per interval: X_k, U_k, X_k1..X_kd and, with path constraints at every collocation
        # point, the load transfer γ_y,kj there (an algebraic variable per point)
        self.n_alg = d if cfg.path_points == "all" else 0
        self.BLOCK = NX + NU + d * NX + self.n_alg
        self.model: ModelFunctions = build_model(vehicle)
        self.scales = make_scales(cfg.scaling, vehicle, track)
        self._build()
        self.build_time_s = time.perf_counter() - t0

    @staticmethod
    def grid_for(track: Track) -> Grid:
        return Grid(track, legendre(3))

    # ------------------------------------------------------------------ layout
    @property
    def n_vars(self) -> int:
        return self.BLOCK * self.grid.n

    def pack(self, x: np.ndarray, u: np.ndarray, xc: np.ndarray, gamma_c: np.ndarray | None = None) -> np.ndarray:
        """Physical (N, NX), (N, NU), (N, d, NX) [, (N, d) γ_y at the collocation points] → NLP vector."""
        n, d = self.grid.n, self.grid.colloc.degree
        parts = [x / self.scales.x, u / self.scales.u, (xc / self.scales.x[None, None, :]).reshape(n, -1)]
        if self.n_alg:
            g = np.repeat(u[:, 3:4], d, axis=1) if gamma_c is None else gamma_c
            parts.append(g / self.scales.u[3])
        return np.hstack(parts).ravel()

    def unpack(self, w: np.ndarray):
        """NLP vector → physical x (N, NX), u (N, NU), xc (N, d, NX)."""
        n, d = self.grid.n, self.grid.colloc.degree
        block = np.asarray(w, float).reshape(n, self.BLOCK)
        x = block[:, :NX] * self.scales.x
        u = block[:, NX:NX + NU] * self.scales.u
        xc = block[:, NX + NU:NX + NU + d * NX].reshape(n, d, NX) * self.scales.x[None, None, :]
        return x, u, xc

    def unpack_gamma_c(self, w: np.ndarray) -> np.ndarray | None:
        if not self.n_alg:
            return None
        block = np.asarray(w, float).reshape(self.grid.n, self.BLOCK)
        return block[:, -self.n_alg:] * self.scales.u[3]

    # ------------------------------------------------------------------ build
    def _interval_function(self) -> ca.Function:
        veh, sc, col = self.vehicle, self.scales, self.grid.colloc
        d = col.degree
        h = self.grid.h_m
        xs, us = ca.DM(sc.x), ca.DM(sc.u)
        xk, xk1 = ca.SX.sym("xk", NX), ca.SX.sym("xk1", NX)
        uk, up = ca.SX.sym("uk", NU), ca.SX.sym("uprev", NU)
        xc = ca.SX.sym("xc", NX * d)
        alg = ca.SX.sym("gamma_c", self.n_alg)
        kap_c = ca.SX.sym("kap_c", d)
        kap_k = ca.SX.sym("kap_k")
        pts = [xk] + [xc[j * NX:(j + 1) * NX] for j in range(d)]
        u_phys = uk * us
        g_col, dt = [], 0
        for j in range(1, d + 1):
            xp = sum(col.C[r, j] * pts[r] for r in range(d + 1))
            f, sf = self.model.dynamics(pts[j] * xs, u_phys, kap_c[j - 1])
            g_col.append(h * f / xs - xp)
            dt = dt + col.B[j] * h * sf
        x_end = sum(col.D[r] * pts[r] for r in range(d + 1))
        g_cont = x_end - xk1
        power, kamm, load, _acc = self.model.path(xk1 * xs, u_phys)
        g_power = power / veh.power_max_w
        gamma_s = sc.u[3]
        g_load = load / gamma_s
        g_pedal = (u_phys[1] / veh.drive_force_max_n) * (u_phys[2] / veh.brake_force_max_n)
        # actuator rates at the interval start: ΔU / Δt with Δt = h (1 − nκ)/v
        v_k, n_k = xk[0] * xs[0], xk[3] * xs[3]
        inv_dt = v_k / (h * (1.0 - n_k * kap_k))
        du = (uk - up) * us
        g_rate = ca.vertcat(
            du[0] * inv_dt / (veh.steer_max_rad / veh.t_steer_s),
            du[1] * inv_dt / (veh.drive_force_max_n / veh.t_drive_s),
            du[2] * inv_dt / (veh.brake_force_max_n / veh.t_brake_s),
        )
        f_sum = du[1] + du[2]
        pen = (self.cfg.penalty_steer * du[0] ** 2
               + self.cfg.penalty_force * (f_sum / (self.cfg.penalty_force_n or veh.mass_kg * G_MPS2)) ** 2)
        g_extra = []
        for j in range(self.n_alg):  # path constraints at the collocation points too
            u_j = ca.vertcat(u_phys[:3], alg[j] * gamma_s)
            p_j, k_j, l_j, _a = self.model.path(pts[j + 1] * xs, u_j)
            g_extra += [p_j / veh.power_max_w, *ca.vertsplit(k_j), l_j / gamma_s]
        g_path = self._row_factors() * ca.vertcat(g_power, kamm, g_load, g_pedal, g_rate)
        g_extra = [f * row for f, row in zip(np.tile(self._row_factors()[:6], self.n_alg), g_extra)]
        g = ca.vertcat(*g_col, g_cont, g_path, *g_extra)
        return ca.Function("interval", [xk, uk, xc, alg, xk1, up, kap_c, kap_k], [g, dt, pen],
                           ["xk", "uk", "xc", "gamma_c", "xk1", "uprev", "kap_c", "kap_k"],
                           ["g", "dt", "pen"])

    def _row_factors(self) -> np.ndarray:
        """Factors on the path rows (power, friction ×4, load transfer, pedal, rates ×3), which
        are written divided by the vehicle's limits. ``row_scaling=limits``: all 1. ``tum``: the
        reference's rows, in the scaled variables' units (power v·F_drive / (v_s·F_s), the
        load-transfer residual in N, pedal overlap in scaled forces, rates in scaled units/s)."""
        if self.cfg.row_scaling == "limits":
            return np.ones(10)
        veh, (xs, us) = self.vehicle, (self.scales.x, self.scales.u)
        rates = np.array([veh.steer_max_rad / veh.t_steer_s, veh.drive_force_max_n / veh.t_drive_s,
                          veh.brake_force_max_n / veh.t_brake_s]) / us[:3]
        return np.concatenate([[veh.power_max_w / (xs[0] * us[1])], np.ones(4), [us[3]],
                               [veh.drive_force_max_n * veh.brake_force_max_n / (us[1] * us[2])], rates])

    def _row_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.grid.colloc.degree
        inf = np.inf
        fr = self.cfg.friction_lower
        path_lb = np.array([-inf] + [fr] * 4 + [0.0] + [-PEDAL_OVERLAP] + [-1.0, -inf, -1.0])
        path_ub = np.array([1.0] + [1.0] * 4 + [0.0] + [inf] + [1.0, 1.0, inf])
        f = self._row_factors()
        lb = [0.0] * (NX * d + NX) + list(path_lb * f)
        ub = [0.0] * (NX * d + NX) + list(path_ub * f)
        lb += list(path_lb[:6] * f[:6]) * self.n_alg
        ub += list(path_ub[:6] * f[:6]) * self.n_alg
        return np.array(lb), np.array(ub)

    def row_kinds(self) -> np.ndarray:
        """The kind of every constraint row (collocation, continuity, power, friction, ...)."""
        d = self.grid.colloc.degree
        row = ["collocation"] * (NX * d) + ["continuity"] * NX + ["power"] + ["friction"] * 4
        row += ["load_transfer", "pedal", "rate_steer", "rate_drive", "rate_brake"]
        row += (["power"] + ["friction"] * 4 + ["load_transfer"]) * self.n_alg
        kinds = np.tile(np.array(row), self.grid.n)
        return np.concatenate([kinds, np.full(len(self.lbg) - len(kinds), "track_limit")])

    def _local_function(self) -> ca.Function:
        """interval(z, p) → (g_k, dt_k + pen_k) with z = [X_k, U_k, X_kc, X_{k+1}, U_{k−1}], p = [κ_kc, κ_k]."""
        d = self.grid.colloc.degree
        z = ca.SX.sym("z", self.BLOCK + NX + NU)
        p = ca.SX.sym("p", d + 1)
        b, c = self.BLOCK, NX + NU + d * NX
        g, dt, pen = self.interval(z[:NX], z[NX:NX + NU], z[NX + NU:c], z[c:b], z[b:b + NX], z[b + NX:],
                                   p[:d], p[d])
        return ca.Function("local", [z, p], [g, dt + pen])

    def local_index(self) -> np.ndarray:
        """(N, 33) global indices of each interval's local variables."""
        n, b = self.grid.n, self.BLOCK
        k = np.arange(n)
        own = k[:, None] * b + np.arange(b)[None, :]
        nxt = ((k + 1) % n)[:, None] * b + np.arange(NX)[None, :]
        prv = ((k - 1) % n)[:, None] * b + NX + np.arange(NU)[None, :]
        return np.hstack([own, nxt, prv])

    def _build(self):
        n = self.grid.n
        self.interval = self._interval_function()
        lb_row, ub_row = self._row_bounds()
        self.lbg = np.tile(lb_row, n)
        self.ubg = np.tile(ub_row, n)
        # track limits; where the track is narrower than the car they become two conflicting
        # inequality rows instead of inconsistent bounds, so IPOPT itself reports infeasibility
        trk, veh, sc = self.grid.track, self.vehicle, self.scales
        n_hi = (trk.w_left_m - 0.5 * veh.optimization_width_m) / sc.x[3]
        n_lo = (-trk.w_right_m + 0.5 * veh.optimization_width_m) / sc.x[3]
        narrow = np.flatnonzero(n_lo > n_hi)
        self.narrow_idx = narrow
        lin_cols = np.zeros(0, int)
        if len(narrow):
            lin_cols = np.concatenate([narrow, narrow]) * self.BLOCK + 3
            self.lbg = np.concatenate([self.lbg, n_lo[narrow], np.full(len(narrow), -np.inf)])
            self.ubg = np.concatenate([self.ubg, np.full(len(narrow), np.inf), n_hi[narrow]])
            n_lo, n_hi = n_lo.copy(), n_hi.copy()
            n_lo[narrow], n_hi[narrow] = -np.inf, np.inf
        self._bounds(n_lo, n_hi)
        params = np.vstack([self.grid.kappa_colloc().T, trk.kappa_radpm[None, :]])
        mapped = build_mapped_nlp(self._local_function(), self.local_index(), params, self.n_vars,
                                  (np.arange(len(lin_cols)), lin_cols),
                                  compile=self.compiles())
        self.mapped = mapped
        self.compiled = mapped.compiled
        """The compiled interval functions (None: CasADi's virtual machine)."""
        self.compile_time_s = self.compiled.time_s if self.compiled else 0.0
        """Generating, compiling (or loading from the cache) the library: part of the build."""
        w = mapped.w
        f, g = mapped.f_and_g
        blk = ca.reshape(w, self.BLOCK, n)
        c = NX + NU + self.grid.colloc.degree * NX
        X, U, XC, ALG = blk[:NX, :], blk[NX:NX + NU, :], blk[NX + NU:c, :], blk[c:, :]
        nxt = list(range(1, n)) + [0]
        prv = [n - 1] + list(range(n - 1))
        _G, DT, _PEN = self.interval.map(n)(X, U, XC, ALG, X[:, nxt], U[:, prv], ca.DM(params[:-1]),
                                            ca.DM(params[-1:]))
        self.lap_time_fn = ca.Function("lap_time", [w], [ca.sum2(DT)])
        self.g_fn = ca.Function("g", [w], [g])
        self._nlp = {"x": w, "f": f, "g": g}
        self._nlp_opts = {"print_time": False, "error_on_fail": False}
        if self.cfg.build == "mapped":
            self._nlp_opts.update(grad_f=mapped.grad_f, jac_g=mapped.jac_g, hess_lag=mapped.hess_lag)
        elif self.cfg.build == "sx":
            self._nlp_opts["expand"] = True
        self._solvers: dict[str, ca.Function] = {}
        self._callback: IterationCallback | None = None
        self.solver = self.solver_with({})
        self.stages, self.structure_problem = None, ""
        """The stage-ordered NLP of ``nlp_solver=fatrop|sqp-hpipm`` (None: IPOPT only, or why not)."""
        if self.cfg.nlp_solver in STRUCTURED:
            from racebench.mintime.stages import StageLayout, StructureUnavailable

            try:
                self.stages = StageLayout(self)
            except StructureUnavailable as exc:
                self.structure_problem = str(exc)
            else:
                self.compile_time_s += self.stages.compile_time_s

    def compiles(self) -> bool:
        """Whether to compile the interval functions: ``on``, or ``auto`` on a grid of at least
        :data:`COMPILE_MIN_INTERVALS` (below it a first compile costs more than it saves)."""
        if self.cfg.build != "mapped" or self.cfg.compile == "off":
            return False
        return self.cfg.compile == "on" or self.grid.n >= COMPILE_MIN_INTERVALS

    def solver_with(self, ipopt: dict, watched: bool = False) -> ca.Function:
        """The IPOPT solver of this NLP with ``ipopt`` over the configured options (built once per
        set); ``watched``: with the iteration callback (:meth:`solve`'s ``on_iteration``)."""
        opts = {**self.cfg.ipopt_options(), **ipopt}
        key = repr((sorted(opts.items()), watched))
        if key not in self._solvers:
            nlp_opts = dict(self._nlp_opts)
            if watched:
                self._callback = self._callback or IterationCallback(self.n_vars, self.lbg, self.ubg)
                nlp_opts["iteration_callback"] = self._callback
            with casadi_errors():
                self._solvers[key] = ca.nlpsol("mintime", "ipopt", self._nlp, {**nlp_opts, "ipopt": opts})
        return self._solvers[key]

    def violation(self, w: np.ndarray) -> float:
        """Largest constraint violation of ``w`` (clipped to the bounds), in the NLP's scaled rows."""
        g = np.asarray(self.g_fn(np.clip(w, self.lbx, self.ubx))).ravel()
        return float(np.max(np.maximum(self.lbg - g, 0.0) + np.maximum(g - self.ubg, 0.0), initial=0.0))

    def _bounds(self, n_lo, n_hi):
        n = self.grid.n
        veh, sc = self.vehicle, self.scales
        trk = self.grid.track
        half_pi = 0.5 * np.pi
        omega_max = self.cfg.omega_max_radps or max(half_pi, 1.5 * veh.v_max_mps * float(np.max(np.abs(trk.kappa_radpm))))
        lbx = np.full((n, self.BLOCK), -np.inf)
        ubx = np.full((n, self.BLOCK), np.inf)
        x_lo = np.array([1.0, -half_pi, -omega_max, 0.0, -half_pi]) / sc.x
        x_hi = np.array([veh.v_max_mps, half_pi, omega_max, 0.0, half_pi]) / sc.x
        lbx[:, :NX], ubx[:, :NX] = x_lo, x_hi
        lbx[:, 3], ubx[:, 3] = n_lo, n_hi
        u_lo = np.array([-veh.steer_max_rad, 0.0, -veh.brake_force_max_n, -np.inf]) / sc.u
        u_hi = np.array([veh.steer_max_rad, veh.drive_force_max_n, 0.0, np.inf]) / sc.u
        lbx[:, NX:NX + NU], ubx[:, NX:NX + NU] = u_lo, u_hi
        self.lbx, self.ubx = lbx.ravel(), ubx.ravel()

    # ------------------------------------------------------------------ solve
    def solve(self, w0: np.ndarray, lam_x0=None, lam_g0=None, ipopt: dict | None = None,
              on_iteration: OnIteration | None = None) -> NlpSolution:
        """The configured NLP solver from ``w0``; with ``nlp_solver=fatrop|sqp-hpipm`` the
        stage-ordered NLP, and IPOPT from the same ``w0`` when that is unavailable, raises or does
        not converge (the reason in ``fallback_reason``: never a silently different answer)."""
        if self.cfg.nlp_solver not in STRUCTURED:
            return self.solve_ipopt(w0, lam_x0, lam_g0, ipopt, on_iteration)
        from racebench.mintime.stages import StructuredFailure

        reason, attempt = self.structure_problem, {}
        if self.stages is not None:
            try:
                return self._solve_structured(w0, ipopt)
            except StructuredFailure as exc:
                reason, attempt = str(exc), exc.attempt
        sol = self.solve_ipopt(w0, lam_x0, lam_g0, ipopt, on_iteration)
        sol.fallback_reason, sol.attempt_timings_s = reason, attempt
        return sol

    def _solve_structured(self, w0: np.ndarray, ipopt: dict | None) -> NlpSolution:
        """fatrop or the elastic SQP on the stage-ordered NLP; for fatrop, IPOPT's start options
        of this solve (``ipopt``) become their fatrop namesakes."""
        w0 = np.clip(w0, self.lbx, self.ubx)
        if self.cfg.nlp_solver == "fatrop":
            res = self.stages.solve(w0, self.cfg.fatrop_options(ipopt), self.cfg.fatrop_stall_s, self.cfg.max_time_s)
        else:
            res = self.stages.solve_sqp(w0, self.cfg.sqp_options())
        w = res["w"]
        x, u, xc = self.unpack(w)
        return NlpSolution(
            x=x, u=u, xc=xc, lap_time_s=float(self.lap_time_fn(w)), objective=res["objective"],
            return_status=res["return_status"], success=True, iterations=res["iterations"],
            history=res["history"], timings_s=res["timings_s"], w=w, nlp_solver=self.cfg.nlp_solver)

    def solve_ipopt(self, w0: np.ndarray, lam_x0=None, lam_g0=None, ipopt: dict | None = None,
                    on_iteration: OnIteration | None = None) -> NlpSolution:
        """IPOPT from ``w0`` (clipped to the bounds); ``ipopt`` overrides options for this solve;
        ``on_iteration`` is told of every iteration (it does not change the solve)."""
        solver = self.solver_with(ipopt or {}, watched=True) if on_iteration else (
            self.solver_with(ipopt) if ipopt else self.solver)
        if on_iteration:
            self._callback.on_iteration, self._callback.count, self._callback.interrupted = on_iteration, 0, False
        w0 = np.clip(w0, self.lbx, self.ubx)
        args = dict(x0=w0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        if lam_x0 is not None:
            args["lam_x0"] = lam_x0
        if lam_g0 is not None:
            args["lam_g0"] = lam_g0
        t0 = time.perf_counter()
        try:
            with ctrl_c_stops(self._callback) if on_iteration else contextlib.nullcontext(), casadi_errors():
                sol = solver(**args)
        finally:
            if on_iteration:
                self._callback.on_iteration = None
        wall = time.perf_counter() - t0
        st = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        x, u, xc = self.unpack(w)
        evals = sum(float(v) for k, v in st.items() if k.startswith("t_wall_nlp_"))
        history = ipopt_history(st.get("iterations", {}))
        n_hist = len(history)
        return NlpSolution(
            x=x, u=u, xc=xc, lap_time_s=float(self.lap_time_fn(w)), objective=float(sol["f"]),
            return_status=str(st.get("return_status", "unknown")), success=bool(st.get("success", False)),
            iterations=int(st.get("iter_count", n_hist - 1 if n_hist else 0)), history=history,
            timings_s={"ipopt": wall, "function_evals": evals, "ipopt_without_evals": max(wall - evals, 0.0)},
            w=w, lam_g=np.asarray(sol["lam_g"]).ravel(), lam_x=np.asarray(sol["lam_x"]).ravel(),
        )


HISTORY_KEYS = (("objective", "obj"), ("inf_pr", "inf_pr"), ("inf_du", "inf_du"), ("mu", "mu"),
                ("d_norm", "d_norm"), ("regularization", "regularization_size"),
                ("alpha_pr", "alpha_pr"), ("alpha_du", "alpha_du"), ("ls_trials", "ls_trials"))
"""racebench's history column ← the per-iteration statistic CasADi's IPOPT interface records."""


def ipopt_history(iterations: dict) -> list[dict]:
    """IPOPT's per-iteration statistics (CasADi's ``stats()["iterations"]``) as history rows."""
    count = len(iterations.get("obj", []))
    restoration = iterations.get("restoration", [False] * count)
    return [{"iteration": i, **{out: float(iterations[src][i]) for out, src in HISTORY_KEYS if src in iterations},
             "restoration": float(bool(restoration[i]))} for i in range(count)]
