"""Executors: where the runs of a plan execute. The runner hands one a picklable job and specs.

An executor yields each run's :class:`RunRecord` as it completes (any order); the job
(:func:`racebench.harness.runner.run_one` bound to the run folder) writes the run's files
itself, in whatever process runs it, so results reach the folder the same way whatever
executes them, and ``--resume`` works across executors.

- :class:`SequentialExecutor`: one run after another in this process (the default).
- :class:`DaskExecutor`: a dask.distributed cluster: local worker processes (``--workers N``),
  an existing scheduler (``--executor dask --scheduler tcp://HOST:PORT``) or SLURM jobs through
  dask-jobqueue (``--executor slurm``). Each worker runs one run at a time with its BLAS/OpenMP
  threads limited; CasADi, IPOPT and torch objects are built inside the worker, never pickled.
  A worker that dies mid-run is replaced by dask; its run is retried ``retries`` times and then
  recorded as failed with the reason. When no worker is left and a local cluster cannot start
  one again (its nannies gave up), the runs not done are recorded as failed and
  :class:`WorkersLost` stops the batch (``--resume`` continues it), instead of waiting forever.
"""

from __future__ import annotations

import os
import re
from typing import Any, Callable, Iterable, Iterator, Protocol

import threadpoolctl

from racebench.errors import InputError, RacebenchError
from racebench.harness.planning import RunSpec
from racebench.harness.plugins import Registry
from racebench.harness.records import RunRecord

Job = Callable[..., RunRecord]
"""``job(spec, registry=None) -> RunRecord``: :func:`racebench.harness.runner.run_one` bound to a folder."""
OnStart = Callable[[RunSpec], None]
OnLost = Callable[[RunSpec, str], RunRecord]
"""Records a run whose worker died, with the reason (the runner writes it as failed)."""
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS",
                    "NUMEXPR_NUM_THREADS")


POLL_S = 1.0
"""How often a dask driver that waits for its runs checks that it still has workers [s]."""


class ExecutorStopped(RacebenchError):
    """The executor cannot go on; the runs done are kept (the CLI prints the ``--resume`` line)."""


class WorkersLost(ExecutorStopped):
    """No worker is left and none can come back; the runs not done were recorded as failed."""


class ClusterStartFailed(ExecutorStopped):
    """The local cluster did not start (a worker process died while starting)."""


class Executor(Protocol):
    name: str
    workers: int
    threads_per_worker: int

    def map(self, job: Job, specs: Iterable[RunSpec], on_start: OnStart | None = None,
            on_lost: OnLost | None = None) -> Iterator[RunRecord]:
        """Run ``job`` on every spec, yielding records as they complete."""


class SequentialExecutor:
    """One run after another in this process, with the driver's own registry (and its plugins)."""

    name = "sequential"
    workers = 1
    threads_per_worker = 0  # whatever the process has

    def __init__(self, registry: Registry | None = None):
        self.registry = registry

    def map(self, job: Job, specs: Iterable[RunSpec], on_start: OnStart | None = None,
            on_lost: OnLost | None = None) -> Iterator[RunRecord]:
        for spec in specs:
            if on_start:
                on_start(spec)
            yield job(spec, registry=self.registry)


class CasadiOpenBLAS(threadpoolctl.OpenBLASController):
    """The OpenBLAS that CasADi's wheels bundle for IPOPT (libcasadi-tp-openblas), which
    threadpoolctl does not know by name."""

    filename_prefixes = ("libcasadi-tp-openblas",)


threadpoolctl.register(CasadiOpenBLAS)


def thread_environment(threads: int) -> dict[str, str]:
    """Environment variables that cap BLAS/OpenMP threads in a worker process."""
    return {name: str(threads) for name in THREAD_VARIABLES}


class LimitedJob:
    """Wraps the job on a worker: caps BLAS/OpenMP and torch threads once per process."""

    _limited_in_pid: int | None = None

    def __init__(self, job: Job, threads: int):
        self.job, self.threads = job, threads

    def __call__(self, spec: RunSpec) -> RunRecord:
        if LimitedJob._limited_in_pid != os.getpid():
            limit_threads(self.threads)
            LimitedJob._limited_in_pid = os.getpid()
        return self.job(spec)


