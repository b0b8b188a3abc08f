"""The controller side: the latest line as numpy arrays, with loss, staleness and corruption checks.

>>> from racebench.bridge import LineSubscriber, SessionConfig, open_session
>>> with open_session(SessionConfig()) as session, \\
...         LineSubscriber(session, "racebench/roboracer/raceline", on_update=print) as sub:
...     line = sub.wait(timeout_s=5.0)           # LineUpdate: .message.x_m, .vx_mps, ...
...     if sub.is_stale(max_age_s=2.0): ...

On start it asks the planner for its current line (a zenoh query), so a controller that starts
after the planner still gets it; it asks again whenever the planner's liveliness token appears
(a restarted planner).

Every sample is input from the network and checked before it changes any state; a rejected
sample counts in ``stats.corrupt`` with its reason in ``stats.events``: an attachment that does not
parse (:meth:`Attachment.parse`), a payload above the size limit or whose SHA-256 does not match,
a message that fails the schema (:meth:`LineMessage.from_json`), and a sequence number more than
``MAX_SEQ_JUMP`` ahead of its publisher's last one (a spoofed sample or a restart that kept its id:
it never becomes the baseline, so it cannot make the real samples look like duplicates; after the
planner's liveliness token went away and came back, the next sample re-bases the sequence).

A smaller jump of one publisher's sequence counts as a gap (``stats.gaps``, ``stats.lost``). A new
publisher id after the planner's liveliness token went away is a restart (``stats.restarts``); a
new id while the previous planner is still up, or an earlier publisher that comes back, is a
conflict (``stats.conflicts``: two planners on one key, or a restart without liveliness): its line
is taken (the newest sample wins) and the event names both publishers. Zenoh access control
(ACL, TLS) is what keeps a stranger from publishing at all; see docs/bridge.md.

``on_update(update)`` runs on a zenoh thread whenever the line's content changes (not for
heartbeats that repeat it); keep it short.
"""

from __future__ import annotations

import hashlib
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from racebench.bridge.keys import Attachment, check_key, liveliness_key
from racebench.bridge.message import MAX_PAYLOAD_BYTES, LineMessage
from racebench.errors import InputError
from racebench.limits import MAX_SEQ_JUMP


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
    conflicts: int = 0
    """Samples from a second publisher on the key (see the module docstring)."""
    lines: int = 0
    """Distinct line contents taken (on_update calls)."""
    events: deque[str] = field(default_factory=lambda: deque(maxlen=200))
    """What happened, newest last (the last 200 events)."""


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
        self._planner_left = False  # the liveliness token went away since the last sample
        self._rebase = False  # ... and came back: the next sequence number is a new baseline
        self._retired: dict[str, int] = {}  # publisher ids that were replaced by another: their last seq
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

    def _reject(self, reason: str) -> None:
        """Count a sample as corrupt (caller holds the lock)."""
        self.stats.corrupt += 1
        self.stats.events.append(f"corrupt: {reason}")
        self._cond.notify_all()

    def _take(self, payload: bytes, att_bytes: bytes | None, via: str) -> None:
        """Check one sample and take its line; never raises (it runs on a zenoh thread)."""
        now = time.time_ns()
        update = None
        with self._cond:
            self.stats.received += 1
            try:
                if len(payload) > MAX_PAYLOAD_BYTES:
                    raise InputError(f"payload of {len(payload)} bytes, above the limit of {MAX_PAYLOAD_BYTES}")
                att = Attachment.parse(att_bytes)
                if hashlib.sha256(payload).hexdigest() != att.sha256:
                    raise InputError("payload does not match its sha256")
                jump = self._sequence_jump(att)
                if jump is None:
                    self.stats.duplicates += 1
                    self._cond.notify_all()
                    return
                changed = self._latest is None or self._latest.content_hash != att.sha256
                msg = LineMessage.from_json(payload) if changed else None
            except InputError as exc:
                self._reject(str(exc))
                return
            except Exception as exc:  # anything else a hostile sample provokes: still one counted reason
                self._reject(f"{type(exc).__name__}: {str(exc)[:200]}")
                return
            if jump > 1:
                self.stats.gaps += 1
                self.stats.lost += jump - 1
                self.stats.events.append(f"gap: {jump - 1} sample(s) lost before seq {att.seq}")
            self._note_publisher(att)
            self._last = (att.publisher_id, att.seq)
            self._last_seen_ns = now
            if msg is not None:
                update = LineUpdate(msg, att, now, via)
                self._latest = update
                self.stats.lines += 1
            self._cond.notify_all()
        if update is not None and self._on_update is not None:
            self._on_update(update)

    def _sequence_jump(self, att: Attachment) -> int | None:
        """How far ``att.seq`` is ahead of its publisher's last one (1: next; 0: new publisher or
        new baseline); None for a duplicate; InputError for a jump too large to be loss."""
        if self._last is None or self._last[0] != att.publisher_id:
            if att.seq <= self._retired.get(att.publisher_id, 0):
                return None  # a replay (a late answer to a start query) of a replaced publisher's sample
            return 0
        last = self._last[1]
        if att.seq <= last:
            return None
        jump = att.seq - last
        if self._rebase:
            return 0
        if jump > MAX_SEQ_JUMP:
            raise InputError(f"seq jumps from {last} to {att.seq} on publisher {att.publisher_id} (more than "
                             f"{MAX_SEQ_JUMP}): a spoofed sample or a restart that kept its id; not taken")
        return jump

    def _note_publisher(self, att: Attachment) -> None:
        """Restart or conflict when the publisher id changes (caller holds the lock)."""
        self._rebase = False
        if self._last is None or self._last[0] == att.publisher_id:
            if self._alive:
                self._planner_left = False
            return
        old, new = self._last[0], att.publisher_id
        if new in self._retired:
            self.stats.conflicts += 1
            self.stats.events.append(f"conflict: publisher {new} is back after {old} took over: two planners "
                                     f"publish on '{self.key}'")
        elif self._planner_left:
            self.stats.restarts += 1
            self.stats.events.append(f"restart: publisher {old} → {new}")
        else:
            self.stats.conflicts += 1
            self.stats.events.append(f"conflict: publisher {new} on '{self.key}' while {old} is still up "
                                     "(a second planner, or a restart without liveliness)")
        self._retired[old] = self._last[1]
        self._retired.pop(new, None)
        self._planner_left = False

    def _on_liveliness(self, sample) -> None:
        import zenoh

        with self._cond:
            self._alive = sample.kind == zenoh.SampleKind.PUT
            if not self._alive:
                self._planner_left = True
            elif self._planner_left:
                self._rebase = True  # back after it was gone: its next sequence number is the new baseline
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
