"""``warm``: a stored solution of the same track as the seed, multipliers included (docs/seeds.md).

``-o warm.from=`` names where the solution comes from:

- a run key: that run's stored solution, looked up in this run's results folder and then in
  the other run folders beside it (``results/<name>/``);
- a results folder: the nearest stored solution of the track in it;
- nothing (the default): the nearest stored solution of the track in this run's own folder
  (earlier runs of the plan included: the harness runs ``warm`` runs after the others, and the
  variants of a ``--vary`` sweep as a chain, each after its neighbour).

Nearest: the same grid first (the solution's step against this run's track step), then the closest vehicle parameters
(:func:`racebench.solution.parameter_distance`), then the latest. The seed is an
:class:`~racebench.types.InitialGuess`: the solution's line (its n(s)) and the solution, which
``mintime`` maps onto its own grid and car and warm-starts (:mod:`racebench.mintime.warm`). The
row records the source as ``seed_source`` (its run key). ``-o warm.fallback=cl`` starts a track
that has no stored solution yet from the centerline (the head of a sweep's chain, recorded as
``seed_source = cl``); without it a missing source is one error line before any run.
The harness gives the plugin its results folder (``uses_results_folder``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench import hookimpl
from racebench.errors import InputError
from racebench.harness.results import ResultStore
from racebench.options import Option
from racebench.raceline import Raceline
from racebench.solution import StoredSolution, parameter_distance, vehicle_params
from racebench.types import RESULTS_FOLDER, InitialGuess

FALLBACKS = ("none", "cl")


class WarmInitializer:
    name = "warm"
    description = "warm start: a stored solution of the same track (primal and multipliers), mapped onto this grid and car"
    options = (
        Option("from", str, "", "a run key or a results folder to take the solution from (default: the nearest stored solution of the track in this run's folder)"),
        Option("fallback", str, "none", "what a track without any stored solution starts from: none (an error before any run) or cl (the centerline, cold)", choices=FALLBACKS),
    )
    uses_results_folder = True

    def skip_reason(self, track, vehicle):
        return None

    def source_problem(self, track_name: str, options: dict, planned: bool) -> str | None:
        """Why a run of ``track_name`` would find no source, or None (checked before any run;
        ``planned``: an earlier run of the plan stores a solution of the track)."""
        given, folder = options["from"], Path(options[RESULTS_FOLDER])
        if not given and (planned or options["fallback"] != "none"):
            return None
        try:
            rows, where = _candidates(given, folder, track_name)
        except InputError as exc:
            return str(exc)
        if rows or (planned and not given):
            return None
        return (f"initializer warm: no stored mintime solution of track {track_name} in {where}"
                + ("" if given else "; run a cold solve there first, give -o warm.from=<run key | results folder>, "
                                    "or -o warm.fallback=cl"))

    def generate(self, track, vehicle, options) -> Raceline | InitialGuess:
        given = options["from"]
        if not given and not options.get(RESULTS_FOLDER):
            raise InputError("initializer warm: outside bench run it needs -o warm.from=<run key | results folder>")
        folder = Path(options.get(RESULTS_FOLDER) or ".")
        rows, where = _candidates(given, folder, track.name)
        if not rows:
            if options["fallback"] == "cl" and not given:
                return Raceline(track, np.zeros(track.n_points), info={"source": "cl"})
            raise InputError(f"initializer warm: no stored mintime solution of track {track.name} in {where}")
        params = vehicle_params(vehicle)
        best = None
        for store, row in rows:
            sol = store.solution(row)
            grid_differs = abs(float(sol.meta.get("step_m", 0.0)) - track.step_m) > 1e-6 * track.step_m
            rank = (grid_differs, parameter_distance(params, sol.meta.get("vehicle_params", {})),
                    _reversed(str(row.get("timestamp", ""))))
            if best is None or rank < best[0]:
                best = (rank, sol)
        sol = best[1]
        info = {"source": sol.source_key, "source_vehicle": str(sol.meta.get("vehicle", "")),
                "source_step_m": float(sol.meta.get("step_m", 0.0))}
        return InitialGuess(Raceline(track, _line_of(sol, track), info=info), sol)


def _reversed(text: str) -> tuple:
    """Sorts later timestamps first."""
    return tuple(-ord(c) for c in text)


def _line_of(sol: StoredSolution, track) -> np.ndarray:
    """The solution's lateral offset n(s) on ``track``'s grid (by lap fraction, periodic)."""
    block, n = int(sol.meta["block"]), int(sol.meta["intervals"])
    scale = np.asarray(sol.arrays["column_scales"], float)
    n_m = np.asarray(sol.arrays["w"], float).reshape(n, block)[:, 3] * scale[3]
    d = np.interp(np.arange(track.n_points) / track.n_points, np.arange(n) / n, n_m, period=1.0)
    return np.clip(d, -track.w_right_m, track.w_left_m)


def _stores(given: str, folder: Path) -> tuple[list[ResultStore], str, str | None]:
    """The run folders to search, how to name them in a message, and the run key asked for."""
    if not given:
        return [ResultStore(folder)], str(folder), None
    path = Path(given)
    if path.is_dir():
        return [ResultStore(path)], str(path), None
    if "/" in given or not given.isalnum():
        raise InputError(f"option warm.from={given!r}: neither a results folder nor a run key")
    siblings = sorted(p for p in folder.parent.iterdir() if (p / "runs").is_dir()) if folder.parent.is_dir() else []
    ordered = [folder] + [p for p in siblings if p.resolve() != folder.resolve()]
    return [ResultStore(p) for p in ordered], f"{folder.parent} (run {given})", given


def _candidates(given: str, folder: Path, track_name: str) -> tuple[list[tuple[ResultStore, dict]], str]:
    """(store, row) of every ok run of ``track_name`` with a stored mintime solution on disk."""
    stores, where, key = _stores(given, folder)
    out = []
    for store in stores:
        if not (store.root / "runs").is_dir():
            continue
        for row in store.rows():
            if key is not None and row["run_key"] != key:
                continue
            if row.get("status") != "ok" or row.get("solver") != "mintime" or not isinstance(row.get("solution_file"), str):
                if key is not None:
                    raise InputError(f"option warm.from={key}: run {key} in {store.root} has no stored mintime solution "
                                     f"(status {row.get('status')}, solver {row.get('solver')})")
                continue
            if row.get("track") != track_name:
                if key is not None:
                    raise InputError(f"option warm.from={key}: run {key} is of track {row.get('track')}, not {track_name}")
                continue
            if (store.root / row["solution_file"]).is_file():  # a packed folder may leave them out
                out.append((store, row))
        if key is not None and out:
            break
    if key is not None and not out:
        raise InputError(f"option warm.from={key}: no run {key} with a stored solution in {where}")
    return out, where


@hookimpl
def racebench_initializers():
    return [WarmInitializer()]
