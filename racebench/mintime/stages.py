"""The mintime NLP in stage order, solved with fatrop (a Riccati-based interior-point method).

:class:`~racebench.mintime.nlp.Transcription` couples every interval to its neighbours with
wrap-around: interval k needs the next grid state X_{k+1} and the previous control U_{k−1}
(actuator rates), and interval N−1 ends in X_0. fatrop solves an optimal control problem
whose constraints only link stage k to stage k+1 through x_{k+1} − F(x_k, u_k) = 0. The same
NLP is laid out here as such a chain of N + 1 stages, built from the transcription's own
interval function (one model, one set of constraint rows):

- stage states x_k = [X_k, P_k, X0_k, P0_k]: the grid state, the previous control P_k = U_{k−1}
  and, carried unchanged through the chain as constant augmented states, the first state X0
  and the first previous control P0 (stage 0 has only [X_0, P_0]; X0 and P0 start there);
- stage controls u_k = [U_k, X_k1..X_kd, γ_y,k1..kd] (control, collocation states, load
  transfer at the collocation points), k = 0..N−1; stage N has no controls;
- gap-closing rows x_{k+1} − F(x_k, u_k): X_{k+1} − D·[X_k, X_kc] (continuity), P_{k+1} − U_k,
  X0_{k+1} − X0_k, P0_{k+1} − P0_k;
- stage rows: the interval's collocation rows, its rate rows with U_{k−1} = P_k, its rows at
  the collocation points, and the end-point rows of the interval before it (power, friction
  circle, load transfer, pedals at (X_k, U_{k−1}) = (X_k, P_k); at stage 0 those of interval
  N−1, by periodicity): the same rows as IPOPT's, each at a stage; stage N: the periodic lap
  X_N − X0_N = 0, P_N − P0_N = 0 (so P_0 = U_{N−1}).

fatrop gets the structure explicitly (``structure_detection=manual`` with nx, nu, ng per stage)
and the ``equality`` flag of every row, and its LU pivot tolerance raised
(:data:`~racebench.mintime.config.FATROP_LU_FACT_TOL`: at fatrop's default it never returns
from its first iteration here); the derivatives are the transcription's mapped (and,
where it compiles, compiled) per-stage functions (:mod:`racebench.mintime.sparse_map`).
A track narrower than the car is refused here (:class:`StructureUnavailable`): IPOPT then
reports it. The same layout carries ``nlp_solver=sqp-hpipm`` (:meth:`StageLayout.solve_sqp`,
:mod:`racebench.mintime.sqp`). CasADi is imported by :mod:`racebench.mintime.nlp`, which imports this module.
"""

from __future__ import annotations

import contextlib
import functools
import io
import re
import time

import casadi as ca
import numpy as np

from racebench.errors import InputError, RacebenchError
from racebench.mintime.model import NU, NX
from racebench.mintime.sparse_map import build_mapped_nlp

NS = 2 * NX + 2 * NU
"""States of stages 1..N: X, P (previous control), X0, P0 (carried constants)."""
NS0 = NX + NU
"""States of stage 0: X_0, P_0."""
END_ROWS = 7
"""The interval's rows at its end point: power, friction circle ×4, load transfer, pedals."""

FATROP_SUCCESS = 0
"""fatrop's return flag of a solve that reached its tolerance."""
CONVERGED_VIOLATION = 1e-6
"""Largest scaled constraint violation of a fatrop answer counted as converged (an
independent check of its success flag on the transcription's own rows)."""

_ITERATION = re.compile(
    r"^\s*(\d+)\s+([-+0-9.eE]+)\s+([-+0-9.eE]+)\s+([-+0-9.eE]+)\s+([-+0-9.eE]+)\s+([-+0-9.eE]+)\s+(\S+)\s+"
    r"([-+0-9.eE]+)\s+([-+0-9.eE]+)\S*\s+(\d+)\s*$")


class StructureUnavailable(RacebenchError):
    """The problem has no stage-local form here (the reason is the message)."""


class StructuredFailure(RacebenchError):
    """fatrop raised or did not converge; the message is the fallback reason in the row,
    ``attempt`` the attempt's wall time and iterations (what the fallback costs on top)."""

    def __init__(self, message: str, attempt: dict | None = None):
        super().__init__(message)
        self.attempt = attempt or {}


def fatrop_status(flag: int) -> str:
    """fatrop's return flag as the status text recorded in a row."""
    return "Solve_Succeeded" if flag == FATROP_SUCCESS else f"fatrop_return_flag_{flag}"


