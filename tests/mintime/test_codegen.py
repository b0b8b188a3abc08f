"""Compiled derivatives: the same numbers as CasADi's virtual machine, the same optimum, a cached
build reused without compiling, and the virtual machine with a notice where no compiler runs."""

import numpy as np
import pytest

from racebench.mintime.codegen import CompilerNotice, cache_folder
from racebench.mintime.config import parse_options
from racebench.mintime.nlp import Transcription
from racebench.mintime.seed import geometry_seed
from racebench.raceline import Raceline
from tests.mintime.helpers import circle

# path constraints at the interval ends only: the smallest interval functions (compile ≈ 3 s)
OPTIONS = {"step_m": "10", "path_points": "end"}


def transcription(car, compile: str) -> Transcription:
    return Transcription(circle(40.0, 5.0, 10.0), car, parse_options({**OPTIONS, "compile": compile}, car))


def lap_time_s(tr: Transcription) -> float:
    track = tr.grid.track
    init = geometry_seed(tr.grid, Raceline(track, np.zeros(track.n_points)), tr.vehicle, 20.0)
    sol = tr.solve(tr.pack(init.x, init.u, init.xc, init.gamma_c))
    assert sol.success, sol.return_status
    return sol.lap_time_s


@pytest.fixture(scope="module")
def vm(tum_racecar):
    return transcription(tum_racecar, "off")


def assert_same(a, b, tol=1e-9):
    """Two CasADi matrices of one shape whose entries differ by at most ``tol`` (relative to b's
    largest entry, at least 1); b has nonzeros, so the comparison cannot pass on empty matrices."""
    a, b = np.asarray(a.full()), np.asarray(b.full())
    assert a.shape == b.shape and np.count_nonzero(b) > 0
    assert np.max(np.abs(a - b)) <= tol * max(1.0, np.max(np.abs(b)))


def test_compiled_derivatives_agree_solve_alike_and_are_reused(vm, tum_racecar):
    """One compile (≈ 3 s; xdist workers would each repeat a shared fixture's): the compiled
    f, g, ∇f, ∂g/∂w and Lagrangian Hessian equal the virtual machine's at a random point to
    1e-9, the solve reaches the same lap, and a second build loads the cached library."""
    tr = transcription(tum_racecar, "on")
    assert tr.compiled is not None and tr.compiled.built
    rng = np.random.default_rng(7)
    w = rng.uniform(0.2, 1.0, vm.n_vars)
    lam_g = rng.normal(size=len(vm.lbg))
    for name in ("grad_f", "jac_g"):
        for a, b in zip(getattr(tr.mapped, name)(w, []), getattr(vm.mapped, name)(w, [])):
            assert_same(a, b)
    assert_same(tr.mapped.hess_lag(w, [], 0.7, lam_g), vm.mapped.hess_lag(w, [], 0.7, lam_g))
    assert_same(tr.g_fn(w), vm.g_fn(w))

    assert lap_time_s(tr) == pytest.approx(lap_time_s(vm), rel=1e-6)

    library = tr.compiled.library
    assert library.parent == cache_folder()
    mtime = library.stat().st_mtime_ns
    again = transcription(tum_racecar, "on")
    assert again.compiled.library == library and not again.compiled.built
    assert library.stat().st_mtime_ns == mtime and again.compile_time_s < 0.5
    assert [p.name for p in cache_folder().iterdir()] == [library.name]  # no temporary left over


def test_no_compiler_gives_a_notice_and_the_virtual_machines_answer(vm, monkeypatch, tum_racecar):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.warns(CompilerNotice, match=r"CC=/nonexistent/cc does not run.*virtual machine"):
        tr = transcription(tum_racecar, "on")
    assert tr.compiled is None and tr.compile_time_s == 0.0
    assert not cache_folder().exists()
    assert lap_time_s(tr) == pytest.approx(lap_time_s(vm), rel=1e-12)


def test_auto_compiles_large_grids_only(tum_racecar):
    """Below COMPILE_MIN_INTERVALS a first compile costs more than it saves: auto keeps the VM."""
    tr = transcription(tum_racecar, "auto")
    assert tr.grid.n < 300 and tr.compiled is None and not cache_folder().exists()


def test_no_compiler_on_path_is_named(monkeypatch, tmp_path):
    from racebench.mintime.codegen import find_compiler

    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert find_compiler() == (None, "no C compiler (cc, gcc) on PATH and CC is not set")


def test_builds_at_once_leave_one_working_library():
    """Four builders of one library at once (temp name + rename): each loads a library that
    computes the function, and the cache holds exactly that library, no partial file."""
    from concurrent.futures import ThreadPoolExecutor

    import casadi as ca

    from racebench.mintime.codegen import compile_functions

    x = ca.SX.sym("x", 2)
    fn = ca.Function("tiny", [x], [ca.sin(x[0]) * x[1]])
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda _: compile_functions([fn]), range(4)))
    assert len({r.library for r in results}) == 1
    for r in results:
        assert float(r.functions["tiny"]([0.5, 3.0])) == pytest.approx(np.sin(0.5) * 3.0, rel=1e-15)
    assert [p.name for p in cache_folder().iterdir()] == [results[0].library.name]


def test_a_failing_compile_gives_a_notice_and_leaves_no_file(monkeypatch, tmp_path):
    """A compiler that answers --version but fails to compile: the notice names its error line."""
    import casadi as ca

    from racebench.mintime.codegen import compile_functions

    cc = tmp_path / "badcc"
    cc.write_text('#!/bin/sh\n[ "$1" = --version ] && { echo badcc 1.0; exit 0; }\n'
                  'echo "badcc: fatal error: no space left" >&2; exit 1\n')
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    x = ca.SX.sym("x")
    with pytest.warns(CompilerNotice, match=r"failed \(badcc: fatal error: no space left\)"):
        assert compile_functions([ca.Function("tiny", [x], [2 * x])]) is None
    assert list(cache_folder().iterdir()) == []
