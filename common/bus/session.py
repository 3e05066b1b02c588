"""The bus: one Zenoh session of one run (publish, subscribe, serve and query latest values,
liveliness)."""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Callable, Iterable
from typing import Any

import zenoh

from common.bus import wire
from common.bus.keys import ANY, Keys
from common.bus.presence import AliveEvent, Presence
from common.bus.settings import DEFAULT_RUN_ID, NO_RETRY, Retry, ZenohSettings, open_session
from common.bus.subscription import Subscription

log = logging.getLogger(__name__)

LIVELINESS_QUERY_S = 2.0  # how long watch_alive waits for the current tokens
RECONCILE_S = 1.0  # how often watch_alive asks for the current tokens again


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
    def open(cls, settings: ZenohSettings, run_id: str = DEFAULT_RUN_ID,
             retry: Retry = NO_RETRY) -> Bus:
        """Open a session with `settings` for run `run_id`, trying again on `retry`'s
        schedule (services pass `SESSION_RETRY`: a router may be restarting)."""
        Keys(run_id)  # validate before opening anything
        return cls(open_session(settings, retry), run_id)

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

    def declare_alive(self, role: str, robot: str) -> Any:
        """Announce (role, robot) until this bus closes or the process dies; the token's key
        ends with this session's id, so that a second process of the same (role, robot) is seen
        joining and leaving on its own. Returns the token (for `undeclare`)."""
        key = self.keys.alive(role, robot, str(self.session.info.zid()))
        token = self.session.liveliness().declare_token(key)
        self._declare(token)
        return token

    def undeclare(self, entity: Any) -> None:
        """Undeclare one entity this bus declared (e.g. a token from `declare_alive`)."""
        with self._lock:
            if entity in self._declared:
                self._declared.remove(entity)
        quietly(entity.undeclare)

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
            quietly(stop)
        for entity in reversed(declared):
            quietly(entity.undeclare)
        quietly(self.session.close)


def quietly(fn: Callable[[], None]) -> None:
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