class StageLayout:
    """The stage-ordered NLP of one :class:`~racebench.mintime.nlp.Transcription`."""

    def __init__(self, tr):
        t0 = time.perf_counter()
        if len(tr.narrow_idx):
            raise StructureUnavailable(
                f"the track is narrower than the car at {len(tr.narrow_idx)} grid points "
                "(its conflicting track-limit rows have no stage-local form)")
        self.tr = tr
        self.n, self.d = tr.grid.n, tr.grid.colloc.degree
        self.nu = NU + self.d * NX + tr.n_alg
        self.offsets = np.concatenate([[0], NS0 + self.nu + np.arange(self.n) * (NS + self.nu)])
        """Column of stage k's first state, k = 0..N (stage N: its states only)."""
        self.n_vars = int(self.offsets[-1] + NS)
        self._build()
        self.build_time_s = time.perf_counter() - t0

    # ------------------------------------------------------------------ layout
    def _stage_cols(self, k: np.ndarray, start: int, width: int) -> np.ndarray:
        """(len(k), width) columns of stage k's entries start..start+width (stage 0: states 0..NS0)."""
        return self.offsets[k][:, None] + start + np.arange(width)[None, :]

    def _control_cols(self) -> np.ndarray:
        """(N, nu) columns of the controls u_k, k = 0..N−1 (after NS0 states at stage 0, NS later)."""
        k = np.arange(self.n)
        return self.offsets[k][:, None] + np.where(k == 0, NS0, NS)[:, None] + np.arange(self.nu)[None, :]

    def local_index(self) -> np.ndarray:
        """(N, NS + nu + NS) global columns of z_k = [x_k, u_k, x_{k+1}]; stage 0's X0/P0 slots
        are X_0/P_0 themselves (so its dynamics start the constants from them)."""
        k = np.arange(self.n)
        x_k = self._stage_cols(k, 0, NS)
        x_k[0, NS0:] = np.arange(NS0)  # X0_0 ≡ X_0, P0_0 ≡ P_0
        return np.hstack([x_k, self._control_cols(), self._stage_cols(k + 1, 0, NS)])

    def _tr_columns(self) -> np.ndarray:
        """(N, BLOCK) stage-layout column of every transcription variable [X_k, U_k, X_kc, γ_kc]."""
        return np.hstack([self._stage_cols(np.arange(self.n), 0, NX), self._control_cols()])

    def to_stages(self, w_tr: np.ndarray) -> np.ndarray:
        """A transcription vector in stage order, the carried constants and X_N filled in."""
        n, b = self.n, self.tr.BLOCK
        block = np.asarray(w_tr, float).reshape(n, b)
        x, u = block[:, :NX], block[:, NX:NX + NU]
        w = np.zeros(self.n_vars)
        w[self._tr_columns().ravel()] = block.ravel()
        w[self._stage_cols(np.arange(n), NX, NU)[1:].ravel()] = u[:-1].ravel()  # P_k = U_{k−1}
        w[NX:NS0] = u[-1]                                                       # P_0 = U_{N−1}
        k = np.arange(1, n + 1)
        w[self._stage_cols(k, NX + NU, NX).ravel()] = np.tile(x[0], n)          # X0
        w[self._stage_cols(k, 2 * NX + NU, NU).ravel()] = np.tile(u[-1], n)      # P0
        w[self._stage_cols(np.array([n]), 0, NX).ravel()] = x[0]                # X_N = X_0
        w[self._stage_cols(np.array([n]), NX, NU).ravel()] = u[-1]              # P_N = U_{N−1}
        return w

    def from_stages(self, w: np.ndarray) -> np.ndarray:
        """The transcription's vector of a stage-ordered one."""
        return np.asarray(w, float)[self._tr_columns().ravel()]

    # ------------------------------------------------------------------ build
    def _stage_function(self) -> ca.Function:
        """stage(z, p) → (g_k, dt_k + pen_k), z = [x_k, u_k, x_{k+1}], p = [κ_kc, κ_k]."""
        tr, d = self.tr, self.d
        z = ca.SX.sym("z", NS + self.nu + NS)
        p = ca.SX.sym("p", d + 1)
        X, P, X0, P0 = z[:NX], z[NX:NX + NU], z[NX + NU:2 * NX + NU], z[2 * NX + NU:NS]
        u = z[NS:NS + self.nu]
        U, XC, ALG = u[:NU], u[NU:NU + d * NX], u[NU + d * NX:]
        nxt = z[NS + self.nu:]
        pts = [X] + [XC[j * NX:(j + 1) * NX] for j in range(d)]
        x_end = sum(tr.grid.colloc.D[r] * pts[r] for r in range(d + 1))
        g, dt, pen = tr.interval(X, U, XC, ALG, X, P, p[:d], p[d])
        # the interval-end rows (power, friction, load transfer, pedals) of interval k−1 hold at
        # (X_k, U_{k−1}) = (X_k, P_k): stage-local and at a bounded state (stage 0: interval N−1's)
        g_end, _dt, _pen = tr.interval(X, P, XC, ALG, X, P, p[:d], p[d])
        r0 = NX * d + NX
        path = ca.vertcat(g[:NX * d], g_end[r0:r0 + END_ROWS], g[r0 + END_ROWS:])
        dyn = ca.vertcat(nxt[:NX] - x_end, nxt[NX:NX + NU] - U, nxt[NX + NU:2 * NX + NU] - X0,
                         nxt[2 * NX + NU:] - P0)
        return ca.Function("stage", [z, p], [ca.vertcat(dyn, path), dt + pen])

    def _build(self):
        tr, n = self.tr, self.n
        lb_row, ub_row = tr._row_bounds()
        keep = np.r_[0:NX * self.d, NX * self.d + NX:len(lb_row)]
        self.n_path = len(keep)
        lb_stage = np.r_[np.zeros(NS), lb_row[keep]]
        ub_stage = np.r_[np.zeros(NS), ub_row[keep]]
        self.lbg = np.r_[np.tile(lb_stage, n), np.zeros(NX + NU)]
        self.ubg = np.r_[np.tile(ub_stage, n), np.zeros(NX + NU)]
        # the periodic lap at stage N: X_N − X0_N = 0, P_N − P0_N = 0
        last = self.offsets[-1]
        rows = np.r_[np.arange(NX + NU), np.arange(NX + NU)]
        cols = np.r_[last + np.arange(NX + NU), last + NX + NU + np.arange(NX + NU)]
        vals = np.r_[np.ones(NX + NU), -np.ones(NX + NU)]
        params = np.vstack([tr.grid.kappa_colloc().T, tr.grid.track.kappa_radpm[None, :]])
        mapped = build_mapped_nlp(self._stage_function(), self.local_index(), params, self.n_vars,
                                  (rows, cols, vals), compile=tr.compiles(), full_hessian=True)
        self.mapped = mapped
        self.compile_time_s = mapped.compiled.time_s if mapped.compiled else 0.0
        # bounds: the transcription's on X_k, U_k, X_kc, γ_kc; P, X0, P0 and X_N are tied by rows
        self.lbx, self.ubx = np.full(self.n_vars, -np.inf), np.full(self.n_vars, np.inf)
        cols_tr = self._tr_columns().ravel()
        self.lbx[cols_tr], self.ubx[cols_tr] = tr.lbx, tr.ubx
        w, (f, g) = mapped.w, mapped.f_and_g
        self._nlp = {"x": w, "f": f, "g": g}
        p0 = ca.MX.sym("p", 0)
        # fatrop's interface creates its oracles by these names; the cache hands it ours
        oracles = [ca.Function("nlp_f", [w, p0], [f], ["x", "p"], ["f"]),
                   ca.Function("nlp_g", [w, p0], [g], ["x", "p"], ["g"]),
                   mapped.grad_f_only, mapped.jac_g, mapped.hess_lag_full]
        self._opts = {
            "print_time": False, "error_on_fail": False, "cache": {fn.name(): fn for fn in oracles},
            "structure_detection": "manual", "N": n,
            "nx": [NS0] + [NS] * n, "nu": [self.nu] * n + [0], "ng": [self.n_path] * n + [NX + NU],
            "equality": (self.lbg == self.ubg).tolist(),
        }
        self._solvers: dict[str, ca.Function] = {}
        self._sqp, self._sqp_key = None, None
        """The elastic SQP of ``nlp_solver=sqp-hpipm`` and the options it was built with."""

    def solver_with(self, fatrop: dict) -> ca.Function:
        key = repr(sorted(fatrop.items()))
        if key not in self._solvers:
            self._solvers[key] = ca.nlpsol("mintime_fatrop", "fatrop", self._nlp, {**self._opts, "fatrop": fatrop})
        return self._solvers[key]

    # ------------------------------------------------------------------ solve
    def solve(self, w0_tr: np.ndarray, fatrop: dict, stall_s: float = 60.0, max_s: float = float("inf")) -> dict:
        """fatrop from the transcription vector ``w0_tr`` (clipped to the bounds) with options
        ``fatrop``. Returns the transcription's answer vector ``w``, the status, iterations,
        history and timings; raises :class:`StructuredFailure` with the reason when fatrop
        raises, stops without success, prints no iteration for ``stall_s`` seconds (fatrop has
        been seen to loop inside one iteration; it runs in a child process that is then killed),
        runs longer than ``max_s`` seconds (fatrop has no wall-time cap of its own)
        or returns a point that violates the rows."""
        w0 = np.clip(self.to_stages(w0_tr), self.lbx, self.ubx)
        t0 = time.perf_counter()
        try:
            solver = self.solver_with(fatrop)
        except RuntimeError as exc:
            raise StructuredFailure(f"fatrop refused the problem: {_last_line(exc)}") from None
        args = dict(x0=w0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        res, printed = run_watched(solver, args, stall_s, max_s)
        wall = time.perf_counter() - t0
        history = parse_history(printed)
        if "error" in res:
            raise StructuredFailure(res["error"], {"wall_s": wall, "iterations": max(len(history) - 1, 0)})
        st = res["stats"]
        fs = st.get("fatrop", {})
        flag = int(st.get("return_status", -1))
        w = self.from_stages(res["x"])
        iterations = int(st.get("iter_count", len(history) - 1))
        evals = sum(float(fs.get(k, 0.0)) for k in ("eval_hess_time", "eval_jac_time", "eval_cv_time",
                                                        "eval_grad_time", "eval_obj_time"))
        result = {
            "w": w, "objective": res["f"], "return_status": fatrop_status(flag), "iterations": iterations,
            "history": history,
            "timings_s": {"ipopt": wall, "function_evals": evals, "ipopt_without_evals": max(wall - evals, 0.0),
                          "linear_algebra": float(fs.get("compute_sd_time", 0.0))},
        }
        attempt = {"wall_s": wall, "iterations": iterations}
        if flag != FATROP_SUCCESS:
            raise StructuredFailure(f"fatrop stopped without converging (return flag {flag} after "
                                    f"{iterations} iterations)", attempt)
        self._check_answer(w, "fatrop reported success", attempt)
        return result

    def solve_sqp(self, w0_tr: np.ndarray, opts) -> dict:
        """The elastic SQP with hpipm (:mod:`racebench.mintime.sqp`, ``opts`` its
        :class:`~racebench.mintime.sqp.SqpOptions`) from the transcription vector ``w0_tr``: the
        same result as :meth:`solve`; :class:`StructuredFailure` when it stops without
        converging or its answer violates the transcription's rows."""
        from racebench.mintime.sqp import ElasticSqp

        key = repr(opts)
        if self._sqp_key != key:
            try:
                self._sqp, self._sqp_key = ElasticSqp(self, opts), key
            except RuntimeError as exc:
                raise StructuredFailure(f"hpipm refused the problem: {_last_line(exc)}") from None
        try:
            res = self._sqp.solve(np.clip(self.to_stages(w0_tr), self.lbx, self.ubx))
        except RuntimeError as exc:  # CasADi raised inside an evaluation or the QP
            raise StructuredFailure(f"sqp-hpipm: {_last_line(exc)}") from None
        w = self.from_stages(res.pop("w_stages"))
        self._check_answer(w, "sqp-hpipm converged", {"iterations": res["iterations"], "wall_s": res["timings_s"]["ipopt"]})
        return {"w": w, **res}

    def _check_answer(self, w: np.ndarray, who: str, attempt: dict):
        """:class:`StructuredFailure` unless ``w`` meets the transcription's own rows to
        :data:`CONVERGED_VIOLATION` (scaled): a structured solver's success is checked, not trusted."""
        violation = self.tr.violation(w)
        if not np.isfinite(violation) or violation > CONVERGED_VIOLATION:
            raise StructuredFailure(f"{who} but its answer violates the constraints by {violation:.1e} (scaled)", attempt)


def _last_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[-1] if text else type(exc).__name__


def run_watched(solver, args: dict, stall_s: float, max_s: float = float("inf")) -> tuple[dict, str]:
    """``solver(**args)`` in a forked child process whose printed output is watched: killed when
    no new line came for ``stall_s`` seconds or after ``max_s`` seconds in all. Returns ({"x", "f", "stats"} or
    {"error"}, the printed text). The child shares the parent's memory (fork), so nothing is
    rebuilt; its answer comes back pickled through a pipe."""
    import os
    import pickle
    import select
    import signal
    import sys

    out_r, out_w = os.pipe()
    res_r, res_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: solve, send, exit without running the parent's clean-up
        code = 0
        try:
            os.close(out_r)
            os.close(res_r)
            sys.stdout = os.fdopen(out_w, "w", buffering=1)
            try:
                sol = solver(**args)
                payload = {"x": np.asarray(sol["x"]).ravel(), "f": float(sol["f"]), "stats": solver.stats()}
            except RuntimeError as exc:
                payload = {"error": f"fatrop raised an error: {_last_line(exc)}"}
            sys.stdout.flush()
            with os.fdopen(res_w, "wb") as f:
                f.write(pickle.dumps(payload))
        except BaseException:
            code = 1
        os._exit(code)
    os.close(out_w)
    os.close(res_w)
    printed, result = bytearray(), bytearray()
    open_fds = {out_r, res_r}
    started = last_progress = time.monotonic()
    seen = 0
    try:
        while open_fds:
            ready, _, _ = select.select(list(open_fds), [], [], 1.0)
            for fd in ready:
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    open_fds.discard(fd)
                    os.close(fd)
                elif fd == out_r:
                    printed += chunk
                    count = printed.count(b"\n")
                    if count != seen:
                        seen, last_progress = count, time.monotonic()
                else:
                    result += chunk
            now = time.monotonic()
            if open_fds and (now - last_progress > stall_s or now - started > max_s):
                os.kill(pid, signal.SIGKILL)
                for fd in open_fds:
                    os.close(fd)
                open_fds.clear()
                os.waitpid(pid, 0)
                text = printed.decode(errors="replace")
                n_it = max(len(parse_history(text)) - 1, 0)
                why = (f"fatrop printed nothing for {stall_s:g} s" if now - last_progress > stall_s
                       else f"fatrop had not finished after max_time_s = {max_s:g} s")
                return {"error": f"{why} (after {n_it} iterations) and was stopped"}, text
    except BaseException:  # Ctrl-C: the child goes too
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        raise
    _pid, status = os.waitpid(pid, 0)
    text = printed.decode(errors="replace")
    if not result:
        return {"error": f"fatrop's process ended without an answer (status {status})"}, text
    return pickle.loads(bytes(result)), text


def parse_history(text: str) -> list[dict]:
    """fatrop's printed iteration table (iter, objective, inf_pr, inf_du, lg(mu), ||d||, lg(rg),
    alpha_du, alpha_pr, ls) as history rows in the names IPOPT's rows use."""
    rows = []
    for line in text.splitlines():
        m = _ITERATION.match(line)
        if not m:
            continue
        it, obj, inf_pr, inf_du, lg_mu, d_norm, lg_rg, a_du, a_pr, ls = m.groups()
        rows.append({"iteration": int(it), "objective": float(obj), "inf_pr": float(inf_pr),
                     "inf_du": float(inf_du), "mu": 10.0 ** float(lg_mu), "d_norm": float(d_norm),
                     "regularization": 0.0 if lg_rg == "-" else 10.0 ** float(lg_rg),
                     "alpha_pr": float(a_pr), "alpha_du": float(a_du), "ls_trials": float(ls)})
    return rows


# ---------------------------------------------------------------------- options
@functools.cache
def _probe_problem() -> tuple:
    """A two-stage toy problem on which an option name is tried (fatrop checks names at solve)."""
    x = ca.SX.sym("x", 3)  # x0, u0, x1
    nlp = {"x": x, "f": ca.sumsqr(x), "g": ca.vertcat(x[2] - x[0] - x[1], x[0])}
    return nlp, {"structure_detection": "auto", "equality": [True, True], "print_time": False,
                 "error_on_fail": False}


@functools.cache
def _known(name: str, kind: str) -> str | None:
    """None if fatrop takes option ``name`` with a value of ``kind``, else fatrop's complaint."""
    nlp, opts = _probe_problem()
    value = {"int": 1, "float": 1.0, "bool": True, "str": "x"}[kind]
    solver = ca.nlpsol("probe", "fatrop", nlp, {**opts, "fatrop": {name: value, "print_level": 0, "max_iter": 0}})
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            solver(x0=[0, 0, 0], lbg=[0, 1], ubg=[0, 1])
    except RuntimeError as exc:
        return str(exc).strip().splitlines()[-1]
    return None


def value_kind(value) -> str:
    """bool, int, float or str: the kind of a probe value that stands for an option's ``value``."""
    return "bool" if isinstance(value, bool) else "int" if isinstance(value, int) else (
        "float" if isinstance(value, float) else "str")


def check_fatrop_option(name: str, value, where: str):
    """``value`` if fatrop has option ``name`` (tried on a toy problem, once per name); a one-line
    InputError naming ``where`` otherwise."""
    problem = _known(name, value_kind(value))
    if problem is not None and "not supported" in problem:
        raise InputError(f"option {where}: fatrop has no option '{name}'")
    if isinstance(value, float) and not np.isfinite(value):
        raise InputError(f"option {where}={value!r}: must be a finite number")
    return value
