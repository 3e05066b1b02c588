"""The embedding learner's logic, without transport: store what arrives, fit when complete.

Usage (the service's main loop, or a test)::

    core = LearnerCore(cfg, Path("runs/learner/run1"), header)
    core.receive(proxy_msg)              # True: new; False: a duplicate; ValueError: refused
    for pair in core.due():              # (source robot, target robot) pairs to (re)fit
        published = core.fit(pair)       # EmbeddingWeights + Pairing, persisted

Each received trajectory is kept as its msgpack wire encoding, one file per trajectory id, so
a restarted learner reloads exactly what it acknowledged before and counts no duplicate. The
latest fit of each pair is kept too, with what made it: a restart whose data, code and package
versions did not change serves the same weights (same version) instead of fitting again; a fit
made by other code or versions is set aside and the pair fitted again.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.bus import wire
from common.embedding import ProxyData, TrajKey
from common.run.experiment import RunConfig
from common.run.fingerprint import RUN_CODE, code_fingerprint
from common.run.images import flat
from common.run.pipeline import learn_embedding, skill_spec
from common.run.plugins import plugins_digest
from common.run.versions import RESULT_PACKAGES, package_versions
from services.messages import check_demo, layout, pairing_message, weights_message

log = logging.getLogger(__name__)
Pair = tuple[str, str]


def expected_count(cfg: RunConfig, robot: str) -> int:
    """How many proxy trajectories ``robot`` sends in this run: the demos of each proxy skill
    (conditions × demos), as :func:`common.run.pipeline.proxy_skills` learns them."""
    total = 0
    for task in cfg.proxy_tasks:
        spec = skill_spec(cfg, robot, task, layout(robot, task, cfg.T).train_conditions)
        total += len(spec.conditions) * spec.demos
    return total


def fit_tag(cfg: RunConfig) -> str:
    """Names the fits of one learner configuration (another method fits and stores apart)."""
    band = "" if cfg.dtw_band is None else f"-b{cfg.dtw_band}"
    if cfg.alignment == "dtw" and cfg.dtw_min_gain != 0:  # time pairing never re-pairs
        band += f"-g{cfg.dtw_min_gain:g}"
    members = "" if cfg.members == 1 else f"-k{cfg.members}"
    velocities = "" if cfg.velocities == 1 else f"-v{cfg.velocities:g}"
    k = cfg.canonical_directions
    directions = "" if k is None else f"-c{k}"
    directions += "" if cfg.embedding_holdout == 0 else f"-h{cfg.embedding_holdout:g}"
    return (f"{cfg.method}-{cfg.alignment}-e{cfg.embedding_epochs}-r{cfg.dtw_rounds}{band}"
            f"{members}{velocities}{directions}-s{cfg.seed}-{'+'.join(cfg.proxy_tasks)}")


def _file_name(trajectory_id: str) -> str:
    return hashlib.sha1(trajectory_id.encode()).hexdigest() + ".msgpack"


def _same(a: wire.ProxyTrajectory, b: wire.ProxyTrajectory) -> bool:
    """Whether two messages carry the same trajectory: states and frames (None or equal)."""
    if not np.array_equal(a.states, b.states):
        return False
    if a.frames is None or b.frames is None:
        return a.frames is None and b.frames is None
    return np.array_equal(a.frames, b.frames)


def _write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` so that a crash leaves either the old file or the new one."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


class TrajectoryStore:
    """Proxy trajectories by id, persisted in ``folder`` (the wire encoding; never pickle)."""

    def __init__(self, folder: Path,
                 check: Callable[[wire.ProxyTrajectory], None] = lambda _m: None) -> None:
        """Reload what ``folder`` holds, skipping files that do not decode or that ``check``
        refuses (ValueError: e.g. kept by an earlier run with other options)."""
        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._by_id: dict[str, wire.ProxyTrajectory] = {}
        for path in sorted(folder.glob("*.msgpack")):
            try:
                msg = wire.decode(path.read_bytes(), wire.ProxyTrajectory)
                check(msg)
            except (OSError, ValueError) as exc:  # unreadable, or not a message (WireError)
                log.warning("skipping stored %s: %s", path, exc)
                continue
            self._by_id[msg.trajectory_id] = msg

    def add(self, msg: wire.ProxyTrajectory) -> bool:
        """Keep ``msg`` (on disk first); False if the same trajectory is already held. A
        different trajectory under a known id replaces the old one."""
        with self._lock:
            old = self._by_id.get(msg.trajectory_id)
            if old is not None and _same(old, msg):
                return False
            _write_atomic(self.folder / _file_name(msg.trajectory_id), wire.encode(msg))
            self._by_id[msg.trajectory_id] = msg
            return True

    def count(self, robot: str | None = None) -> int:
        """Trajectories held (of ``robot``, or all)."""
        with self._lock:
            return sum(robot in (None, m.header.robot) for m in self._by_id.values())

    def robots(self) -> set[str]:
        with self._lock:
            return {m.header.robot for m in self._by_id.values()}

    def trajectories(self, robot: str, frames: bool = False) -> dict[TrajKey, np.ndarray]:
        """``robot``'s agent states keyed as :func:`common.run.pipeline.trajectory_keys` keys
        them; with ``frames`` (an image run), their frames flattened as in-process
        (:func:`common.run.images.flat`, ``[T, H·W·3]`` float64)."""
        with self._lock:
            held = [m for m in self._by_id.values() if m.header.robot == robot]
        if frames and any(m.frames is None for m in held):
            raise ValueError(f"{robot}: a proxy trajectory without frames in an image run")
        return {TrajKey(m.task, m.condition, m.sample):
                flat(m.frames) if frames else m.states for m in held}

    def digest(self, robots: Iterable[str]) -> str:
        """A hash of the held trajectories of ``robots`` (changes when any of them does)."""
        h = hashlib.sha256()
        with self._lock:
            chosen = sorted((i, m) for i, m in self._by_id.items() if m.header.robot in robots)
            for tid, msg in chosen:
                h.update(tid.encode())
                h.update(np.ascontiguousarray(msg.states).tobytes())
                if msg.frames is not None:
                    h.update(repr(msg.frames.shape).encode())
                    h.update(np.ascontiguousarray(msg.frames).tobytes())
        return h.hexdigest()[:16]


@dataclass(frozen=True)
class Published:
    """One fit of one pair as it goes on the wire, and the data it was fitted on."""

    weights: wire.EmbeddingWeights
    pairing: wire.Pairing
    digest: str

    @property
    def pair(self) -> Pair:
        return self.weights.source_robot, self.weights.target_robot


def fit_provenance(plugins: Sequence[str] = ()) -> dict[str, object]:
    """What made a fit besides its data and configuration: the run code's fingerprint, the
    versions of the packages that change results and, with plugins, a hash of their code (a
    fit is reused only under all of them)."""
    made_by: dict[str, object] = {"code": code_fingerprint(RUN_CODE),
                                  "versions": package_versions(RESULT_PACKAGES)}
    if plugins:
        made_by["plugins"] = plugins_digest(plugins)
    return made_by


class FitStore:
    """The latest fit per pair: weights and pairing as wire messages, their data digest and
    their provenance (:func:`fit_provenance`)."""

    def __init__(self, folder: Path, plugins: Sequence[str] = ()) -> None:
        self.folder = folder
        self.provenance = fit_provenance(plugins)
        folder.mkdir(parents=True, exist_ok=True)

    def _paths(self, pair: Pair) -> tuple[Path, Path, Path]:
        stem = self.folder / f"{pair[0]}__{pair[1]}"
        return (stem.with_suffix(".weights.msgpack"), stem.with_suffix(".pairing.msgpack"),
                stem.with_suffix(".json"))

    def save(self, fit: Published) -> None:
        weights, pairing, info = self._paths(fit.pair)
        _write_atomic(weights, wire.encode(fit.weights))
        _write_atomic(pairing, wire.encode(fit.pairing))
        _write_atomic(info, json.dumps({"digest": fit.digest, **self.provenance}).encode())

    def load_all(self) -> dict[Pair, Published]:
        """The stored fits that this code and these package versions would make again; the
        others (and unreadable ones) are logged and left out, so their pairs are fitted anew."""
        out = {}
        for info in sorted(self.folder.glob("*.json")):
            pair = tuple(info.name.removesuffix(".json").split("__"))
            try:
                stored = json.loads(info.read_text())
                made_by = {k: stored.get(k) for k in self.provenance}
                if made_by != self.provenance:
                    log.warning("ignoring stored fit %s: made by %s, this learner is %s",
                                info, made_by, self.provenance)
                    continue
                weights, pairing, _ = self._paths(pair)
                fit = Published(wire.decode(weights.read_bytes(), wire.EmbeddingWeights),
                                wire.decode(pairing.read_bytes(), wire.Pairing),
                                stored["digest"])
            except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
                log.warning("ignoring stored fit %s: %s", info, exc)
                continue
            out[fit.pair] = fit
        return out


def next_version(previous: int | None, now_ms: int | None = None) -> int:
    """A version newer than ``previous`` and than any earlier learner's: milliseconds since
    the Unix epoch, bumped past ``previous`` if the clock has not moved on."""
    now = int(time.time() * 1000) if now_ms is None else now_ms
    return max(now, (previous or 0) + 1)


class LearnerCore:
    """Collects both robots' proxy trajectories and fits f, g per (source, target) pair."""

    def __init__(self, cfg: RunConfig, data_dir: Path, header: wire.Header,
                 say: Callable[[str], None] = log.info) -> None:
        self.cfg, self.header, self.say = cfg, header, say
        self.source = cfg.spec.source_robot
        self.store = TrajectoryStore(data_dir / "proxy", self.check)
        self.fits = FitStore(data_dir / "fits" / fit_tag(cfg), cfg.plugins)
        self.latest: dict[Pair, Published] = self.fits.load_all()

    def check(self, msg: wire.ProxyTrajectory) -> None:
        """Refuse (ValueError) a trajectory that is not a proxy demo of this run."""
        if msg.task not in self.cfg.proxy_tasks:
            raise ValueError(f"task {msg.task!r} is not a proxy of this run")
        check_demo(self.cfg, msg.header.robot, msg, "train")

    def receive(self, msg: wire.ProxyTrajectory) -> bool:
        """Validate and keep a trajectory; True if it is new, False for a duplicate."""
        self.check(msg)
        return self.store.add(msg)

    def complete(self, robot: str) -> bool:
        """Whether every proxy trajectory ``robot`` sends is held."""
        return self.store.count(robot) >= expected_count(self.cfg, robot)

    def pairs(self) -> list[Pair]:
        """(source, target) for every target robot that sent trajectories."""
        return [(self.source, r) for r in sorted(self.store.robots()) if r != self.source]

    def due(self) -> list[Pair]:
        """Pairs with complete data that differs from what their latest fit was trained on."""
        if not self.complete(self.source):
            return []
        return [p for p in self.pairs() if self.complete(p[1])
                and (p not in self.latest
                     or self.latest[p].digest != self.store.digest(p))]

    def fit(self, pair: Pair) -> Published:
        """Fit the run's method on the pair's data (common.run.pipeline.learn_embedding), keep and
        persist the result under a new version."""
        source, target = pair
        digest = self.store.digest(pair)
        images = self.cfg.frame_size is not None
        data = ProxyData(self.store.trajectories(source, images),
                         self.store.trajectories(target, images), source, target)
        fit = learn_embedding(self.cfg, data, self.say)
        previous = self.latest.get(pair)
        version = next_version(previous.weights.version if previous else None)
        published = Published(
            weights_message(self.header, source, target, fit.embedding, version),
            pairing_message(self.header, source, target, fit.pairing, version), digest)
        self.fits.save(published)
        self.latest[pair] = published
        return published
