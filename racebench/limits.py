"""Size limits of what racebench reads and plans, in one place (docs/limits.md).

Each limit is checked before the work it bounds starts, and refused as one
:class:`~racebench.errors.InputError` line that names the input and the limit (``limits.NAME``),
so an absurd input never becomes minutes of work, a full memory or a crash inside a library.
They are far beyond every real track, car and benchmark: the largest TUM track has 1 100 rows
and 3 500 grid points at the default 2 m step; a 20 km Nordschleife at 0.1 m has 200 000.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

from racebench.errors import InputError

MAX_TRACK_FILE_BYTES = 32 * 2**20
"""A track CSV file (32 MiB: ~500 000 rows of four numbers)."""
MAX_TRACK_POINTS = 100_000
"""Raw points of one track (rows of a track file); 100 000 take ~5 s to fit."""
MAX_GRID_POINTS = 250_000
"""Points of one track's arc-length grid (length / --step)."""
MAX_COORD_M = 1e8
"""|x|, |y| of a track point [m] (UTM northings reach 1e7 m)."""
MAX_TRACK_LENGTH_M = 1e5
"""Length of a track's reference line [m] (100 km; the Nordschleife is 20.8 km)."""
MAX_HALF_WIDTH_M = 1e3
"""Distance from the reference line to a border [m]."""
MAX_REPEAT = 1_000
"""``bench run --repeat``."""
MAX_RUNS = 100_000
"""Runs of one plan (tracks × vehicles × initializers × solvers × options × repeats)."""
MAX_VEHICLE_FILE_BYTES = 2**20
"""A vehicle TOML file (1 MiB; the built-in ones are 2 kB)."""
MAX_NAME_CHARS = 100
"""A run name (``--name``), which becomes one folder name."""
NAME_CHARS = "letters, digits and . _ - +"
NAME_PATTERN = re.compile(r"[A-Za-z0-9_+\-][A-Za-z0-9._+\-]*")
"""A run name: one path component of these characters, not starting with a dot (so never ``.``
or ``..`` or a hidden folder)."""
MAX_F1NN_WINDOW = 500
"""``bench train`` --history / --future / --target [2 m samples] (1 km; the defaults are 100 or less)."""
MAX_F1NN_NOISE_M = 100.0
"""``bench train --noise`` [m] (the default is 0.5 m)."""
MAX_LINE_POINTS = 100_000
"""Points of a line received over zenoh (a 5 km track at 5 cm: 100 000)."""
MAX_LINE_PAYLOAD_BYTES = 32 * 2**20
"""A line message's JSON payload, refused before it is parsed (100 000 points are about 20 MB)."""
MAX_LINE_META_CHARS = 256
"""A metadata string of a line message (track, vehicle, run key, ...)."""
MAX_SEQ_JUMP = 100_000
"""Largest forward jump of one publisher's sequence number taken as loss (at the default 1 s
heartbeat: 28 hours of lost samples); a larger one is rejected."""


def check_count(value: int, limit: int, what: str, limit_name: str) -> int:
    """``value`` if at most ``limit``; else an InputError naming ``what`` and the limit."""
    if value > limit:
        raise InputError(f"{what}: {value:,} exceeds the limit of {limit:,} (racebench.limits.{limit_name})")
    return value


def check_run_name(name: str, option: str = "--name") -> str:
    """A run name that is one safe path component (:data:`NAME_PATTERN`, :data:`MAX_NAME_CHARS`)."""
    if len(name) > MAX_NAME_CHARS:
        raise InputError(f"{option}: {len(name)} characters exceed the limit of {MAX_NAME_CHARS} "
                         f"(racebench.limits.MAX_NAME_CHARS)")
    if not NAME_PATTERN.fullmatch(name):
        raise InputError(f"{option} {ascii(name)}: a run name is one folder name of {NAME_CHARS}, "
                         f"not starting with '.'")
    return name


def read_capped(path: Path | str, limit_bytes: int, what: str, limit_name: str) -> bytes:
    """The bytes of a regular file of at most ``limit_bytes``; InputError otherwise.

    A FIFO, a device (``/dev/zero``) or a socket is refused before it is opened (reading one can
    block or never end), and the read stops at the limit even if the file grows meanwhile.
    """
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{path}: is a directory, not a {what}")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: not a regular file (a {what} cannot be a pipe, device or socket)")
    if info.st_size > limit_bytes:
        raise InputError(f"{path}: {info.st_size:,} bytes exceed the limit of {limit_bytes:,} for a {what} "
                         f"(racebench.limits.{limit_name})")
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit_bytes + 1)
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if len(data) > limit_bytes:
        raise InputError(f"{path}: more than {limit_bytes:,} bytes, the limit for a {what} "
                         f"(racebench.limits.{limit_name})")
    return data