def limit_threads(threads: int) -> None:
    """Cap this process's BLAS/OpenMP and torch threads: the environment for libraries loaded
    later, threadpoolctl for those already loaded, CasADi's own OpenBLAS (used by IPOPT's MUMPS)
    included."""
    import sys

    os.environ.update(thread_environment(threads))
    threadpoolctl.threadpool_limits(threads)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


class DaskExecutor:
    """Runs on a dask.distributed cluster.

    ``client_factory`` returns (client, closer) or (client, closer, revivable): ``revivable()``
    says whether workers that are gone can still come (back), as a local cluster's nannies
    restart them. Without it they always can (an external scheduler, queued SLURM jobs).
    """

    def __init__(self, name: str, client_factory: Callable[[], tuple], workers: int, threads_per_worker: int = 1):
        self.name, self.client_factory = name, client_factory
        self.workers, self.threads_per_worker = workers, threads_per_worker

    def map(self, job: Job, specs: Iterable[RunSpec], on_start: OnStart | None = None,
            on_lost: OnLost | None = None) -> Iterator[RunRecord]:
        from distributed import wait
        from distributed.scheduler import KilledWorker

        specs = list(specs)
        if not specs:
            return
        client, close, *rest = self.client_factory()
        revivable = (rest[0] if rest else None) or (lambda: True)
        try:
            work = LimitedJob(job, self.threads_per_worker)
            pending = {client.submit(work, spec, key=f"racebench-run-{spec.key}", pure=False): spec for spec in specs}
            if on_start:
                on_start(specs[0])
            while pending:
                try:
                    done = wait(list(pending), timeout=POLL_S, return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    if not client.nthreads() and not revivable():
                        yield from self._give_up(pending, on_lost)
                    continue
                for future in done:
                    spec = pending.pop(future)
                    try:
                        record = future.result()
                    except KilledWorker:
                        if on_lost is None:
                            raise
                        record = on_lost(spec, "the worker process died during the run (dask KilledWorker)")
                    future.release()  # nothing of a finished run stays on a worker to be lost or recomputed
                    yield record
        finally:
            close()

    def _give_up(self, pending: dict, on_lost: OnLost | None) -> Iterator[RunRecord]:
        """Record the runs not done as failed, then raise :class:`WorkersLost`."""
        reason = (f"no {self.name} dask worker is left and none can be started again "
                  f"(the worker processes died and their nannies gave up)")
        for future, spec in list(pending.items()):
            future.cancel()
            if on_lost is not None:
                yield on_lost(spec, f"not finished: {reason}")
        pending.clear()
        raise WorkersLost(reason)


def local_dask(workers: int, threads_per_worker: int = 1, retries: int = 1) -> DaskExecutor:
    """``--workers N``: N worker processes on this machine (a dask LocalCluster)."""
    def factory():
        import dask
        from distributed import Client, LocalCluster

        # one run per worker at a time (saturation 1): a dying worker takes only its own run with it.
        # The thread caps go to the workers through ``env``; dask's default pre-spawn environment
        # would also write them into this (the driver's) os.environ, on every worker (re)start, and
        # its MALLOC_TRIM_THRESHOLD_=65536 makes glibc unmap every large numpy array on free: the
        # page faults slowed short mincurv runs on two workers (docs/distributed.md). The
        # statistical profiler (a stack sample every 10 ms) is off: nobody reads it here.
        with dask.config.set({"distributed.scheduler.allowed-failures": retries,
                              "distributed.scheduler.worker-saturation": 1.0,
                              "distributed.nanny.pre-spawn-environ": {},
                              "distributed.worker.profile.enabled": False}):
            try:
                # no dashboard; its HTTP server on any free port (8787 taken: a warning, not an error)
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"},
                                       env=thread_environment(threads_per_worker))
            except Exception as exc:  # "Nanny failed to start.": a worker process died while starting
                raise ClusterStartFailed(
                    f"--workers {workers}: the local dask cluster did not start ({type(exc).__name__}: {exc}): "
                    f"a worker process died while starting (killed, or out of memory)") from None
        client = Client(cluster)
        return client, lambda: (client.close(), cluster.close()), lambda: nannies_alive(cluster)

    return DaskExecutor("local", factory, workers, threads_per_worker)


