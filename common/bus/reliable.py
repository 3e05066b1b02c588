"""Sending what must arrive: re-send until the receiver's ``Ack`` comes back."""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from dataclasses import dataclass

from common.bus import wire
from common.bus.session import Bus, quietly

log = logging.getLogger(__name__)


@dataclass
class _Outgoing:
    key: str
    kind: str
    seq: int
    payload: bytes
    tries: int
    last_sent: float


class ReliableSender:
    """Sends messages as (role, robot), keeps each until an Ack with its (kind, seq) arrives on
    `keys.ack(role, robot)`, and re-sends it every `resend_after` seconds, `max_tries` times
    at most (then it is counted in `failed()`). Receivers call `Bus.acknowledge(msg, ...)`
    and de-duplicate by trajectory id: a message may arrive more than once."""

    def __init__(
        self, bus: Bus, role: str, robot: str, *, resend_after: float = 1.0, max_tries: int = 10
    ) -> None:
        self._bus, self._role, self._robot = bus, role, robot
        self._resend_after, self._max_tries = resend_after, max_tries
        self._pending: dict[tuple[str, int], _Outgoing] = {}
        self._failed: list[_Outgoing] = []
        self._changed = threading.Condition()
        self._stop = threading.Event()
        bus.subscribe(bus.keys.ack(role, robot), wire.Ack, self._on_ack)
        self._thread = threading.Thread(target=self._resend_loop, name="resend", daemon=True)
        self._thread.start()
        bus.on_close(self.close)

    def send(self, key: str, msg: wire.Message) -> int:
        """Stamp `msg` with this sender's header and next seq, send it; returns the seq."""
        seq = self._bus.next_seq(self._role, self._robot)
        header = wire.Header(self._bus.keys.run_id, self._role, self._robot, seq)
        payload = wire.encode(dataclasses.replace(msg, header=header))
        out = _Outgoing(key, wire.kind_of(msg), seq, payload, 1, time.monotonic())
        with self._changed:
            self._pending[(out.kind, seq)] = out
        self._bus.publish_bytes(key, payload)
        return seq

    def _on_ack(self, ack: wire.Ack) -> None:
        with self._changed:
            acked = {(ack.acked_kind, seq) for seq in ack.seqs}
            for ident in acked:
                self._pending.pop(ident, None)
            self._failed = [o for o in self._failed if (o.kind, o.seq) not in acked]
            self._changed.notify_all()

    def pending(self) -> int:
        """How many sent messages await an ack."""
        with self._changed:
            return len(self._pending)

    def failed(self) -> list[tuple[str, str, int]]:
        """(key, kind, seq) of messages given up after `max_tries` sends."""
        with self._changed:
            return [(o.key, o.kind, o.seq) for o in self._failed]

    def wait_all_acked(self, timeout: float) -> bool:
        """Wait until nothing is pending; True if all sent messages were acked."""
        with self._changed:
            self._changed.wait_for(lambda: not self._pending, timeout)
            return not self._pending and not self._failed

    def _resend_loop(self) -> None:
        tick = min(0.1, self._resend_after / 4)
        while not self._stop.wait(tick):
            for out in self._due(time.monotonic()):
                quietly(lambda o=out: self._bus.publish_bytes(o.key, o.payload))

    def _due(self, now: float) -> list[_Outgoing]:
        """Messages to send again now; those out of tries move to `failed`."""
        due = []
        with self._changed:
            for ident, out in list(self._pending.items()):
                if now - out.last_sent < self._resend_after:
                    continue
                if out.tries >= self._max_tries:
                    log.warning("giving up on %s seq %d to %s", out.kind, out.seq, out.key)
                    self._failed.append(self._pending.pop(ident))
                    continue
                out.tries, out.last_sent = out.tries + 1, now
                due.append(out)
            self._changed.notify_all()
        return due

    def close(self) -> None:
        """Stop re-sending (pending messages stay counted)."""
        self._stop.set()
        if threading.current_thread() is not self._thread:
            self._thread.join(2.0)
