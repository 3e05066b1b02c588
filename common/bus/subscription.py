"""Receiving: a subscriber whose Zenoh callback only decodes and enqueues, so that a slow
consumer never stalls the network; a worker thread drains the queue."""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from typing import Any

import zenoh

from common.bus import wire

log = logging.getLogger(__name__)


class Worker:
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
        self._worker = Worker(f"sub {key}", self.queue, handler) if handler else None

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