def nannies_alive(cluster) -> bool:
    """Whether a nanny of a local cluster can still (re)start a worker: a nanny restarts a dead
    worker process, and gives up (closes, and leaves ``cluster.workers``) when a restart fails."""
    return any(getattr(n.status, "name", "") in ("init", "created", "starting", "running", "paused")
               for n in cluster.workers.values())


SCHEDULER_ADDRESS = re.compile(r"(?:(?:tcp|tls|ws|wss)://)?(?P<host>[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?"
                               r"|\[[0-9A-Fa-f:.]+\]):(?P<port>[0-9]{1,5})/?")
"""A dask scheduler's address: [tcp|tls|ws|wss://]HOST:PORT, HOST a name, an IPv4 or a [bracketed IPv6]."""


def check_scheduler_address(address: str) -> str:
    """``address`` if it is a scheduler address dask can connect to (:data:`SCHEDULER_ADDRESS`)."""
    match = SCHEDULER_ADDRESS.fullmatch(address.strip())
    if not match or not 1 <= int(match["port"]) <= 65535:
        raise InputError(f"--scheduler {ascii(address)}: expected tcp://HOST:PORT (schemes tcp, tls, ws, wss; "
                         f"port 1-65535), e.g. tcp://10.0.0.5:8786")
    return address


def remote_dask(scheduler: str, threads_per_worker: int = 1) -> DaskExecutor:
    """``--executor dask --scheduler tcp://HOST:PORT``: an existing dask.distributed cluster.

    Its workers must have racebench and the plugins installed and see the run folder (shared
    storage); retries of runs whose worker died follow the scheduler's own allowed-failures.
    """
    from distributed import Client

    check_scheduler_address(scheduler)
    try:
        probe = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    workers = sum(w.get("nthreads", 1) for w in probe.scheduler_info()["workers"].values()) or 1
    return DaskExecutor("dask", lambda: (probe, probe.close), workers, threads_per_worker)


SLURM_KEYS = {"queue": str, "account": str, "walltime": str, "cores": int, "memory": str, "processes": int,
              "jobs": int, "job_extra_directives": str, "local_directory": str, "python": str}
"""``--slurm KEY=VALUE`` settings (others come from dask-jobqueue's config, ``jobqueue.slurm``)."""


def slurm_cluster(settings: dict[str, str], threads_per_worker: int = 1):
    """A dask-jobqueue SLURMCluster from ``--slurm`` settings over dask-jobqueue's config file."""
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError:
        raise InputError("--executor slurm needs dask-jobqueue (pip install dask-jobqueue)") from None
    kwargs: dict[str, Any] = {}
    for key, text in settings.items():
        if key not in SLURM_KEYS:
            raise InputError(f"--slurm {key}=...: unknown setting (known: {', '.join(SLURM_KEYS)})")
        try:
            kwargs[key] = SLURM_KEYS[key](text)
        except ValueError:
            raise InputError(f"--slurm {key}={text!r}: must be a whole number") from None
    jobs = kwargs.pop("jobs", 1)
    if "job_extra_directives" in kwargs:
        kwargs["job_extra_directives"] = kwargs["job_extra_directives"].split(";")
    prologue = [f"export {k}={v}" for k, v in thread_environment(threads_per_worker).items()]
    cluster = SLURMCluster(job_script_prologue=prologue, **kwargs)
    return cluster, jobs


def slurm_dask(settings: dict[str, str], threads_per_worker: int = 1) -> DaskExecutor:
    """``--executor slurm``: worker jobs submitted to SLURM by dask-jobqueue."""
    cluster, jobs = slurm_cluster(settings, threads_per_worker)
    processes = max(1, int(getattr(cluster, "_job_kwargs", {}).get("processes") or 1))

    def factory():
        from distributed import Client

        cluster.scale(jobs=jobs)
        client = Client(cluster)
        return client, lambda: (client.close(), cluster.close())  # queued jobs may start at any time: wait

    return DaskExecutor("slurm", factory, jobs * processes, threads_per_worker)
