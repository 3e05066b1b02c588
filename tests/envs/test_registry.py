"""Registering robots, tasks and experiments: checked, visible to every part that reads the
registries, and part of a skill's cache key."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import assets
from common.envs import PAIRS, ROBOTS, TASKS, make_env, register_robot, register_task
from common.envs.tasks import Placement, PointSuccess, PointTerm, TaskSpec
from common.run.experiment import (
    EXPERIMENTS,
    AlphaSchedule,
    ExperimentSpec,
    RunConfig,
    register_experiment,
)
from common.run.skills import SkillSpec

TAP = TaskSpec("tap", "reach.xml", None, (), ("ee",),
               tuple(Placement(a, 0.6) for a in (-40, -15, 15, 40, -30, 0, 30, -50)),
               (PointTerm("ee", "target"),), (PointTerm("ee", "target", 1.0, (0.9, 1.0)),),
               PointSuccess("ee", "target", 0.05))


@pytest.fixture(autouse=True)
def registries():
    """Every test starts from the product's registries and leaves them as it found them."""
    saved = dict(ROBOTS), dict(TASKS), list(PAIRS), dict(EXPERIMENTS)
    yield
    for live, copy in zip((ROBOTS, TASKS, PAIRS, EXPERIMENTS), saved, strict=True):
        live.clear()
        if isinstance(live, dict):
            live.update(copy)
        else:
            live.extend(copy)


def test_a_registered_task_makes_an_environment_for_its_robots_only():
    register_task(TAP, robots=("arm3", "arm4"))
    env = make_env("arm4", "tap", T=20)
    traj = env.rollout(4, lambda t, x: np.zeros(env.dU), seed=0)
    assert not env.success(traj)           # the arm at rest does not reach the target
    sparse = env.cost("sparse", 4).expand(traj).l
    assert np.all(sparse[:18] == 0) and np.all(sparse[18:] > 0)  # the last tenth sees the hand
    assert ("arm4", "tap") in PAIRS and ("tendon3", "tap") not in PAIRS
    with pytest.raises(ValueError, match="unsupported pair"):
        make_env("tendon3", "tap")


def test_bad_tasks_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="needs 8 placements"):
        register_task(replace(TAP, placements=TAP.placements[:7]), robots=("arm3",))
    with pytest.raises(ValueError, match="unknown robot 'arm9'"):
        register_task(TAP, robots=("arm9",))
    with pytest.raises(FileNotFoundError, match="no asset"):
        register_task(replace(TAP, fragment="nowhere.xml"), robots=("arm3",))
    with pytest.raises(ValueError, match="registered already"):
        register_task(replace(TAP, name="reach"), robots=("arm3",))
    assert "tap" not in TASKS  # a refused task leaves nothing behind


def test_bad_robots_are_refused_with_the_reason():
    arm3 = ROBOTS["arm3"]
    with pytest.raises(ValueError, match="registered already"):
        register_robot(arm3)
    with pytest.raises(ValueError, match="actuation"):
        register_robot(replace(arm3, name="arm3b", actuation="hydraulic"))
    with pytest.raises(ValueError, match="one home angle per joint"):
        register_robot(replace(arm3, name="arm3b", home=(0.0, 0.0)))
    register_robot(replace(arm3, name="arm3b", home=(-1.5, 2.0, 1.0)))
    register_task(TAP, robots=("arm3b",))
    assert make_env("arm3b", "tap", T=5).robot_spec.home == (-1.5, 2.0, 1.0)


def test_an_edited_registered_task_is_another_skill_cache_entry():
    register_task(TAP, robots=("arm3",))
    key = SkillSpec("arm3", "tap", (0, 1)).key()
    del TASKS["tap"]
    register_task(replace(TAP, success=PointSuccess("ee", "target", 0.04)), robots=("arm3",))
    assert SkillSpec("arm3", "tap", (0, 1)).key() != key


def test_an_experiment_needs_its_robots_to_do_its_tasks():
    spec = ExperimentSpec("tapx", "arm3", "arm4", ("push",), "tap", AlphaSchedule(1.0))
    with pytest.raises(ValueError, match="arm3 does not do 'tap'"):
        register_experiment(spec)
    register_task(TAP, robots=("arm3", "arm4"))
    with pytest.raises(ValueError, match="registered already"):
        register_experiment(replace(spec, name="button"))
    with pytest.raises(ValueError, match="not among them"):
        register_experiment(replace(spec, proxies=("tap",)))
    with pytest.raises(ValueError, match="letters, digits"):
        register_experiment(replace(spec, name="tap x"))
    register_experiment(spec)
    register_experiment(replace(spec, name="tap-x"))   # as the built-in push-image
    cfg = RunConfig(experiment="tapx")
    assert cfg.spec.test_task == "tap" and cfg.proxy_tasks == ("push",)


def test_a_skill_key_does_not_depend_on_where_the_task_file_lies(tmp_path):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "tap.xml").write_bytes(assets.path("reach.xml").read_bytes())
    keys = []
    for folder in ("a", "b"):
        TASKS.pop("tap", None)
        register_task(replace(TAP, fragment=str(tmp_path / folder / "tap.xml")), robots=("arm3",))
        keys.append(SkillSpec("arm3", "tap", (0, 1)).key())
    assert keys[0] == keys[1]
    (tmp_path / "b" / "tap.xml").write_text(assets.path("reach.xml").read_text() + "<!-- -->")
    assert SkillSpec("arm3", "tap", (0, 1)).key() != keys[1]   # but on what it holds
