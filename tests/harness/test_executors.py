"""Executors: a dask cluster of two local worker processes gives the sequential rows; dead workers."""

import ast
import os
import subprocess
import sys

import pandas as pd
import pytest

from racebench.harness.executors import THREAD_VARIABLES, DaskExecutor, local_dask
from racebench.harness.planning import TrackResolver, plan_runs
from racebench.harness.plugins import PLUGINS_ENV, load_registry
from racebench.harness.results import ResultStore
from racebench.harness.runner import run_plan
from tests.harness.crash_plugin import MARKER_ENV

TRACKS = "builtin:hairpin,builtin:chicane,builtin:sweepers"
TIMING = ("init_time_s", "solve_time_s", "total_time_s", "timestamp", "time_solve_s", "time_qss_s", "time_qp_s",
          "time_linearize_s", "time_mincurv_s", "executor", "workers", "threads_per_worker", "load_1min_start", "batch", "code_version")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """Two worker processes made by ``--workers 2``'s own factory; one retry of a run whose worker died."""
    mp = pytest.MonkeyPatch()
    mp.setenv(PLUGINS_ENV, "tests.harness.crash_plugin")
    marker = tmp_path_factory.mktemp("crash") / "deaths"
    marker.write_text("0")
    mp.setenv(MARKER_ENV, str(marker))  # workers inherit it: how often the crash solver dies
    client, close = local_dask(2, retries=1).client_factory()
    yield DaskExecutor("local", lambda: (client, lambda: None), workers=2), marker
    close()
    mp.undo()


def comparable(store: ResultStore) -> pd.DataFrame:
    frame = pd.read_parquet(store.table_path)
    return frame.drop(columns=[c for c in TIMING if c in frame]).sort_values("run_key").reset_index(drop=True)


def run(tmp_path, name, solvers, executor=None, resume=False, inits="cl,mc"):
    reg = load_registry()
    plan = plan_runs(reg, TrackResolver(reg), tracks=TRACKS, initializers=inits, solvers=solvers)
    store = ResultStore(tmp_path / name)
    return store, run_plan(plan, reg, store, run_name="same", executor=executor, resume=resume)


def test_two_workers_give_the_sequential_rows(cluster, tmp_path):
    seq, _ = run(tmp_path, "seq", "qss,mincurv")
    par, records = run(tmp_path, "par", "qss,mincurv", cluster[0])
    assert len(records) == 12 and {r.machine["workers"] for r in records} == {"2"}
    pd.testing.assert_frame_equal(comparable(seq), comparable(par))
    for key in comparable(seq).run_key:  # the lines too, bit for bit
        pd.testing.assert_frame_equal(seq.line(key), par.line(key))


def test_a_run_whose_worker_keeps_dying_fails_and_the_rest_is_there(cluster, tmp_path):
    executor, marker = cluster
    marker.write_text("5")  # more deaths than retries
    store, records = run(tmp_path, "dead", "crash,qss", executor, inits="cl")
    by = {(r.track, r.solver): r for r in records}
    assert len(records) == 6 == len(store.rows()) == len({r.run_key for r in records})
    assert marker.read_text() == "3"  # it died twice: the first time and on its one retry
    dead = by[("builtin:chicane", "crash")]
    assert dead.status == "failed" and "worker process died" in dead.message
    assert all(r.status == "ok" for k, r in by.items() if k != ("builtin:chicane", "crash")), [(k, r.message) for k, r in by.items()]
    assert not list((tmp_path / "dead" / "claims").glob("*")) and not list((tmp_path / "dead").rglob("*.tmp"))


def test_resume_across_executors_runs_only_what_is_missing(cluster, tmp_path):
    store, first = run(tmp_path, "r", "qss", cluster[0])
    for rec in first[:2]:
        store.run_path(rec.run_key).unlink()
    _, again = run(tmp_path, "r", "qss", resume=True)  # sequential finishes the distributed run
    assert sorted(r.shown_status for r in again) == ["ok", "ok"] + ["resumed"] * 4
    assert {r.run_key for r in again if not r.resumed} == {r.run_key for r in first[:2]}
    assert len(pd.read_parquet(store.table_path)) == 6


def test_a_run_whose_worker_dies_once_is_retried(cluster, tmp_path):
    executor, marker = cluster
    marker.write_text("1")
    _, records = run(tmp_path, "retry", "crash", executor, inits="cl")
    assert [r.status for r in records] == ["ok"] * 3 and marker.read_text() == "0"


def test_slurm_job_script_carries_the_settings_and_thread_caps():
    from racebench.harness.executors import slurm_cluster

    cluster, jobs = slurm_cluster({"queue": "gpu", "account": "lab", "walltime": "02:00:00", "cores": "4",
                                   "memory": "16GB", "jobs": "3"}, threads_per_worker=2)
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert jobs == 3
    for words in ("#SBATCH -p gpu", "#SBATCH -A lab", "#SBATCH -t 02:00:00", "export OMP_NUM_THREADS=2"):
        assert words in script, words
    from racebench.errors import InputError

    with pytest.raises(InputError, match="--slurm qeue=...: unknown setting"):
        slurm_cluster({"qeue": "gpu"})


def test_limit_threads_caps_casadis_own_openblas_once_ipopt_has_loaded_it():
    """A worker's cap reaches the OpenBLAS inside CasADi's wheel, which threadpoolctl does not
    know by name; checked in a fresh process so this one keeps its threads."""
    code = (
        "import casadi as ca, threadpoolctl\n"
        "x = ca.MX.sym('x')\n"
        "ca.nlpsol('s', 'ipopt', {'x': x, 'f': (x - 1) ** 2}, {'ipopt.print_level': 0, 'print_time': 0})(x0=0)\n"
        "from racebench.harness.executors import limit_threads\n"
        "limit_threads(1)\n"
        "print(sorted({(i['prefix'], i['num_threads']) for i in threadpoolctl.threadpool_info()}))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    pools = ast.literal_eval(out.strip().splitlines()[-1])
    assert ("libcasadi-tp-openblas", 1) in pools
    assert all(threads == 1 for _, threads in pools)


def test_starting_a_local_cluster_leaves_the_drivers_thread_settings_alone(monkeypatch):
    """Workers get their caps; the driver's own sequential runs keep the threads they had."""
    for name in THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    client, close = local_dask(1, threads_per_worker=1).client_factory()
    try:
        seen = client.run(lambda: os.environ.get("OPENBLAS_NUM_THREADS"))
    finally:
        close()
    assert list(seen.values()) == ["1"]
    assert [name for name in THREAD_VARIABLES if name in os.environ] == []
