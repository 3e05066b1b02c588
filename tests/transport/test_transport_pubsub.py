"""Publish/subscribe across processes through a router: BLOCK delivery is whole and in order,
invalid payloads are counted and dropped without disturbing the valid stream."""

import queue
import threading

import numpy as np
import pytest
from _procs import Child

from common.bus import wire

# every test talks through the router subprocess; one starts a publisher too
pytestmark = pytest.mark.slow

N_BEFORE, N_AFTER = 250, 250

PUBLISHER = """
    import sys
    import numpy as np
    from common.bus import wire
    from common.bus import Bus, ZenohSettings

    endpoint, run_id = sys.argv[1], sys.argv[2]
    n_before, n_after = int(sys.argv[3]), int(sys.argv[4])
    with Bus.open(ZenohSettings(mode="client", connect=(endpoint,)), run_id) as bus:
        key = bus.keys.proxy("3link", "reach")
        assert bus.wait_matched(key, 10.0), "no subscriber"

        def proxy(i, header):
            states = np.full((50, 6), float(i))
            return wire.ProxyTrajectory(header, "reach", 0, i, f"t{i}", states)

        def send(i):
            bus.publish(key, proxy(i, bus.header("source-agent", "3link")))

        for i in range(n_before):
            send(i)
        bus.publish_bytes(key, b"\\xc1 not msgpack")
        bus.publish_bytes(key, wire.encode(wire.Ack(bus.header("tool", "x"), "ack")))
        other_run = wire.Header("other-run", "source-agent", "3link", 0)  # wrong run id
        bus.publish_bytes(key, wire.encode(proxy(0, other_run)))
        for i in range(n_before, n_before + n_after):
            send(i)
        print("sent", flush=True)
        sys.stdin.readline()  # keep the session open until the test has everything
"""


def _next(sub, child: Child):
    """The next message, or a failure that shows what the child printed."""
    try:
        return sub.get(timeout=10.0)
    except queue.Empty:
        raise AssertionError(f"no message; child said:\n{child.transcript()}") from None


def test_messages_arrive_whole_and_garbage_is_rejected(router, make_bus) -> None:
    bus = make_bus()
    pattern = bus.keys.proxy("*", "*")
    sub = bus.subscribe(pattern, wire.ProxyTrajectory)
    args = (router, bus.keys.run_id, str(N_BEFORE), str(N_AFTER))
    with Child.python(PUBLISHER, *args) as child:
        got = [_next(sub, child) for _ in range(N_BEFORE + N_AFTER)]
        child.expect("sent")
        child.send()
        assert child.wait() == 0, child.transcript()
    assert [m.sample for m in got] == list(range(N_BEFORE + N_AFTER))
    assert all(np.all(m.states == m.sample) and m.states.shape == (50, 6) for m in got)
    assert {m.header.role for m in got} == {"source-agent"}
    assert sub.rejected == 3 and bus.rejected(pattern) == 3
    assert sub.received == N_BEFORE + N_AFTER
    assert sub.queue.empty()


def test_handler_runs_off_the_zenoh_thread(make_bus) -> None:
    rx, tx = make_bus(), make_bus()
    seen: queue.Queue = queue.Queue()
    rx.subscribe(
        rx.keys.progress("4link"),
        wire.Progress,
        lambda m: seen.put((m, threading.current_thread().name)),
    )
    key = tx.keys.progress("4link")
    assert tx.wait_matched(key, 5.0)
    tx.publish(
        key,
        wire.Progress(
            tx.header("target-agent", "4link"), "4link", "press", "ifs", 1, 0.5, -1.0, 2, 10
        ),
    )
    msg, thread = seen.get(timeout=5.0)
    assert msg.iteration == 1 and msg.weights_version == 2
    assert thread.startswith("sub ")
