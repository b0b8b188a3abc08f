"""Telemetry sources: the protocol, the ``--source NAME[:LOCATION]`` lookup and shared helpers.

A source is any object with ``name``, ``description``, ``default_location()``,
``tracks(location)`` and ``session(track, location, session=, driver=)``, returned by a plugin's
``racebench_telemetry_sources`` hook. The built-in ones live in ``racebench/plugins/telemetry``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Protocol, runtime_checkable

from racebench.data import LOOKUP_ORDER
from racebench.dataset.model import Session
from racebench.errors import InputError

EVENT_NAMES: dict[str, str] = {
    "Austin": "United States Grand Prix",
    "Budapest": "Hungarian Grand Prix",
    "Catalunya": "Spanish Grand Prix",
    "Melbourne": "Australian Grand Prix",
    "MexicoCity": "Mexico City Grand Prix",
    "Montreal": "Canadian Grand Prix",
    "Monza": "Italian Grand Prix",
    "Sakhir": "Bahrain Grand Prix",
    "SaoPaulo": "São Paulo Grand Prix",
    "Shanghai": "Chinese Grand Prix",
    "Silverstone": "British Grand Prix",
    "Spa": "Belgian Grand Prix",
    "Spielberg": "Austrian Grand Prix",
    "Sepang": "Malaysian Grand Prix",
    "Sochi": "Russian Grand Prix",
    "Nuerburgring": "Eifel Grand Prix",
}
"""TUM track name → the Grand Prix held there (folder names of TracingInsights, FastF1 events)."""


@runtime_checkable
class TelemetrySource(Protocol):
    """Where laps come from: a folder layout, a library, a file format."""

    name: str
    description: str

    def default_location(self) -> str | None:
        """Where to look when ``--source`` names no location (None: a location is required)."""

    def tracks(self, location: str) -> list[str]:
        """TUM track names this location has telemetry for (``--track all``)."""

    def session(self, track: str, location: str, *, session: str = "Race",
                driver: str | None = None) -> Session:
        """The session for ``track``: timing of all laps, positions loaded on demand."""


def parse_source_spec(spec: str) -> tuple[str, str | None]:
    """``name`` or ``name:location`` → (name, location or None)."""
    name, sep, location = spec.partition(":")
    name = name.strip()
    if not name:
        raise InputError(f"--source '{spec}': expected NAME or NAME:LOCATION")
    return name, (location.strip() or None) if sep else None


def resolve_source(spec: str, sources: dict[str, object]) -> tuple[TelemetrySource, str]:
    """The source object and its location for a ``--source`` value."""
    name, location = parse_source_spec(spec)
    if name not in sources:
        known = ", ".join(sorted(sources)) or "none"
        raise InputError(f"unknown telemetry source '{name}' (known: {known})")
    source = sources[name]
    location = location or source.default_location()
    if not location:
        raise InputError(f"telemetry source '{name}' found no data (looked in {LOOKUP_ORDER}): "
                         f"set RACEBENCH_DATA to the data folder or give --source {name}:PATH")
    return source, location


def read_json(path: Path | str):
    """Parse a JSON file; a missing, unreadable or truncated file is an InputError naming it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot be read ({exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        hint = " (truncated?)" if exc.pos >= len(text.rstrip()) - 1 else ""
        raise InputError(f"{path}: not valid JSON{hint}: {exc.msg} at line {exc.lineno} column {exc.colno}") from None


def track_from_folder_name(folder: Path, known: list[str]) -> str | None:
    """The TUM track a folder is named after: a Grand Prix name or a TUM name as a word in it."""
    for track, event in EVENT_NAMES.items():
        if folder.name.lower() == event.lower():
            return track
    words = set(re.split(r"[^a-z0-9]+", folder.name.lower()))
    hits = [t for t in known if t.lower() in words]
    return hits[0] if len(hits) == 1 else None
