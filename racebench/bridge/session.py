"""Zenoh session settings and a session that is always closed.

A zenoh session left open can keep the interpreter from exiting, so sessions are only handed
out by :func:`open_session`, a context manager.
"""

from __future__ import annotations

import json
from contextlib import contextmanager
from dataclasses import dataclass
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
    """

    mode: str = "peer"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    multicast_scouting: bool = True

    def __post_init__(self):
        if self.mode not in MODES:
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
        import zenoh

        cfg = zenoh.Config()
        cfg.insert_json5("mode", json.dumps(self.mode))
        cfg.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        cfg.insert_json5("timestamping/enabled", "true")  # the advanced publisher's cache needs it
        if self.listen:
            cfg.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        if self.connect:
            cfg.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        return cfg


@contextmanager
def open_session(config: SessionConfig | None = None) -> Iterator:
    """A zenoh session that is closed when the block ends, whatever happens inside."""
    import zenoh

    config = config or SessionConfig()
    try:
        session = zenoh.open(config.zenoh_config())
    except Exception as exc:  # zenoh raises its own ZError for bad endpoints, ports in use, ...
        raise InputError(f"zenoh session ({config.mode}, listen {list(config.listen)}, "
                         f"connect {list(config.connect)}): {exc}") from None
    try:
        yield session
    finally:
        session.close()
