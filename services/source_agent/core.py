"""The source agent's logic, without transport: learn (or load) its skills, turn them into
the messages the others need.

    demos = learn_source(cfg, header)    # proxy demos for the learner, test demos for the target
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from common.bus import wire
from common.run.experiment import RunConfig
from common.run.pipeline import proxy_skills, source_test_skill
from services.messages import proxy_messages, reference_messages


@dataclass(frozen=True)
class SourceDemos:
    """Every proxy demo (to the embedding learner) and every test demo (to the target)."""

    proxies: tuple[wire.ProxyTrajectory, ...]
    tests: tuple[wire.TestTrajectory, ...]


def learn_source(cfg: RunConfig, header: wire.Header,
                 say: Callable[[str], None] = lambda _m: None) -> SourceDemos:
    """The source's proxy skills and test skill as in-process (cached), as messages (with
    their camera frames in an image run)."""
    skills = proxy_skills(cfg, cfg.spec.source_robot, say)
    test = source_test_skill(cfg, say)
    return SourceDemos(tuple(proxy_messages(header, skills, cfg.frame_size)),
                       tuple(reference_messages(header, test, cfg.frame_size)))
