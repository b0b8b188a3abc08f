"""Any track file in the TUM CSV format, given by path: ``--track path/to/file.csv``."""

from __future__ import annotations

from pathlib import Path

from racebench import hookimpl
from racebench.track import Track, read_track_csv


class CsvTracks:
    namespace = "csv"

    def names(self) -> list[str]:
        return []  # paths are given explicitly, never part of "all"

    def accepts(self, spec: str) -> bool:
        return spec.lower().endswith(".csv")

    def load(self, name: str, step_m: float) -> Track:
        path = Path(name).expanduser()
        return read_track_csv(path, name=f"csv:{path.stem}", step_m=step_m)


@hookimpl
def racebench_track_providers():
    return [CsvTracks()]
