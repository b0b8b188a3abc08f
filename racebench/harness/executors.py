"""Executors: where the runs of a plan execute. The runner hands one a picklable job and specs.

An executor yields each run's :class:`RunRecord` as it completes (any order); the job writes
the run's files itself, so results reach the run folder the same way whatever executes them.
Sequential execution is the default; process pools and clusters plug in here.
"""

from __future__ import annotations

from typing import Callable, Iterable, Iterator, Protocol

from racebench.harness.planning import RunSpec
from racebench.harness.plugins import Registry
from racebench.harness.records import RunRecord

Job = Callable[..., RunRecord]
"""``job(spec, registry=None) -> RunRecord``: :func:`racebench.harness.runner.run_one` bound to a folder."""


class Executor(Protocol):
    name: str
    workers: int

    def map(self, job: Job, specs: Iterable[RunSpec],
            on_start: Callable[[RunSpec], None] | None = None) -> Iterator[RunRecord]:
        """Run ``job`` on every spec, yielding records as they complete."""


class SequentialExecutor:
    """One run after another in this process, with the driver's own registry (and its plugins)."""

    name = "sequential"
    workers = 1

    def __init__(self, registry: Registry | None = None):
        self.registry = registry

    def map(self, job: Job, specs: Iterable[RunSpec],
            on_start: Callable[[RunSpec], None] | None = None) -> Iterator[RunRecord]:
        for spec in specs:
            if on_start:
                on_start(spec)
            yield job(spec, registry=self.registry)
