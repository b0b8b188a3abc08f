"""``gt``: the expert (Formula 1 telemetry) line stored with a track.

Tracks get it from the expert-raceline dataset. Before a ``bench run`` with ``gt``, the lines
of the asked-for circuits that the shared race telemetry covers are built once if missing
(``bench dataset build`` does it by hand, with every option); a track without one is skipped
with a reason, not failed.
"""

from racebench import hookimpl
from racebench.dataset.files import read_dataset
from racebench.errors import RacebenchError
from racebench.harness.progress import Steps
from racebench.raceline import Raceline

SOURCE = "f1-race"


class GroundTruth:
    name = "gt"
    description = "expert line from Formula 1 telemetry (the expert-raceline dataset)"
    options = ()

    def skip_reason(self, track, vehicle):
        """No expert line: on a TUM circuit it can be built (``bench dataset build``); any other track
        (a generated builtin:* track, a CSV file) has no Formula 1 telemetry to build it from."""
        if "gt" in track.lines:
            return None
        if track.name.startswith("tum:"):
            return (f"track {track.name} has no expert line yet (it is built from the Formula 1 race "
                    f"telemetry of the circuit: bench dataset build)")
        return (f"track {track.name} has no expert line: expert lines come from Formula 1 race telemetry "
                f"of real (TUM) circuits, and this track has none")

    def generate(self, track, vehicle, options) -> Raceline:
        return Raceline(track, track.lines["gt"].copy())


@hookimpl
def racebench_initializers():
    return [GroundTruth()]


@hookimpl
def racebench_before_runs(tracks, initializers, registry, console):
    from racebench.dataset.build import BuildOptions, build_and_write  # scipy, pandas: only to build

    source = registry.telemetry_sources.get(SOURCE)
    location = source.default_location() if source is not None and "gt" in initializers else None
    if not location:
        return False
    covered = set(source.tracks(location))
    missing = [t[4:] for t in tracks if t.startswith("tum:") and t[4:] in covered and read_dataset(t[4:]) is None]
    if not missing:
        return False
    console.print(f"notice: building the expert lines (gt) of {len(missing)} circuits from the Formula 1 "
                  f"telemetry in {location} (once; see 'bench dataset build')", highlight=False)
    f1 = registry.vehicles.get("f1")
    options = BuildOptions(mc_width_m=f1.optimization_width_m if f1 else None)
    with Steps(console, len(missing), "expert lines", transient=True) as steps:
        for name in missing:
            steps.now(f"gt {name}")
            try:
                build_and_write(name, source, location, options,
                                progress=lambda msg, name=name: steps.show(f"gt {name}: {msg}"))
            except RacebenchError as exc:
                console.print(f"gt {name}: not built ({exc})", highlight=False)
            steps.done(f"gt {name}")
    return True
