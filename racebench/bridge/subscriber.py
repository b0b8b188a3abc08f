"""The controller side: the latest line as numpy arrays, with loss, staleness and corruption checks.

>>> from racebench.bridge import LineSubscriber, SessionConfig, open_session
>>> with open_session(SessionConfig()) as session, \\
...         LineSubscriber(session, "racebench/roboracer/raceline", on_update=print) as sub:
...     line = sub.wait(timeout_s=5.0)           # LineUpdate: .message.x_m, .vx_mps, ...
...     if sub.is_stale(max_age_s=2.0): ...

On start it asks the planner for its current line (a zenoh query), so a controller that starts
after the planner still gets it; it asks again whenever the planner's liveliness token appears
(a restarted planner). Every sample's attachment is checked: a payload whose SHA-256 does not
match is rejected (``stats.corrupt``); a jump in the sequence number of one publisher counts as
a gap (``stats.gaps``, ``stats.lost``); a new publisher id is a restart (``stats.restarts``).
``on_update(update)`` runs on a zenoh thread whenever the line's content changes (not for
heartbeats that repeat it); keep it short.
"""

from __future__ import annotations

import hashlib
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from racebench.bridge.keys import Attachment, check_key, liveliness_key
from racebench.bridge.message import LineMessage
from racebench.errors import InputError


@dataclass(frozen=True)
class LineUpdate:
    """A received line with its attachment and when it arrived."""

    message: LineMessage
    attachment: Attachment
    received_ns: int
    via: str
    """``sample`` (published) or ``query`` (asked for)."""

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        return self.message.columns

    @property
    def content_hash(self) -> str:
        return self.attachment.sha256


@dataclass
class LinkStats:
    """What the subscriber saw on the link."""

    received: int = 0
    duplicates: int = 0
    gaps: int = 0
    lost: int = 0
    corrupt: int = 0
    restarts: int = 0
    lines: int = 0
    """Distinct line contents taken (on_update calls)."""
    events: list[str] = field(default_factory=list)


class LineSubscriber:
    """Subscribes to a racebench line key within an open session; use it as a context manager."""

    def __init__(self, session, key: str, *, on_update: Callable[[LineUpdate], None] | None = None,
                 query_timeout_s: float = 2.0):
        self.key = check_key(key)
        self._session = session
        self._on_update = on_update
        self._query_timeout_s = query_timeout_s
        self._cond = threading.Condition()
        self._latest: LineUpdate | None = None
        self._last_seen_ns: int | None = None
        self._last: tuple[str, int] | None = None  # publisher id, seq
        self._alive = False
        self.stats = LinkStats()
        self._closed = threading.Event()
        self._declared = [session.declare_subscriber(self.key, self._on_sample)]
        self._declared.append(session.liveliness().declare_subscriber(
            liveliness_key(self.key), self._on_liveliness, history=True))
        self._query_async()

    # ------------------------------------------------------------------ public state
    @property
    def latest(self) -> LineUpdate | None:
        return self._latest

    @property
    def arrays(self) -> dict[str, np.ndarray] | None:
        """The latest line's columns (``s_m``, ``x_m``, ``y_m``, ``vx_mps``, ...), or None."""
        return None if self._latest is None else self._latest.message.columns

    @property
    def planner_alive(self) -> bool:
        """True while the planner's liveliness token is present."""
        return self._alive

    def age_s(self) -> float:
        """Seconds since the last valid sample (heartbeats count); inf before the first."""
        last = self._last_seen_ns
        return float("inf") if last is None else (time.time_ns() - last) / 1e9

    def is_stale(self, max_age_s: float) -> bool:
        return self.age_s() > max_age_s

    def wait(self, timeout_s: float, *, newer_than: str | None = None) -> LineUpdate:
        """Block until a line (with a content hash other than ``newer_than``) is there."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._latest is None or (newer_than is not None and self._latest.content_hash == newer_than):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise InputError(f"key '{self.key}': no line within timeout_s={timeout_s}")
                self._cond.wait(left)
            return self._latest

    def wait_for(self, predicate: Callable[["LineSubscriber"], bool], timeout_s: float) -> bool:
        """Block until ``predicate(self)`` holds (re-checked on every sample); False on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not predicate(self):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(min(left, 0.1))
            return True

    # ------------------------------------------------------------------ receiving
    def _on_sample(self, sample) -> None:
        att = sample.attachment.to_bytes() if sample.attachment is not None else None
        self._take(sample.payload.to_bytes(), att, "sample")

    def _take(self, payload: bytes, att_bytes: bytes | None, via: str) -> None:
        att = Attachment.from_bytes(att_bytes)
        now = time.time_ns()
        with self._cond:
            self.stats.received += 1
            if att is None or hashlib.sha256(payload).hexdigest() != att.sha256:
                self.stats.corrupt += 1
                self.stats.events.append("corrupt: payload does not match its sha256 (or no attachment)")
                self._cond.notify_all()
                return
            if self._last is not None and self._last[0] == att.publisher_id:
                if att.seq <= self._last[1]:
                    self.stats.duplicates += 1
                    self._cond.notify_all()
                    return
                if att.seq > self._last[1] + 1:
                    missed = att.seq - self._last[1] - 1
                    self.stats.gaps += 1
                    self.stats.lost += missed
                    self.stats.events.append(f"gap: {missed} sample(s) lost before seq {att.seq}")
            elif self._last is not None:
                self.stats.restarts += 1
                self.stats.events.append(f"restart: publisher {self._last[0]} → {att.publisher_id}")
            self._last = (att.publisher_id, att.seq)
            self._last_seen_ns = now
            changed = self._latest is None or self._latest.content_hash != att.sha256
            if changed:
                try:
                    msg = LineMessage.from_json(payload)
                except InputError as exc:
                    self.stats.corrupt += 1
                    self.stats.events.append(f"corrupt: {exc}")
                    self._cond.notify_all()
                    return
                update = LineUpdate(msg, att, now, via)
                self._latest = update
                self.stats.lines += 1
            self._cond.notify_all()
        if changed and self._on_update is not None:
            self._on_update(update)

    def _on_liveliness(self, sample) -> None:
        import zenoh

        self._alive = sample.kind == zenoh.SampleKind.PUT
        if self._alive:
            self._query_async()

    def _query_async(self) -> None:
        if not self._closed.is_set():
            threading.Thread(target=self._query, daemon=True, name="racebench-line-query").start()

    def _query(self) -> None:
        try:
            for reply in self._session.get(self.key, timeout=self._query_timeout_s):
                if reply.ok is not None and not self._closed.is_set():
                    s = reply.ok
                    self._take(s.payload.to_bytes(), s.attachment.to_bytes() if s.attachment else None, "query")
        except Exception:  # the session closed under the query: nothing to take
            pass

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        self._closed.set()
        while self._declared:
            obj = self._declared.pop()
            try:
                obj.undeclare()
            except Exception:
                pass

    def __enter__(self) -> "LineSubscriber":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
