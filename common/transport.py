"""The Zenoh transport: the one module that opens sessions and names keys.

Services never import zenoh themselves. They build a `Bus` from command-line settings, publish
`common.wire` messages on keys from `Keys`, and receive decoded, validated messages from a queue
or a handler that runs on a worker thread (Zenoh callbacks only decode and enqueue, so a slow
consumer never stalls the network). Usage::

    parser = argparse.ArgumentParser(); add_zenoh_args(parser); ns = parser.parse_args()
    with Bus.open(settings_from_args(ns), ns.run_id) as bus:
        bus.declare_alive("embedding-learner", "3link-4link")
        sub = bus.subscribe(bus.keys.proxy("*", "*"), wire.ProxyTrajectory)
        bus.serve_latest(bus.keys.latest_weights("3link", "4link"), lambda: current_weights)
        msg = sub.get(timeout=5.0)          # queue.Empty if nothing came
        bus.acknowledge(msg, role="embedding-learner", robot="3link-4link")

Delivery: publishers use reliable links and `CongestionControl.BLOCK`; where a message must
arrive even if its sender exits right after `put`, send it with `ReliableSender`, which
re-sends until the receiver's `Ack` comes back.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import logging
import queue
import re
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import zenoh

from common import wire

log = logging.getLogger(__name__)

MODES = ("peer", "client", "router")
DEFAULT_LISTEN = ("tcp/127.0.0.1:0",)
DEFAULT_RUN_ID = "local"
ANY = "*"
LIVELINESS_QUERY_S = 2.0  # how long watch_alive waits for the current tokens
RECONCILE_S = 1.0  # how often watch_alive asks for the current tokens again
_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.:+=-]{0,63}")


# ----------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class ZenohSettings:
    """How to open a Zenoh session. A `None` field is left to the config file if one is given,
    else takes the safe default: peer mode, listening on 127.0.0.1 only, no multicast scouting
    (processes find each other through explicit `connect` endpoints or a router)."""

    mode: str | None = None
    """"peer", "client" or "router"; None: the file's, else "peer"."""
    connect: tuple[str, ...] = ()
    """Endpoints to connect to, e.g. "tcp/127.0.0.1:7447" (a router or a listening peer)."""
    listen: tuple[str, ...] | None = None
    """Endpoints to listen on; None: the file's, else 127.0.0.1 on a free port (not clients)."""
    config_file: str | None = None
    """A Zenoh JSON5 config file to start from; the fields above override it."""
    multicast_scouting: bool | None = None
    """None: the file's, else off."""

    def __post_init__(self) -> None:
        if self.mode is not None and self.mode not in MODES:
            raise ValueError(f"zenoh mode {self.mode!r} is not one of {MODES}")
        for endpoint in (*self.connect, *(self.listen or ())):
            if not isinstance(endpoint, str) or "/" not in endpoint:
                raise ValueError(f"endpoint {endpoint!r} is not like 'tcp/127.0.0.1:7447'")

    def overrides(self) -> dict[str, Any]:
        """The config entries these settings write over the file (or Zenoh's defaults)."""
        from_file = self.config_file is not None
        out: dict[str, Any] = {}
        if self.mode is not None or not from_file:
            out["mode"] = self.mode or "peer"
        if self.connect:
            out["connect/endpoints"] = list(self.connect)
        if self.listen is not None:
            out["listen/endpoints"] = list(self.listen)
        elif not from_file and out["mode"] != "client":
            out["listen/endpoints"] = list(DEFAULT_LISTEN)
        if self.multicast_scouting is not None or not from_file:
            out["scouting/multicast/enabled"] = bool(self.multicast_scouting)
        return out

    def to_config(self) -> zenoh.Config:
        """A zenoh.Config: the file (if any) with `overrides()` inserted."""
        config = zenoh.Config.from_file(self.config_file) if self.config_file else zenoh.Config()
        for key, value in self.overrides().items():
            config.insert_json5(key, json.dumps(value))
        return config


def _endpoints(values: Iterable[str]) -> tuple[str, ...]:
    """Flatten repeated and comma-separated endpoint flags."""
    return tuple(e.strip() for v in values for e in v.split(",") if e.strip())


