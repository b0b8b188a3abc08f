"""Zenoh session settings and a session that is always closed.

A zenoh session left open can keep the interpreter from exiting, so sessions are only handed
out by :func:`open_session`, a context manager.
"""

from __future__ import annotations

import json
import re
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from racebench.errors import InputError

MODES = ("peer", "client")


@dataclass(frozen=True)
class SessionConfig:
    """How to join the zenoh network.

    ``mode``: ``peer`` (talk directly to other peers) or ``client`` (through a router, e.g. the
    ``zenohd`` of rmw_zenoh). ``listen`` / ``connect``: endpoints such as
    ``tcp/127.0.0.1:7447``. ``multicast_scouting``: find peers on the LAN by UDP multicast
    (off: only the endpoints given are used).

    ``config_file``: a zenoh configuration file (JSON5) to start from, for what the options above
    do not cover: access control (``access_control``), TLS / mTLS (``transport/link/tls``), a
    router's settings. The file decides what it sets; ``mode`` / ``multicast_scouting`` = None
    leave it so, and ``listen`` / ``connect`` are applied only when given. Timestamping is always
    switched on (the advanced publisher's cache needs it).
    """

    mode: str | None = "peer"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    multicast_scouting: bool | None = True
    config_file: str | None = None

    def __post_init__(self):
        if self.config_file is not None and not Path(self.config_file).is_file():
            raise InputError(f"zenoh config file '{self.config_file}': not found")
        if self.mode is None and self.config_file is None:
            object.__setattr__(self, "mode", "peer")
        if self.multicast_scouting is None and self.config_file is None:
            object.__setattr__(self, "multicast_scouting", True)
        if self.mode is not None and self.mode not in MODES:
            raise InputError(f"mode must be one of {', '.join(MODES)} (got {self.mode!r})")
        for name in ("listen", "connect"):
            eps = tuple(getattr(self, name))
            object.__setattr__(self, name, eps)
            for ep in eps:
                if "/" not in ep:
                    raise InputError(f"{name}: endpoint '{ep}' must look like tcp/127.0.0.1:7447")
        if self.mode == "client" and self.listen:
            raise InputError("listen: a client does not listen; use mode 'peer' or give connect only")

    def zenoh_config(self):
        """The zenoh.Config (InputError naming the file where the file does not parse)."""
        import zenoh

        if self.config_file is None:
            cfg = zenoh.Config()
        else:
            try:
                cfg = zenoh.Config.from_file(self.config_file)
            except Exception as exc:  # zenoh.ZError: JSON5 syntax, unknown field, wrong type
                raise InputError(f"zenoh config file '{self.config_file}': {one_line(exc)}") from None
        if self.mode is not None:
            cfg.insert_json5("mode", json.dumps(self.mode))
        if self.multicast_scouting is not None:
            cfg.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        cfg.insert_json5("timestamping/enabled", "true")  # the advanced publisher's cache needs it
        if self.listen:
            cfg.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        if self.connect:
            cfg.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        return cfg


def one_line(exc: Exception) -> str:
    """A zenoh error as one line, without the Rust source location zenoh appends."""
    text = re.sub(r"\s+at \S+\.rs:\d+\.?\s*$", "", str(exc))
    return " ".join(text.split())[:300]


@contextmanager
def open_session(config: SessionConfig | None = None) -> Iterator:
    """A zenoh session that is closed when the block ends, whatever happens inside."""
    import zenoh

    config = config or SessionConfig()
    try:
        session = zenoh.open(config.zenoh_config())
    except Exception as exc:  # zenoh raises its own ZError for bad endpoints, ports in use, ...
        source = f", config {config.config_file}" if config.config_file else ""
        raise InputError(f"zenoh session ({config.mode or 'mode from the file'}, listen {list(config.listen)}, "
                         f"connect {list(config.connect)}{source}): {one_line(exc)}") from None
    try:
        yield session
    finally:
        session.close()
