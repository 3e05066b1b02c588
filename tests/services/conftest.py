"""Fixtures for the services' tests: a tiny run whose skills are learned once per session into
a shared cache (so every process only loads them), and a router on a free loopback port."""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from common.run.experiment import RunConfig
from common.run.pipeline import proxy_skills, source_test_skill
from common.run.skills import Skill
from services.launcher import run_config_argv
from tests.transport._procs import Child, loopback_endpoint

TINY = dict(T=20, samples=2, skill_iterations=1, iterations=2, embedding_epochs=2)


@pytest.fixture(scope="session")
def tiny_cfg(tmp_path_factory: pytest.TempPathFactory) -> RunConfig:
    """The button experiment at toy size, its skills already in ``cfg.cache``."""
    root = tmp_path_factory.mktemp("tiny")
    cfg = RunConfig(**TINY, cache=root / "cache", out=root / "out")
    for robot in (cfg.spec.source_robot, cfg.spec.target_robot):
        proxy_skills(cfg, robot)
    source_test_skill(cfg)
    return cfg


@pytest.fixture(scope="session")
def tiny_skills(tiny_cfg: RunConfig) -> dict[str, dict[str, Skill] | Skill]:
    """The tiny run's skills, loaded from the cache: source, target, test."""
    spec = tiny_cfg.spec
    return {"source": proxy_skills(tiny_cfg, spec.source_robot),
            "target": proxy_skills(tiny_cfg, spec.target_robot),
            "test": source_test_skill(tiny_cfg)}


@pytest.fixture
def run_cfg(tiny_cfg: RunConfig, tmp_path: Path) -> RunConfig:
    """The tiny run writing into this test's own folder."""
    return replace(tiny_cfg, out=tmp_path / "out")


def service_args(cfg: RunConfig, router: str, run_id: str) -> list[str]:
    """Flags that put a service into run ``run_id`` through ``router`` with ``cfg``."""
    return ["--connect", router, "--zenoh-mode", "client", "--run-id", run_id,
            *run_config_argv(cfg)]


@pytest.fixture(scope="session")
def router() -> Iterator[str]:
    """The endpoint of a running ``python -m services.router``."""
    endpoint = loopback_endpoint()
    with Child.module("services.router", "--listen", endpoint) as child:
        child.expect("router up", timeout=30)
        yield endpoint


@pytest.fixture
def run_id() -> str:
    return f"svc-{uuid.uuid4().hex[:10]}"