def add_zenoh_args(parser: argparse.ArgumentParser) -> None:
    """Add the flags every service shares: --connect, --listen, --zenoh-mode, --zenoh-config,
    --run-id."""
    group = parser.add_argument_group("zenoh")
    group.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    group.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to listen on (repeatable; default tcp/127.0.0.1:0)",
    )
    group.add_argument(
        "--zenoh-mode",
        choices=MODES,
        default=None,
        help="session mode (default: peer, or the config file's)",
    )
    group.add_argument(
        "--zenoh-config",
        default=None,
        metavar="FILE",
        help="Zenoh JSON5 config file; the flags above override it",
    )
    group.add_argument(
        "--run-id",
        default=DEFAULT_RUN_ID,
        type=_run_id_arg,
        help=f"run namespace: keys live under ifs/<run-id>/ (default {DEFAULT_RUN_ID})",
    )


def _run_id_arg(text: str) -> str:
    try:
        return validate_name(text, "run id")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def settings_from_args(ns: argparse.Namespace) -> ZenohSettings:
    """ZenohSettings from flags added by `add_zenoh_args`."""
    return ZenohSettings(
        mode=ns.zenoh_mode,
        connect=_endpoints(ns.connect),
        listen=_endpoints(ns.listen) or None,
        config_file=ns.zenoh_config,
    )


def open_session(settings: ZenohSettings) -> zenoh.Session:
    """Open a Zenoh session; failure (bad config, no router reachable) says which settings."""
    try:
        return zenoh.open(settings.to_config())
    except zenoh.ZError as exc:
        raise RuntimeError(f"cannot open a Zenoh session with {settings}: {exc}") from exc


# ----------------------------------------------------------------------------- keys


def validate_name(name: str, what: str = "name") -> str:
    """`name` if it is safe as one key-expression chunk: 1-64 of [A-Za-z0-9_.:+=-], not
    starting with a punctuation mark (so no '/', '*', '$', '#', '?', '@')."""
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise ValueError(f"{what} {name!r} must be 1-64 chars of [A-Za-z0-9_.:+=-]")
    return name


def _chunk(name: str, what: str) -> str:
    return name if name == ANY else validate_name(name, what)


def _role(role: str) -> str:
    if role != ANY and role not in wire.ROLES:
        raise ValueError(f"role {role!r} is not one of {wire.ROLES}")
    return role


class Keys:
    """Every key expression of one run, under `ifs/<run_id>/`. Pass `ANY` ("*") for a chunk
    to get a subscription pattern; publishing on a pattern is refused by `Bus`.

    ===========================================  ==================  =======================
    key expression                               message             how
    ===========================================  ==================  =======================
    ifs/<run>/proxy/<robot>/<task>               ProxyTrajectory     put, acked
    ifs/<run>/test/<robot>/<task>                TestTrajectory      put, acked
    ifs/<run>/weights/<source>/<target>          EmbeddingWeights    put on each version
    ifs/<run>/pairing/<source>/<target>          Pairing             put on each version
    ifs/<run>/progress/<robot>                   Progress            put per iteration
    ifs/<run>/results/<robot>                    Results             put at the end
    ifs/<run>/ack/<role>/<robot>                 Ack                 put to the sender
    ifs/<run>/latest/weights/<source>/<target>   EmbeddingWeights    queryable (late joiners)
    ifs/<run>/latest/pairing/<source>/<target>   Pairing             queryable (late joiners)
    ifs/<run>/alive/<role>/<robot>/<instance>    (none)              liveliness token
    ===========================================  ==================  =======================
    """

    def __init__(self, run_id: str) -> None:
        self.run_id = validate_name(run_id, "run id")
        self.root = f"ifs/{self.run_id}"

    def _key(self, *chunks: str) -> str:
        return "/".join((self.root, *chunks))

    def proxy(self, robot: str, task: str) -> str:
        """Proxy-skill trajectories of `robot` on `task` (ProxyTrajectory)."""
        return self._key("proxy", _chunk(robot, "robot"), _chunk(task, "task"))

    def test(self, robot: str, task: str) -> str:
        """The source's optimal test-skill trajectories (TestTrajectory)."""
        return self._key("test", _chunk(robot, "robot"), _chunk(task, "task"))

    def weights(self, source: str, target: str) -> str:
        """Each new version of f and g (EmbeddingWeights)."""
        return self._key("weights", _chunk(source, "source"), _chunk(target, "target"))

    def pairing(self, source: str, target: str) -> str:
        """Each new pairing between the robots' trajectories (Pairing)."""
        return self._key("pairing", _chunk(source, "source"), _chunk(target, "target"))

    def progress(self, robot: str) -> str:
        """Per-iteration progress of `robot` (Progress)."""
        return self._key("progress", _chunk(robot, "robot"))

    def results(self, robot: str) -> str:
        """The final summary of `robot`'s run (Results)."""
        return self._key("results", _chunk(robot, "robot"))

    def ack(self, role: str, robot: str) -> str:
        """Acks addressed to the sender (role, robot) of the acknowledged messages (Ack)."""
        return self._key("ack", _role(role), _chunk(robot, "robot"))

    def latest_weights(self, source: str, target: str) -> str:
        """Queryable answering the current EmbeddingWeights, for late joiners."""
        return self._key("latest", "weights", _chunk(source, "source"), _chunk(target, "target"))

    def latest_pairing(self, source: str, target: str) -> str:
        """Queryable answering the current Pairing, for late joiners."""
        return self._key("latest", "pairing", _chunk(source, "source"), _chunk(target, "target"))

    def alive(self, role: str, robot: str, instance: str = ANY) -> str:
        """Liveliness token of one running process (`instance`: its session's id) of
        (role, robot); one token per process, so two of the same (role, robot) stay apart."""
        return self._key("alive", _role(role), _chunk(robot, "robot"),
                         _chunk(instance, "instance"))

    def parse_alive(self, key: str) -> tuple[str, str, str] | None:
        """(role, robot, instance) from a liveliness key of this run, None if it is not one."""
        parts = key.split("/")
        if len(parts) != 6 or "/".join(parts[:3]) != self._key("alive"):
            return None
        return parts[3], parts[4], parts[5]


