"""Conversions between the pipeline's objects and the wire's messages, shared by the services.

Pure functions, no Zenoh: skills become ProxyTrajectory / TestTrajectory messages, an embedding
becomes EmbeddingWeights (and back), a pairing becomes a wire Pairing. Trajectory ids are
``<robot>/<task>/c<condition>/s<sample>``: unique within a run and the same every time a skill is
loaded, so receivers de-duplicate re-sent messages by id.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from common.bus import wire
from common.embedding import Embedding, Pairing, TrajKey
from common.embedding.store import F_PARTS, G_PARTS, embedding_from_flat, flat_params
from common.envs import make_env
from common.run.experiment import RunConfig
from common.run.images import Size, render_demos
from common.run.pipeline import agent_states, trajectory_keys
from common.run.skills import Skill

PLACEHOLDER_SEQ = 0
"""Messages built here carry seq 0; `ReliableSender.send` stamps its own header."""


def trajectory_id(robot: str, key: TrajKey) -> str:
    """The run-wide id of one demo: ``<robot>/<task>/c<condition>/s<sample>``."""
    return f"{robot}/{key.task}/c{key.condition}/s{key.sample}"


def placeholder_header(run_id: str, role: str, robot: str) -> wire.Header:
    """A header for a message whose sender will stamp its own sequence number."""
    return wire.Header(run_id, role, robot, PLACEHOLDER_SEQ)


def _frames(skill: Skill, condition: int, size: Size | None) -> list[np.ndarray | None]:
    """The uint8 frames ``[T, H, W, 3]`` of each demo of ``skill`` in ``condition`` (rendered
    from its stored states, as in-process), or None for each in a state run."""
    n = skill.X[condition].shape[0]
    if size is None:
        return [None] * n
    return [np.ascontiguousarray(f) for f in render_demos(skill, condition, size)]


def proxy_messages(header: wire.Header, skills: Mapping[str, Skill], size: Size | None = None
                   ) -> list[wire.ProxyTrajectory]:
    """Every proxy demo's agent states, one message each (the embedding learner's input); in
    an image run (``size``: the frames' ``(H, W)``) with the demo's camera frames."""
    robot = header.robot
    keys = trajectory_keys(skills)
    frames: dict[TrajKey, np.ndarray | None] = {}
    for task, skill in skills.items():
        for m in skill.spec.conditions:
            for n, f in enumerate(_frames(skill, m, size)):
                frames[TrajKey(task, m, n)] = f
    return [wire.ProxyTrajectory(header, key.task, key.condition, key.sample,
                                 trajectory_id(robot, key), np.ascontiguousarray(states),
                                 frames=frames[key])
            for key, states in keys.items()]


def reference_messages(header: wire.Header, skill: Skill, size: Size | None = None
                       ) -> list[wire.TestTrajectory]:
    """Every demo of the source's test skill with its success flag (the target's reference);
    in an image run (``size``) with the demo's camera frames."""
    out = []
    for m in skill.spec.conditions:
        frames = _frames(skill, m, size)
        for n, states in enumerate(agent_states(skill, m)):
            key = TrajKey(skill.spec.task, m, n)
            out.append(wire.TestTrajectory(header, key.task, m, trajectory_id(header.robot, key),
                                           np.ascontiguousarray(states), sample=n,
                                           success=bool(skill.success[m][n]),
                                           frames=frames[n]))
    return out


def weights_message(header: wire.Header, source: str, target: str, emb: Embedding,
                    version: int) -> wire.EmbeddingWeights:
    """EmbeddingWeights of version ``version``, trained on pairing ``version``: f's part
    (source normaliser and map) in ``f_params``, g's part in ``g_params``, names
    ``<part>.<array>``."""
    params = emb.to_params()
    return wire.EmbeddingWeights(header, source, target, emb.method, version,
                                 flat_params(params, F_PARTS), flat_params(params, G_PARTS),
                                 dict(emb.meta), pairing_version=version)


def embedding_from_message(msg: wire.EmbeddingWeights) -> Embedding:
    """The embedding a weights message describes; ValueError if it cannot be rebuilt."""
    return embedding_from_flat({**msg.f_params, **msg.g_params}, msg.meta,
                               f"weights v{msg.version}")


def pairing_message(header: wire.Header, source: str, target: str, pairing: Pairing,
                    version: int) -> wire.Pairing:
    """The wire form of a pairing, trajectories named by their run-wide ids."""
    entries = tuple(wire.PairEntry(trajectory_id(source, ks), trajectory_id(target, kt),
                                   np.ascontiguousarray(idx, dtype=np.int64))
                    for (ks, kt), idx in pairing.pairs.items())
    return wire.Pairing(header, source, target, version, entries)


@dataclass(frozen=True)
class Layout:
    """What a robot's demos of one task look like in this run."""

    train_conditions: tuple[int, ...]
    test_conditions: tuple[int, ...]
    agent_dim: int


@functools.lru_cache(maxsize=64)
def layout(robot: str, task: str, T: int) -> Layout:
    """Conditions and agent-state size of ``robot`` on ``task`` (ValueError: no such pair)."""
    env = make_env(robot, task, T=T)
    sl = env.agent_slice
    return Layout(env.train_conditions, env.test_conditions, sl.stop - sl.start)


def check_demo(cfg: RunConfig, robot: str, msg: wire.ProxyTrajectory | wire.TestTrajectory,
               conditions: str) -> None:
    """Refuse (ValueError) a demo that does not fit this run: unknown robot or task, condition
    not among ``conditions`` ("train" or "test") of the task, sample beyond the run's demos,
    states not ``[T, agent_dim]``, frames missing or not ``[T, H, W, 3]`` in an image run
    (``cfg.frame_size``) or present in a state run, or an id that is not the canonical one."""
    shape = layout(robot, msg.task, cfg.T)
    allowed = shape.train_conditions if conditions == "train" else shape.test_conditions
    if msg.condition not in allowed:
        raise ValueError(f"condition {msg.condition} not in {conditions} conditions {allowed}")
    if msg.sample >= cfg.samples:
        raise ValueError(f"sample {msg.sample} beyond the run's {cfg.samples} demos")
    if msg.states.shape != (cfg.T, shape.agent_dim):
        raise ValueError(f"states {msg.states.shape}, expected {(cfg.T, shape.agent_dim)}")
    check_frames(cfg, msg)
    expected = trajectory_id(robot, TrajKey(msg.task, msg.condition, msg.sample))
    if msg.trajectory_id != expected:
        raise ValueError(f"trajectory id {msg.trajectory_id!r}, expected {expected!r}")


def check_frames(cfg: RunConfig, msg: wire.ProxyTrajectory | wire.TestTrajectory) -> None:
    """Refuse (ValueError) an image run's demo without frames or with frames that are not
    ``[T, H, W, 3]`` of the run's ``frame_size``, and a state run's demo with frames."""
    if cfg.frame_size is None:
        if msg.frames is not None:
            raise ValueError(f"frames {msg.frames.shape} in a state run (no --image-size)")
        return
    expected = (cfg.T, *cfg.frame_size, 3)
    if msg.frames is None:
        raise ValueError(f"no frames in an image run, expected {expected}")
    if msg.frames.shape != expected:
        raise ValueError(f"frames {msg.frames.shape}, expected {expected}")
