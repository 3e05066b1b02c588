"""Who is up: the members of a run, kept current from Zenoh liveliness tokens."""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import zenoh

from common.bus.keys import ANY, Keys
from common.bus.subscription import Worker


@dataclass(frozen=True)
class AliveEvent:
    """A process of (role, robot) joined (its liveliness token appeared) or left (its session
    ended); `instance` names the process (its session id), `count` how many processes of
    (role, robot) are up after the event."""

    role: str
    robot: str
    joined: bool
    instance: str = ""
    count: int = 0


class Presence:
    """The live members of a run, kept current from liveliness tokens (history and a query of
    the current tokens, so members already up are reported first; each process once).
    `callback(AliveEvent)` runs on a worker thread, once per process joining or leaving. A
    (role, robot) is a member while at least one of its processes is up."""

    def __init__(self, keys: Keys, callback: Callable[[AliveEvent], None] | None) -> None:
        self._keys = keys
        self._instances: dict[tuple[str, str], set[str]] = {}
        self._changed_at: dict[tuple[str, str, str], float] = {}
        self._missed: dict[tuple[str, str, str], int] = {}
        self._changed = threading.Condition()
        self._events: queue.Queue = queue.Queue()
        self._worker = Worker("presence", self._events, callback) if callback else None

    def on_sample(self, sample: zenoh.Sample) -> None:
        """Zenoh callback: update the member set, enqueue the event; never raises."""
        parsed = self._keys.parse_alive(str(sample.key_expr))
        if parsed is not None:
            self._apply(parsed, sample.kind == zenoh.SampleKind.PUT)

    def reconcile(self, current: Iterable[str], asked_at: float) -> None:
        """Bring the member set in line with the tokens a query begun at ``asked_at``
        (``time.monotonic()``) found: the subscriber has been seen to miss a token, and with
        it the token's end. A member absent from two such answers in a row has left; nothing
        that changed since the query began is undone."""
        found = {p for key in current if (p := self._keys.parse_alive(key)) is not None}
        with self._changed:
            known = {(r, b, i) for (r, b), up in self._instances.items() for i in up}
            fresh = {m for m in found | known if self._changed_at.get(m, -1.0) >= asked_at}
            for member in known - found - fresh:
                self._missed[member] = self._missed.get(member, 0) + 1
            for member in known & found:
                self._missed.pop(member, None)
            gone = {m for m, n in self._missed.items() if n >= 2}
        for member in sorted(found - known - fresh):
            self._apply(member, True)
        for member in sorted(gone):
            self._apply(member, False)

    def _apply(self, member: tuple[str, str, str], joined: bool) -> None:
        role, robot, instance = member
        with self._changed:
            up = self._instances.get((role, robot), set())
            if (instance in up) == joined:  # seen twice (history and query): one event
                return
            up = up | {instance} if joined else up - {instance}
            if up:
                self._instances[(role, robot)] = up
            else:
                del self._instances[(role, robot)]
            self._changed_at[member] = time.monotonic()
            self._missed.pop(member, None)
            count = len(up)
            self._changed.notify_all()
        if self._worker is not None:
            self._events.put(AliveEvent(role, robot, joined, instance, count))

    @property
    def members(self) -> frozenset[tuple[str, str]]:
        """The (role, robot) pairs with at least one process alive now."""
        with self._changed:
            return frozenset(self._instances)

    def count(self, role: str, robot: str) -> int:
        """How many processes of (role, robot) are alive now."""
        with self._changed:
            return len(self._instances.get((role, robot), ()))

    def wait_for(
        self, role: str, robot: str = ANY, *, alive: bool = True, timeout: float = 5.0
    ) -> bool:
        """Wait until some `role` (with `robot`, unless ANY) is alive (or, alive=False, none
        is); True if that happened within `timeout` seconds."""

        def present() -> bool:
            return any(r == role and robot in (ANY, b) for r, b in self._instances)

        with self._changed:
            return self._changed.wait_for(lambda: present() == alive, timeout)

    def stop(self) -> None:
        if self._worker is not None:
            self._worker.stop()
