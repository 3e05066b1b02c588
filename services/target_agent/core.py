"""The target agent's logic, without transport: hold the newest weights and the source's test
demos, and give the optimiser its costs for each iteration.

    core = TargetCore(cfg, "arm4")
    core.offer_weights(msg)     # True if applied (a newer version), False if not; ValueError
                                # if unusable or its version is far ahead of this clock
    core.add_demo(msg)          # True if new; ValueError if it does not fit the run
    if core.ready():            # first weights and every test demo are in
        costs = core.costs(env, iteration)   # common.run.pipeline.TargetCosts with the newest f̄

Weights can change between iterations (a refit, a swapped learner); the feature targets f̄ are
recomputed from the demos whenever a newer version has arrived. An image run (``cfg.frame_size``)
iterates on :meth:`TargetCore.make_env`, whose state carries the used net's feature points, and
keeps the version it started with (see :meth:`TargetCore._current`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping

import numpy as np

from common.bus import wire
from common.costs import Cost
from common.embedding import Embedding
from common.envs.env import Env
from common.envs.observed import ObservedEnv
from common.run.experiment import RunConfig
from common.run.images import featurizer, flat, observed_env
from common.run.pipeline import TargetCosts, demo_feature_targets, target_optimizer
from common.run.skills import Skill
from common.trajopt.algorithm import ILQG
from services.messages import check_demo, embedding_from_message, layout

log = logging.getLogger(__name__)

MAX_VERSION_AHEAD_MS = 10 * 60 * 1000
"""How far a weights version (the learner's clock in ms at fit time) may be ahead of this
target's clock: further is a forgery (or a clock gone wrong) and is refused, or a version of
2**63-1 would shut out every genuine one for good. Ten minutes covers hosts whose clocks
disagree by minutes."""


class TestDemos:
    """The source's test demos, de-duplicated by id, complete when all of them are in."""

    __test__ = False  # not a pytest class

    def __init__(self, cfg: RunConfig) -> None:
        self.cfg = cfg
        spec = cfg.spec
        self.robot, self.task = spec.source_robot, spec.test_task
        self.conditions = layout(self.robot, self.task, cfg.T).test_conditions
        self.expected = len(self.conditions) * cfg.samples
        self._lock = threading.Lock()
        self._by_id: dict[str, wire.TestTrajectory] = {}

    def add(self, msg: wire.TestTrajectory) -> bool:
        """Keep a demo after checking it fits the run; False if already held."""
        if (msg.header.robot, msg.task) != (self.robot, self.task):
            raise ValueError(f"test demo of {msg.header.robot}/{msg.task}, expected "
                             f"{self.robot}/{self.task}")
        check_demo(self.cfg, self.robot, msg, "test")
        with self._lock:
            new = msg.trajectory_id not in self._by_id
            self._by_id[msg.trajectory_id] = msg
        return new

    def count(self) -> int:
        with self._lock:
            return len(self._by_id)

    def complete(self) -> bool:
        return self.count() >= self.expected

    def feature_targets(self, emb: Embedding) -> dict[int, np.ndarray]:
        """f̄ per test condition, exactly as in-process (demos in sample order; of their
        flattened frames in an image run)."""
        with self._lock:
            demos = sorted(self._by_id.values(), key=lambda m: (m.condition, m.sample))
        images = self.cfg.frame_size is not None
        out = {}
        for m in self.conditions:
            mine = [d for d in demos if d.condition == m]
            if images and any(d.frames is None for d in mine):
                raise ValueError(f"a test demo of condition {m} without frames in an image run")
            states = np.stack([flat(d.frames) if images else d.states for d in mine])
            ok = np.array([d.success for d in mine], dtype=bool)
            out[m] = demo_feature_targets(emb, states, ok, m)
        return out


class WeightsSlot:
    """The newest weights of one (source, target) pair; older or equal versions are refused,
    and so are versions more than MAX_VERSION_AHEAD_MS ahead of ``clock`` (seconds since the
    epoch, as ``time.time``)."""

    def __init__(self, source: str, target: str, source_dim: int, target_dim: int,
                 clock: Callable[[], float] = time.time) -> None:
        self.pair, self._dims = (source, target), (source_dim, target_dim)
        self._clock = clock
        self._lock = threading.Lock()
        self.message: wire.EmbeddingWeights | None = None
        self.embedding: Embedding | None = None

    @property
    def version(self) -> int:
        """The version held, -1 before any."""
        return self.current()[0]

    def current(self) -> tuple[int, Embedding | None]:
        """The version held (-1 before any) and its embedding, read together."""
        with self._lock:
            return (-1, None) if self.message is None else (self.message.version, self.embedding)

    def offer(self, msg: wire.EmbeddingWeights) -> bool:
        """Apply ``msg`` if it is for this pair, rebuilds, fits the robots' state sizes, and is
        newer than what is held; False if it is not newer, ValueError if it is unusable."""
        if (msg.source_robot, msg.target_robot) != self.pair:
            raise ValueError(f"weights for {msg.source_robot}→{msg.target_robot}, "
                             f"expected {self.pair[0]}→{self.pair[1]}")
        ahead = msg.version - int(self._clock() * 1000)
        if ahead > MAX_VERSION_AHEAD_MS:
            raise ValueError(f"weights version {msg.version} is {ahead / 1000:.0f} s ahead of "
                             f"this clock (at most {MAX_VERSION_AHEAD_MS / 1000:.0f} s)")
        if msg.version <= self.version:
            return False
        emb = embedding_from_message(msg)
        self._probe(emb)
        with self._lock:
            if self.message is not None and msg.version <= self.message.version:
                return False
            self.message, self.embedding = msg, emb
        return True

    def _probe(self, emb: Embedding) -> None:
        """Refuse weights whose f or g do not take this pair's inputs (agent states, or the
        flattened frames of an image run)."""
        try:
            ok = all(np.isfinite(fn(np.zeros((1, d)))).all()
                     for fn, d in ((emb.f, self._dims[0]), (emb.g, self._dims[1])))
        except (RuntimeError, ValueError, IndexError) as exc:
            raise ValueError(f"weights do not fit the agent states: {exc}") from exc
        if not ok:
            raise ValueError("weights give non-finite features")


class TargetCore:
    """The target's inputs for one run: the source's test demos and the newest weights."""

    def __init__(self, cfg: RunConfig, robot: str) -> None:
        self.cfg, self.robot = cfg, robot
        source, task = cfg.spec.source_robot, cfg.spec.test_task
        self.demos = TestDemos(cfg)
        if cfg.frame_size is None:
            dims = layout(source, task, cfg.T).agent_dim, layout(robot, task, cfg.T).agent_dim
        else:   # both nets read a flattened frame
            height, width = cfg.frame_size
            dims = (height * width * 3,) * 2
        self.weights = WeightsSlot(source, robot, *dims)
        self._used_version = -1
        self._said_kept = -1
        self.used_embedding: Embedding | None = None
        """The embedding of the last costs (None: none yet, or a method without one)."""
        self._fbars: Mapping[int, np.ndarray] | None = None
        self._target_costs: TargetCosts | None = None

    def offer_weights(self, msg: wire.EmbeddingWeights) -> bool:
        return self.weights.offer(msg)

    def add_demo(self, msg: wire.TestTrajectory) -> bool:
        return self.demos.add(msg)

    def ready(self) -> bool:
        """Whether iteration 1 can start as in-process: first weights and all demos held."""
        if not self.cfg.uses_embedding:
            return True
        return self.weights.version >= 0 and self.demos.complete()

    def missing(self) -> str:
        """What the target still waits for, in words."""
        parts = []
        if self.weights.version < 0:
            parts.append("weights")
        if not self.demos.complete():
            parts.append(f"test demos ({self.demos.count()}/{self.demos.expected})")
        return ", ".join(parts) or "nothing"

    def costs(self, env: Env, iteration: int) -> dict[int, Cost]:
        """The costs of ``iteration`` (common.run.pipeline.TargetCosts, so an unchanged objective
        comes back as the same objects, as in-process) with the newest weights."""
        if self._target_costs is None:
            self._target_costs = TargetCosts(self.cfg, env)
        return self._target_costs(*self._current(iteration), iteration)

    def start_optimizer(self, env: Env, proxies: Mapping[str, Skill] | None = None) -> ILQG:
        """The optimiser of a run's first iteration, started as in-process
        (common.run.pipeline.target_optimizer) from the newest weights, the demos and, for a
        dynamics prior from them, the robot's proxy skills."""
        return target_optimizer(self.cfg, env, *self._current(0), proxies)

    def make_env(self) -> Env | ObservedEnv:
        """The environment the target iterates on: the test task's; in an image run, its
        :class:`~common.envs.observed.ObservedEnv`, whose features are g of the embedding in
        use (late-bound: :attr:`used_embedding`, else the held one before the first costs), as
        :func:`common.run.pipeline.target_env` makes it in-process. Needs weights held (their
        feature size) in an image run."""
        env = self.cfg.make_env(self.robot, self.cfg.spec.test_task)
        if self.cfg.frame_size is None or not self.cfg.uses_embedding:
            return env
        return observed_env(env, self._featurizing(), self.cfg.frame_size,
                            lambda frames: featurizer(self._featurizing())(frames))

    def _featurizing(self) -> Embedding:
        """The embedding whose g the image env applies: the used one, else the held one."""
        emb = self.used_embedding
        if emb is None:
            emb = self.weights.current()[1]
        if emb is None:
            raise ValueError("an image target's environment needs weights")
        return emb

    def _current(self, iteration: int) -> tuple[Embedding | None, Mapping[int, np.ndarray] | None]:
        """The embedding to use and its feature targets (made again for a new version).

        A state run takes the newest version held at every call. An image run takes the
        newest only until it has picked one (its first optimiser, or a checkpoint's via
        :meth:`restore_used`) and keeps that one for the rest of the run: the optimiser's
        samples, its dynamics prior and its policies are made of that net's feature points,
        which another net's mean nothing to; a newer version held is logged once."""
        if not self.cfg.uses_embedding:
            return None, None
        version, emb = self.weights.current()
        if self.cfg.frame_size is not None and self.used_embedding is not None:
            if version > self._used_version and self._said_kept != version:
                log.warning("weights v%d held, not applied: an image target keeps v%d, the "
                            "one it started with", version, self._used_version)
                self._said_kept = version
            version, emb = self._used_version, self.used_embedding
        if version != self._used_version or self._fbars is None:
            self._fbars = self.demos.feature_targets(emb)
            self._used_version, self.used_embedding = version, emb
            log.info("iteration %d uses weights v%d", iteration + 1, version)
        return emb, self._fbars

    def restore_used(self, version: int, emb: Embedding | None) -> None:
        """Take ``emb`` (weights ``version``) as the one the last costs used: a restarted
        target's, read from its checkpoint (its feature targets are made at the next costs)."""
        self._used_version, self.used_embedding = version, emb

    @property
    def used_version(self) -> int:
        """The weights version of the last costs (-1: none)."""
        return self._used_version
