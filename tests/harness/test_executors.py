"""Executors: a dask cluster of two local worker processes gives the sequential rows; dead workers."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from racebench.harness.executors import THREAD_VARIABLES, DaskExecutor, WorkersLost, local_dask
from racebench.harness.planning import TrackResolver, plan_runs
from racebench.harness.plugins import PLUGINS_ENV, load_registry
from racebench.harness.results import ResultStore
from racebench.harness.runner import run_plan
from tests.harness.crash_plugin import MARKER_ENV
from tests.harness.die_on_start import DIE_ENV, PRELOAD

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
    client, close, _ = local_dask(2, retries=1).client_factory()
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
    client, close, _ = local_dask(1, threads_per_worker=1).client_factory()
    try:
        seen = client.run(lambda: os.environ.get("OPENBLAS_NUM_THREADS"))
    finally:
        close()
    assert list(seen.values()) == ["1"]
    assert [name for name in THREAD_VARIABLES if name in os.environ] == []



def test_a_driver_with_no_worker_left_stops_and_records_the_runs_not_done(tmp_path, monkeypatch):
    """Issue 22's hang: a worker dies mid-run and its restart dies too, so no worker is left and
    its nanny gives up. The driver records the runs not done as failed and raises, never waits."""
    import dask
    import distributed  # noqa: F401  (its config defaults must exist before the preload is set over them)

    monkeypatch.setenv(PLUGINS_ENV, "tests.harness.crash_plugin")
    marker = tmp_path / "deaths"
    marker.write_text("1")
    monkeypatch.setenv(MARKER_ENV, str(marker))  # the crash solver kills its worker on the chicane
    monkeypatch.setenv(DIE_ENV, str(tmp_path / "started"))  # and the nanny's restart dies while starting
    # the cluster drops a worker that stays lost this long (default 15 s): then no worker can come back
    with dask.config.set({"distributed.worker.preload": [PRELOAD], "distributed.deploy.lost-worker-timeout": "1s"}):
        client, close, alive = local_dask(1, retries=1).client_factory()
        try:
            executor = DaskExecutor("local", lambda: (client, lambda: None, alive), workers=1)
            with pytest.raises(WorkersLost, match="no local dask worker is left and none can be started again"):
                run(tmp_path, "lost", "crash", executor, inits="cl")
            assert not alive() and not client.nthreads()
        finally:
            close()
    rows = {r["track"]: r for r in ResultStore(tmp_path / "lost").rows()}
    assert len(rows) == 3 and marker.read_text() == "0"
    assert rows["builtin:chicane"]["status"] == "failed"
    assert rows["builtin:chicane"]["message"].startswith("not finished: no local dask worker is left")
    assert all(r["status"] == "ok" or r["message"].startswith("not finished") for r in rows.values())
    assert not list((tmp_path / "lost" / "claims").glob("*"))
    assert len(pd.read_parquet(ResultStore(tmp_path / "lost").table_path)) == 3


def test_a_worker_dying_while_the_local_cluster_starts_is_one_error_line(tmp_path):
    """``RuntimeError: Nanny failed to start.`` (rc 1, a traceback) becomes one ``error:`` line
    that says what happened and how to continue, exit 1."""
    root = Path(__file__).resolve().parents[2]  # the preload module is found from the checkout's root
    env = {**os.environ, DIE_ENV: "always", "DASK_DISTRIBUTED__WORKER__PRELOAD": f'["{PRELOAD}"]',
           "PYTHONPATH": os.pathsep.join(filter(None, [str(root), os.environ.get("PYTHONPATH", "")]))}
    proc = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "run", "--init", "cl", "--track",
                           "builtin:hairpin", "--executor", "local", "--workers", "1", "--out", str(tmp_path),
                           "--name", "s"], cwd=root, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        "error: --workers 1: the local dask cluster did not start (RuntimeError: Nanny failed to start.): "
        f"a worker process died while starting (killed, or out of memory); 0 of 1 runs are done and kept in "
        f"{tmp_path / 's'}; continue with: bench run --resume --out {tmp_path} --name s"]


def test_scheduler_addresses_dask_can_connect_to_pass_the_check():
    from racebench.harness.executors import check_scheduler_address

    for address in ("tcp://10.0.0.5:8786", "localhost:8786", "tls://node-1.cluster:8786", "tcp://[::1]:8786"):
        assert check_scheduler_address(address) == address
