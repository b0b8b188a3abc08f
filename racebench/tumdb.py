"""The TUM racetrack database: where it is, its track names, loading a circuit, fetching it.

Reads ``tracks/<Name>.csv`` (``# x_m,y_m,w_tr_right_m,w_tr_left_m``) from the first data root
that has ``tracks/tum-racetrack-database`` (:mod:`racebench.data`: ``$RACEBENCH_DATA``, the user
cache where ``bench tracks fetch tum`` puts the database, ``../shared/data`` beside the checkout). Where ``racelines/<Name>.csv`` exists, it becomes
the track's ``tum-raceline`` line; where the expert-raceline dataset has the track, its line
becomes ``gt``.
"""

from __future__ import annotations

from pathlib import Path

from racebench.data import find_data
from racebench.dataset.files import load_expert_line
from racebench.errors import InputError
from racebench.track import Track, read_numeric_csv, read_track_csv

DB_RELATIVE = "tracks/tum-racetrack-database"
NOT_INSTALLED = ("the TUM racetrack database is not installed: run 'bench tracks fetch tum' "
                 f"(or set RACEBENCH_DATA to a folder with {DB_RELATIVE})")


def database_dir() -> Path | None:
    return find_data(DB_RELATIVE)


def track_names() -> list[str]:
    """The circuits of the installed database (empty when it is not installed)."""
    root = database_dir()
    return sorted(p.stem for p in (root / "tracks").glob("*.csv")) if root else []


def load_track(name: str, step_m: float) -> Track:
    """The circuit ``name`` (``tum:<name>``) on a grid of ``step_m``, with its lines."""
    root = database_dir()
    if root is None:
        raise InputError(NOT_INSTALLED)
    path = root / "tracks" / f"{name}.csv"
    if not path.is_file():
        raise InputError(f"unknown TUM track '{name}' (known: {', '.join(track_names())})")
    track = read_track_csv(path, name=f"tum:{name}", step_m=step_m, vehicle="f1")
    raceline = root / "racelines" / f"{name}.csv"
    if raceline.is_file():
        xy = read_numeric_csv(raceline, n_cols=2)
        track.lines["tum-raceline"] = track.offsets_of_line(xy[:, 0], xy[:, 1])
    expert = load_expert_line(track, name)
    if expert is not None:
        track.lines["gt"] = expert
    return track


TUM_ARCHIVE_URL = "https://github.com/TUMFTM/racetrack-database/archive/refs/heads/master.zip"


def fetch_database(source: str = TUM_ARCHIVE_URL, dest: Path | None = None) -> Path:
    """Download (or copy) the database archive and unpack tracks/, racelines/ and LICENSE.

    ``source`` is a URL or a local path to the GitHub zip archive. Returns the database folder.
    """
    import io
    import shutil
    import urllib.request
    import zipfile

    from racebench.data import cache_dir

    dest = Path(dest) if dest else cache_dir() / DB_RELATIVE
    try:
        if Path(source).is_file():
            data = Path(source).read_bytes()
        else:
            with urllib.request.urlopen(source, timeout=60) as resp:
                data = resp.read()
        archive = zipfile.ZipFile(io.BytesIO(data))
    except (OSError, zipfile.BadZipFile) as exc:
        raise InputError(f"cannot fetch the TUM racetrack database from {source}: {exc}") from None
    members = [m for m in archive.namelist() if not m.endswith("/")]
    wanted = [m for m in members if _db_relpath(m) is not None]
    if not any(_db_relpath(m).startswith("tracks/") for m in wanted):
        raise InputError(f"{source}: no tracks/*.csv inside; is it the racetrack-database archive?")
    tmp = dest.with_name(dest.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    for m in wanted:
        target = tmp / _db_relpath(m)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(archive.read(m))
    shutil.rmtree(dest, ignore_errors=True)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp.rename(dest)
    return dest


def _db_relpath(member: str) -> str | None:
    """'racetrack-database-master/tracks/Monza.csv' → 'tracks/Monza.csv' (others: None)."""
    parts = member.split("/")
    for i, part in enumerate(parts):
        if part in ("tracks", "racelines") and member.endswith(".csv") and len(parts) == i + 2:
            return f"{part}/{parts[-1]}"
    if parts[-1] == "LICENSE" and len(parts) <= 2:
        return "LICENSE"
    return None
