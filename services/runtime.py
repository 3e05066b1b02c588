"""What every service shares: its command line, its signals, its bus and its peers.

A service is a function ``body(service) -> exit code`` run by :func:`run_service`, which parses
nothing itself but does everything around the body: logging, SIGINT/SIGTERM turned into a stop
event, the Zenoh session opened from the flags (and always closed, or the process would never
exit), the liveliness token ``ifs/<run>/alive/<role>/<robot>/<instance>`` (declared by the body's
``service.announce()`` once it has subscribed), a log line whenever a peer joins
or leaves, and a one-line summary of refused messages at the end::

    ns = parse_run_args(service_parser("python -m services.source_agent", __doc__), argv)
    sys.exit(run_service("source-agent", "arm3", ns, body))

:class:`Streamer` is the part the two agents share: it keeps the messages one role must get and
sends them (re-sending until acked) each time a member of that role joins or rejoins.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from common.bus import (
    AliveEvent,
    Bus,
    ReliableSender,
    add_zenoh_args,
    retry_from_args,
    settings_from_args,
    wire,
)
from common.run.experiment import add_run_args

log = logging.getLogger("services")


def service_parser(prog: str, doc: str | None) -> argparse.ArgumentParser:
    """The flags every service takes: Zenoh endpoints and run id, and the run's options."""
    parser = argparse.ArgumentParser(prog=prog, description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_zenoh_args(parser)
    add_run_args(parser)
    parser.add_argument("--log-level", default="INFO", help="logging level (default INFO)")
    return parser


def configure_logging(level: str, role: str) -> None:
    """One format for every service's log: time, role, logger, message (on stderr)."""
    logging.basicConfig(level=level.upper(), stream=sys.stderr, force=True,
                        format=f"%(asctime)s {role} %(name)s: %(message)s")


class Service:
    """A running service: its bus, who it is, its stop event and its view of the peers."""

    def __init__(self, bus: Bus, role: str, robot: str, stopper: _Stopper) -> None:
        self.bus, self.role, self.robot = bus, role, robot
        self._stopper = stopper
        self.stop = stopper.event
        self._lock = threading.Lock()
        self._listeners: list[Callable[[AliveEvent], None]] = []
        self._keys: list[str] = []
        self.refused = 0
        self.presence = bus.watch_alive(self._on_alive)
        self._sender: ReliableSender | None = None
        self._token: Any = None

    def _on_alive(self, event: AliveEvent) -> None:
        if (event.role, event.robot) != (self.role, self.robot):
            log.info("peer %s %s/%s (%d up)", "joined" if event.joined else "left", event.role,
                     event.robot, event.count)
        with self._lock:
            listeners = list(self._listeners)
        for fn in listeners:
            fn(event)

    def announce(self) -> None:
        """Declare the liveliness token (call once subscribed: peers send on seeing it) and
        print "<role> up ..."."""
        self._token = self.bus.declare_alive(self.role, self.robot)
        print(f"{self.role} up: robot {self.robot}, run {self.bus.keys.run_id}", flush=True)

    def reannounce(self) -> None:
        """Withdraw the liveliness token and declare it again: peers see this process leave
        and join, and send it what they send a newcomer (a waiting target's way of asking
        for demos and weights again)."""
        if self._token is not None:
            self.bus.undeclare(self._token)
        self._token = self.bus.declare_alive(self.role, self.robot)
        log.info("announced again (asking the peers to send again)")

    def on_peer(self, fn: Callable[[AliveEvent], None]) -> None:
        """Call ``fn`` on every join and leave from now on, first with the members up now."""
        with self._lock:
            self._listeners.append(fn)
        for role, robot in self.presence.members:
            fn(AliveEvent(role, robot, joined=True, count=self.presence.count(role, robot)))

    def subscribe(self, key: str, kind: type, handler: Callable[[Any], None]) -> None:
        """Subscribe through the bus, remembering the key for the refusal count."""
        self._keys.append(key)
        self.bus.subscribe(key, kind, handler)

    def refuse(self, what: str, exc: Exception) -> None:
        """Count and log a message that decoded but does not fit this run."""
        with self._lock:
            self.refused += 1
            count = self.refused
        if count <= 10 or count % 100 == 0:
            log.warning("refused %s (#%d): %s", what, count, exc)

    def rejected(self) -> int:
        """Messages refused so far: undecodable or invalid ones plus those `refuse`d."""
        return sum(self.bus.rejected(k) for k in set(self._keys)) + self.refused

    def sender(self) -> ReliableSender:
        """This service's one ReliableSender (created on first use)."""
        if self._sender is None:
            self._sender = ReliableSender(self.bus, self.role, self.robot)
            self._keys.append(self.bus.keys.ack(self.role, self.robot))
        return self._sender

    def header(self) -> wire.Header:
        """A header for a message this service sends now."""
        return self.bus.header(self.role, self.robot)

    @contextlib.contextmanager
    def interruptible(self) -> Iterator[None]:
        """Within this block a stop signal interrupts the main thread at once (Stopped)."""
        if self.stop.is_set():
            raise Stopped(0)
        self._stopper.interruptible = True
        try:
            yield
        finally:
            self._stopper.interruptible = False


class Streamer:
    """Sends each role its messages whenever a member of that role is (or comes) up.

    Messages go through the service's ReliableSender (re-sent until acked); a rejoining peer
    gets everything again and de-duplicates by trajectory id.
    """

    def __init__(self, service: Service) -> None:
        self._service = service
        self._lock = threading.Lock()
        self._outbox: dict[str, list[tuple[str, wire.Message]]] = {}
        service.on_peer(self._on_peer)

    def offer(self, role: str, items: Sequence[tuple[str, wire.Message]]) -> None:
        """From now on, send ``items`` ((key, message) pairs) to every member of ``role``."""
        with self._lock:
            self._outbox[role] = list(items)
        if any(r == role for r, _ in self._service.presence.members):
            self._send(role)

    def _on_peer(self, event: AliveEvent) -> None:
        if event.joined:
            self._send(event.role)

    def _send(self, role: str) -> None:
        with self._lock:
            items = list(self._outbox.get(role, ()))
        if not items:
            return
        sender = self._service.sender()
        for key, msg in items:
            sender.send(key, msg)
        log.info("sent %d messages to %s", len(items), role)


class Stopped(BaseException):
    """Raised in the main thread by SIGINT/SIGTERM while it runs an interruptible step."""


class _Stopper:
    """SIGINT/SIGTERM set ``event``; inside ``interruptible()`` they also raise Stopped, so a
    long computation (learning a skill) does not delay the exit."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.interruptible = False
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._handle)

    def _handle(self, signum: int, _frame: object) -> None:
        log.info("%s received: stopping", signal.Signals(signum).name)
        self.event.set()
        if self.interruptible:
            self.interruptible = False
            raise Stopped(signum)


def run_service(role: str, robot: str, ns: argparse.Namespace,
                body: Callable[[Service], int]) -> int:
    """Run ``body`` as (role, robot) on a bus opened from ``ns``; its exit code, 1 if it
    raised or the session cannot open. The body calls ``service.announce()`` when ready."""
    configure_logging(ns.log_level, role)
    stopper = _Stopper()
    try:
        bus = Bus.open(settings_from_args(ns), ns.run_id, retry_from_args(ns))
    except (RuntimeError, ValueError) as exc:
        log.error("%s", exc)
        return 1
    with bus:
        service = Service(bus, role, robot, stopper)
        try:
            code = body(service)
        except Stopped:
            log.info("interrupted")
            code = 0
        except Exception:
            log.exception("%s failed", role)
            code = 1
        log.info("refused %d messages in all", service.rejected())
    print(f"{role} stopped (exit {code})", flush=True)
    return code