# ----------------------------------------------------------------------------- workers


class _Worker:
    """A daemon thread that calls `fn(item)` for each item put in `queue`, logging errors."""

    _STOP = object()

    def __init__(self, name: str, items: queue.Queue, fn: Callable[[Any], None]) -> None:
        self._items, self._fn = items, fn
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while (item := self._items.get()) is not self._STOP:
            try:
                self._fn(item)
            except Exception:
                log.exception("handler %s failed", self._thread.name)

    def stop(self, timeout: float = 2.0) -> None:
        self._items.put(self._STOP)
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)


class Subscription:
    """One subscriber. Its Zenoh callback only decodes and enqueues valid messages into
    `queue`; with a `handler`, a worker thread drains the queue into it. Invalid payloads are
    counted in `rejected` and logged, never raised into Zenoh."""

    def __init__(self, key: str, kind: type, run_id: str, handler: Callable | None) -> None:
        self.key, self.kind, self._run_id = key, kind, run_id
        self.queue: queue.Queue = queue.Queue()
        self.received = 0
        self.rejected = 0
        self._lock = threading.Lock()
        self._worker = _Worker(f"sub {key}", self.queue, handler) if handler else None

    def on_sample(self, sample: zenoh.Sample) -> None:
        """Zenoh callback: decode, check the run id, enqueue; never raises."""
        if sample.kind != zenoh.SampleKind.PUT:
            return
        try:
            msg = wire.decode(sample.payload.to_bytes(), self.kind)
            if msg.header.run_id != self._run_id:
                raise wire.WireError(f"run id {msg.header.run_id!r} is not {self._run_id!r}")
        except Exception as exc:  # anything at all: a Zenoh callback must not raise
            self._reject(str(sample.key_expr), exc)
            return
        with self._lock:
            self.received += 1
        self.queue.put(msg)

    def _reject(self, key: str, exc: Exception) -> None:
        with self._lock:
            self.rejected += 1
            count = self.rejected
        if count <= 10 or count % 100 == 0:
            log.warning("rejected message #%d on %s: %s", count, key, exc)

    def get(self, timeout: float | None = None) -> Any:
        """The next message (only without a handler); raises queue.Empty after `timeout`."""
        return self.queue.get(timeout=timeout)

    def stop(self) -> None:
        if self._worker is not None:
            self._worker.stop()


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
        self._worker = _Worker("presence", self._events, callback) if callback else None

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


# ----------------------------------------------------------------------------- the bus


