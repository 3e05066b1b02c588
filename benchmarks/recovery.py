"""How long recovery takes (issue 37), p50 and max over ``--tries`` (default 5):

- router outage: a router (``python -m services.router``) SIGKILLed and started again on the
  same port, as ``run_local.py``'s supervisor does (without its 0.5 s backoff): the time from
  the new router's start to (a) its "router up" line, (b) a message put by one client session
  reaching another again, (c) the first client's liveliness token seen again by the second;
- a restarted service: an embedding learner SIGKILLed and started again (a cold interpreter
  importing torch and MuJoCo): the time from its start to its liveliness token being seen by an
  observer, i.e. back in the run.

The baseline, measured in the same run: a message between the two clients before any outage.

    .venv/bin/python benchmarks/recovery.py [--tries 5]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from common.bus import Bus, ZenohSettings, wire  # noqa: E402
from common.run.threads import child_env  # noqa: E402
from tests.transport._procs import loopback_endpoint  # noqa: E402

ENV = child_env()


def _start(argv: list[str], wait_for: str | None) -> tuple[subprocess.Popen, float]:
    """Start ``python argv``; the process and the seconds until a line holding ``wait_for``."""
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=ENV, cwd=ROOT)
    took = 0.0
    if wait_for is not None:
        assert proc.stdout is not None
        for line in proc.stdout:
            if wait_for in line:
                took = time.monotonic() - t0
                break
        else:
            raise RuntimeError(f"{argv} ended before {wait_for!r}")
        threading.Thread(target=proc.stdout.read, daemon=True).start()  # keep draining
    return proc, took


def _kill(proc: subprocess.Popen) -> None:
    proc.kill()
    proc.wait()


def _wait(cond: threading.Event, timeout: float = 60.0) -> None:
    if not cond.wait(timeout):
        raise RuntimeError("timed out")


def router_outage(tries: int) -> dict[str, list[float]]:
    """Kill and restart the router ``tries`` times; the three times per try (s)."""
    endpoint = loopback_endpoint()
    router_argv = ["-m", "services.router", "--listen", endpoint]
    router, _ = _start(router_argv, "router up")
    settings = ZenohSettings(mode="client", connect=(endpoint,))
    got, back = threading.Event(), threading.Event()
    out: dict[str, list[float]] = {"router up": [], "delivery": [], "liveliness": [],
                                   "baseline delivery": []}
    with Bus.open(settings, "bench") as a, Bus.open(settings, "bench") as b:
        key = a.keys.progress("arm4")
        b.subscribe(key, wire.Progress, lambda _m: got.set())
        b.watch_alive(lambda e: back.set() if e.joined and e.robot == "bench-a" else None)
        a.declare_alive("tool", "bench-a")
        _wait(back)

        def put() -> None:
            a.publish(key, wire.Progress(a.header("tool", "bench-a"), "arm4", "button",
                                         "ifs", 0, 0.0, 0.0, -1, 1))

        got.clear()
        t0 = time.monotonic()
        put()
        _wait(got)
        out["baseline delivery"].append(time.monotonic() - t0)
        for _ in range(tries):
            _kill(router)
            got.clear()
            back.clear()
            t0 = time.monotonic()
            router, up = _start(router_argv, "router up")
            out["router up"].append(up)
            while not got.is_set():
                put()
                got.wait(0.01)
            out["delivery"].append(time.monotonic() - t0)
            _wait(back)
            out["liveliness"].append(time.monotonic() - t0)
    _kill(router)
    return out


def service_restart(tries: int) -> list[float]:
    """Kill and restart an embedding learner ``tries`` times; start → token seen (s)."""
    endpoint = loopback_endpoint()
    router, _ = _start(["-m", "services.router", "--listen", endpoint], "router up")
    settings = ZenohSettings(mode="client", connect=(endpoint,))
    joined = threading.Event()
    times = []
    with tempfile.TemporaryDirectory() as tmp, Bus.open(settings, "bench") as observer:
        observer.watch_alive(
            lambda e: joined.set() if e.joined and e.role == "embedding-learner" else None)
        argv = ["-m", "services.embedding_learner", "--connect", endpoint, "--zenoh-mode",
                "client", "--run-id", "bench", "--data-dir", tmp]
        learner = None
        for _ in range(tries + 1):  # the first start warms the page cache: not counted
            if learner is not None:
                _kill(learner)
            joined.clear()
            t0 = time.monotonic()
            learner, _ = _start(argv, None)
            _wait(joined)
            times.append(time.monotonic() - t0)
        _kill(learner)
    _kill(router)
    return times[1:]


def _fmt(values: list[float]) -> str:
    return f"p50 {statistics.median(values):.2f} s, max {max(values):.2f} s (n={len(values)})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=5)
    ns = parser.parse_args(argv)
    outage = router_outage(ns.tries)
    print(f"baseline: a message between two clients: "
          f"{outage['baseline delivery'][0] * 1000:.1f} ms")
    print(f"router restarted on the same port → 'router up': {_fmt(outage['router up'])}")
    print(f"router restarted → messages delivered again: {_fmt(outage['delivery'])}")
    print(f"router restarted → a client's liveliness token seen again: "
          f"{_fmt(outage['liveliness'])}")
    print(f"learner restarted → back in the run (its token seen): "
          f"{_fmt(service_restart(ns.tries))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
