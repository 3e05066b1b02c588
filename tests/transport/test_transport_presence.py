"""Liveliness and late joiners: members already up are seen (history), a SIGKILLed process
is seen leaving within a couple of seconds, a late process gets the latest value by query."""

import queue
import time

import numpy as np
import pytest
from _procs import Child

from common.bus import wire

# every test talks through the router subprocess; some start children too
pytestmark = pytest.mark.slow

ALIVE_CHILD = """
    import sys
    from common.bus import Bus, ZenohSettings

    with Bus.open(ZenohSettings(mode="client", connect=(sys.argv[1],)), sys.argv[2]) as bus:
        bus.declare_alive("source-agent", "3link")
        print("alive", flush=True)
        sys.stdin.readline()
"""

LATE_QUERIER = """
    import sys
    from common.bus import wire
    from common.bus import Bus, ZenohSettings

    with Bus.open(ZenohSettings(mode="client", connect=(sys.argv[1],)), sys.argv[2]) as bus:
        key = bus.keys.latest_weights("3link", "4link")
        msg = bus.query_latest(key, wire.EmbeddingWeights, timeout=10.0)
        print("got", msg.version, msg.pairing_version, float(msg.g_params["w"].sum()), flush=True)
"""


def test_member_seen_joining_then_leaving_on_sigkill(router, make_bus) -> None:
    bus = make_bus()
    events = []
    with Child.python(ALIVE_CHILD, router, bus.keys.run_id) as child:
        child.expect("alive")
        presence = bus.watch_alive(events.append)  # after the child: seen through history
        assert presence.wait_for("source-agent", "3link", timeout=5.0), child.transcript()
        assert ("source-agent", "3link") in presence.members
        child.kill()
        killed = time.monotonic()
        assert presence.wait_for("source-agent", alive=False, timeout=3.0)
        assert time.monotonic() - killed < 2.0
    assert ("source-agent", "3link") not in presence.members


def test_two_processes_of_one_role_and_robot_are_tracked_apart(router, make_bus) -> None:
    """A second process of the same (role, robot) is seen joining (a source streams to it) and
    the member stays up until the last of them is gone."""
    bus = make_bus()
    seen: queue.Queue = queue.Queue()
    presence = bus.watch_alive(seen.put)
    with Child.python(ALIVE_CHILD, router, bus.keys.run_id) as first, \
            Child.python(ALIVE_CHILD, router, bus.keys.run_id) as second:
        first.expect("alive")
        second.expect("alive")
        joins = [seen.get(timeout=5.0) for _ in range(2)]
        assert all(e.joined for e in joins)
        assert len({e.instance for e in joins}) == 2
        assert presence.count("source-agent", "3link") == 2
        first.kill()
        left = seen.get(timeout=5.0)
        assert (left.joined, left.count) == (False, 1)
        assert ("source-agent", "3link") in presence.members, first.transcript()
        second.kill()
        assert presence.wait_for("source-agent", alive=False, timeout=3.0)
    assert presence.count("source-agent", "3link") == 0


def test_callback_reports_join_and_leave(make_bus) -> None:
    watcher, member = make_bus(), make_bus()
    seen: queue.Queue = queue.Queue()
    presence = watcher.watch_alive(seen.put)
    member.declare_alive("embedding-learner", "3link-4link")
    instance = str(member.session.info.zid())
    assert presence.wait_for("embedding-learner", "3link-4link", timeout=5.0)
    member.close()
    assert presence.wait_for("embedding-learner", alive=False, timeout=5.0)
    events = [seen.get(timeout=5.0) for _ in range(2)]  # the callback runs on a worker
    assert [(e.role, e.robot, e.joined, e.count) for e in events] == [
        ("embedding-learner", "3link-4link", True, 1),
        ("embedding-learner", "3link-4link", False, 0),
    ]
    assert events[0].instance == events[1].instance == instance


def _weights(bus, version: int) -> wire.EmbeddingWeights:
    return wire.EmbeddingWeights(
        bus.header("embedding-learner", "3link-4link"), "3link", "4link", "ifs", version,
        f_params={"w": np.ones((2, 3))}, g_params={"w": np.full((4, 3), float(version))},
        meta={"hidden": 3}, pairing_version=version - 1,
    )  # fmt: skip


def test_late_joiner_gets_latest_by_query(router, make_bus) -> None:
    bus = make_bus()
    latest = {"value": _weights(bus, 1)}
    bus.serve_latest(bus.keys.latest_weights("3link", "4link"), lambda: latest["value"])
    latest["value"] = _weights(bus, 3)  # the queryable answers whatever is current
    with Child.python(LATE_QUERIER, router, bus.keys.run_id) as child:
        line = child.expect("got")
        assert child.wait() == 0, child.transcript()
    assert line.split()[1:] == ["3", "2", str(4 * 3 * 3.0)]


def test_query_without_server_or_value_returns_none(make_bus) -> None:
    bus, other = make_bus(), make_bus()
    key = bus.keys.latest_pairing("3link", "4link")
    assert bus.query_latest(key, wire.Pairing, timeout=0.2) is None
    other.serve_latest(key, lambda: None)
    assert bus.query_latest(key, wire.Pairing, timeout=5.0) is None