def _wait_matching(entity: Any, timeout: float) -> bool:
    """Wait until a publisher (querier) has matching subscribers (queryables)."""
    matched = threading.Event()
    listener = entity.declare_matching_listener(
        lambda status: matched.set() if status.matching else None
    )
    try:
        return entity.matching_status.matching or matched.wait(timeout)
    finally:
        listener.undeclare()


class Bus:
    """One Zenoh session of one run: publish, subscribe, serve and query latest values,
    liveliness. Use as a context manager: closing it closes the session, without which the
    process cannot exit (Zenoh's callback threads are not daemons)."""

    def __init__(self, session: zenoh.Session, run_id: str) -> None:
        self.session = session
        self.keys = Keys(run_id)
        self._lock = threading.Lock()
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._subscriptions: list[Subscription] = []
        self._declared: list[Any] = []
        self._stoppers: list[Callable[[], None]] = []
        self._seqs: dict[tuple[str, str], itertools.count] = {}
        self._closed = False

    @classmethod
    def open(cls, settings: ZenohSettings, run_id: str = DEFAULT_RUN_ID) -> Bus:
        """Open a session with `settings` for run `run_id`."""
        Keys(run_id)  # validate before opening anything
        return cls(open_session(settings), run_id)

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # -- identity

    def next_seq(self, role: str, robot: str) -> int:
        """The next sequence number for messages sent as (role, robot) from this process."""
        with self._lock:
            counter = self._seqs.setdefault((role, robot), itertools.count())
            return next(counter)

    def header(self, role: str, robot: str) -> wire.Header:
        """A header for a new message sent as (role, robot), with the next sequence number."""
        return wire.Header(self.keys.run_id, role, robot, self.next_seq(role, robot))

    # -- publish / subscribe

    def _publisher(self, key: str) -> zenoh.Publisher:
        if any(c in key for c in "*$#?"):
            raise ValueError(f"cannot publish on the pattern {key!r}")
        with self._lock:
            if key not in self._publishers:
                self._publishers[key] = self.session.declare_publisher(
                    key,
                    congestion_control=zenoh.CongestionControl.BLOCK,
                    reliability=zenoh.Reliability.RELIABLE,
                )
            return self._publishers[key]

    def publish(self, key: str, msg: wire.Message) -> None:
        """Validate, encode and put `msg` on `key` (reliable, BLOCK congestion control)."""
        self.publish_bytes(key, wire.encode(msg))

    def publish_bytes(self, key: str, payload: bytes) -> None:
        """Put already encoded bytes on `key` (for re-sends and tools)."""
        self._publisher(key).put(payload)

    def wait_matched(self, key: str, timeout: float = 5.0) -> bool:
        """Wait until some subscriber matches `key`; True if one did within `timeout`."""
        return _wait_matching(self._publisher(key), timeout)

    def subscribe(self, key: str, kind: type, handler: Callable | None = None) -> Subscription:
        """Receive valid `kind` messages on `key` (a pattern is fine): from the returned
        Subscription's queue (unbounded), or, with `handler`, passed to it on a worker thread
        (then don't also read the queue)."""
        sub = Subscription(key, kind, self.keys.run_id, handler)
        self._declare(self.session.declare_subscriber(key, sub.on_sample), sub.stop)
        with self._lock:
            self._subscriptions.append(sub)
        return sub

    def rejected(self, key: str) -> int:
        """How many invalid payloads the subscriptions on `key` dropped."""
        with self._lock:
            return sum(s.rejected for s in self._subscriptions if s.key == key)

    def acknowledge(self, msg: wire.Message, *, role: str, robot: str) -> None:
        """Tell the sender of `msg` that (role, robot) received it (an Ack on its ack key)."""
        tid = getattr(msg, "trajectory_id", None)
        ack = wire.Ack(
            self.header(role, robot),
            acked_kind=wire.kind_of(msg),
            seqs=(msg.header.seq,),
            trajectory_ids=(tid,) if tid else (),
        )
        self.publish(self.keys.ack(msg.header.role, msg.header.robot), ack)

    # -- latest values

    def serve_latest(self, key: str, provider: Callable[[], wire.Message | None]) -> None:
        """Answer queries on `key` with the encoded `provider()` (no reply while it is None)."""

        def answer(query: zenoh.Query) -> None:
            try:
                msg = provider()
                if msg is not None:
                    query.reply(key, wire.encode(msg))
            except Exception:
                log.exception("serving %s failed", key)

        self._declare(self.session.declare_queryable(key, answer))

    def query_latest(self, key: str, kind: type, timeout: float = 5.0) -> wire.Message | None:
        """The value served on `key`: waits up to `timeout` for a queryable to appear, then
        asks; of several valid replies the highest `version` (else seq) wins; None if none."""
        querier = self.session.declare_querier(key, timeout=timeout)
        try:
            if not _wait_matching(querier, timeout):
                return None
            return _best(_decoded_replies(querier.get(), kind, key))
        finally:
            querier.undeclare()

    # -- liveliness

    def declare_alive(self, role: str, robot: str) -> None:
        """Announce (role, robot) until this bus closes or the process dies; the token's key
        ends with this session's id, so that a second process of the same (role, robot) is seen
        joining and leaving on its own."""
        key = self.keys.alive(role, robot, str(self.session.info.zid()))
        self._declare(self.session.liveliness().declare_token(key))

    def watch_alive(self, callback: Callable[[AliveEvent], None] | None = None) -> Presence:
        """Track the run's members, current ones included; see `Presence`."""
        presence = Presence(self.keys, callback)
        pattern = self.keys.alive(ANY, ANY, ANY)
        sub = self.session.liveliness().declare_subscriber(
            pattern, presence.on_sample, history=True
        )
        self._declare(sub, presence.stop)
        # The subscriber's history once missed a token declared well before it (a peer up
        # for seconds never reported, nor its end); ask for the current tokens too, now and
        # every RECONCILE_S (Presence.reconcile). Twice seen is one join.
        for reply in self.session.liveliness().get(pattern, timeout=LIVELINESS_QUERY_S):
            if reply.ok is not None:
                presence.on_sample(reply.ok)
        stop = threading.Event()
        thread = threading.Thread(target=self._reconcile_loop, args=(presence, pattern, stop),
                                  name="presence-reconcile", daemon=True)
        thread.start()
        self.on_close(lambda: (stop.set(), thread.join(LIVELINESS_QUERY_S + 1.0)))
        return presence

    def _reconcile_loop(self, presence: Presence, pattern: str, stop: threading.Event) -> None:
        while not stop.wait(RECONCILE_S):
            asked_at = time.monotonic()
            try:
                keys = [str(r.ok.key_expr) for r in self.session.liveliness().get(
                    pattern, timeout=LIVELINESS_QUERY_S) if r.ok is not None]
            except Exception:  # the session closing under the query
                log.debug("liveliness query failed", exc_info=True)
                continue
            if not stop.is_set():
                presence.reconcile(keys, asked_at)

    # -- lifetime

    def _declare(self, entity: Any, stopper: Callable[[], None] | None = None) -> None:
        with self._lock:
            if self._closed:
                entity.undeclare()
                raise RuntimeError("bus is closed")
            self._declared.append(entity)
            if stopper is not None:
                self._stoppers.append(stopper)

    def on_close(self, stopper: Callable[[], None]) -> None:
        """Call `stopper` first thing when the bus closes (e.g. a ReliableSender's)."""
        with self._lock:
            self._stoppers.insert(0, stopper)

    def close(self) -> None:
        """Stop callbacks and workers, then close the session. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            declared = self._declared + list(self._publishers.values())
            stoppers = list(self._stoppers)
        for stop in stoppers:
            _quietly(stop)
        for entity in reversed(declared):
            _quietly(entity.undeclare)
        _quietly(self.session.close)


def _quietly(fn: Callable[[], None]) -> None:
    try:
        fn()
    except Exception:
        log.debug("ignored error while closing", exc_info=True)


def _decoded_replies(replies: Iterable[zenoh.Reply], kind: type, key: str) -> list[Any]:
    out = []
    for reply in replies:
        if reply.ok is None:
            log.warning("query %s: error reply %r", key, reply.err.payload.to_bytes()[:200])
            continue
        try:
            out.append(wire.decode(reply.ok.payload.to_bytes(), kind))
        except wire.WireError as exc:
            log.warning("query %s: rejected reply: %s", key, exc)
    return out


def _best(messages: list[Any]) -> Any:
    if not messages:
        return None
    return max(messages, key=lambda m: (getattr(m, "version", -1), m.header.seq))


# ----------------------------------------------------------------------------- reliable sending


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
                _quietly(lambda o=out: self._bus.publish_bytes(o.key, o.payload))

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
