"""ReliableSender: what is not acked is sent again, what is acked stops being pending, and
what never gets an ack is given up after a bounded number of tries."""

import threading
from collections import Counter

import numpy as np
import pytest

from common.bus import ReliableSender, wire

# every test talks through the router subprocess (tests/transport/conftest.py)
pytestmark = pytest.mark.slow

PLACEHOLDER = wire.Header("placeholder", "tool", "x", 0)  # send() restamps the header


def _proxy(i: int) -> wire.ProxyTrajectory:
    return wire.ProxyTrajectory(PLACEHOLDER, "reach", 0, i, f"t{i}", np.zeros((3, 2)))


class _Receiver:
    """Counts every copy received per trajectory id and keeps the last; acks when told to."""

    def __init__(self, bus, key: str) -> None:
        self.bus = bus
        self.copies: Counter = Counter()
        self.last: dict[str, wire.ProxyTrajectory] = {}
        self.changed = threading.Condition()
        bus.subscribe(key, wire.ProxyTrajectory, self._on_message)

    def _on_message(self, msg: wire.ProxyTrajectory) -> None:
        with self.changed:
            self.copies[msg.trajectory_id] += 1
            self.last[msg.trajectory_id] = msg
            self.changed.notify_all()

    def wait_copies(self, tid: str, n: int, timeout: float = 5.0) -> bool:
        with self.changed:
            return self.changed.wait_for(lambda: self.copies[tid] >= n, timeout)

    def ack(self, tid: str) -> None:
        self.bus.acknowledge(self.last[tid], role="embedding-learner", robot="3link-4link")


def test_unacked_is_resent_until_acked(make_bus) -> None:
    tx, rx = make_bus(), make_bus()
    sender = ReliableSender(tx, "source-agent", "3link", resend_after=0.1, max_tries=50)
    key = tx.keys.proxy("3link", "reach")
    sender.send(key, _proxy(0))  # nobody listens yet: lost, then re-sent
    receiver = _Receiver(rx, key)
    sender.send(key, _proxy(1))
    assert receiver.wait_copies("t0", 1) and receiver.wait_copies("t1", 2)
    assert sender.pending() == 2
    header = receiver.last["t1"].header
    assert (header.run_id, header.role, header.robot) == (tx.keys.run_id, "source-agent", "3link")
    receiver.ack("t0")
    receiver.ack("t1")
    assert sender.wait_all_acked(5.0)
    assert sender.pending() == 0 and sender.failed() == []


def test_gives_up_after_max_tries(make_bus) -> None:
    tx = make_bus()
    sender = ReliableSender(tx, "source-agent", "3link", resend_after=0.05, max_tries=2)
    key = tx.keys.proxy("3link", "nobody-listens")
    seq = sender.send(key, _proxy(7))
    assert not sender.wait_all_acked(5.0)
    assert sender.pending() == 0
    assert sender.failed() == [(key, "proxy_trajectory", seq)]
