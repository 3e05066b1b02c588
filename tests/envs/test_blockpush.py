"""blockpush, the image experiment's test task (paper §5.4): push's block and goal, solvable by
the scripted push on every condition for both arms, rarely solved by exploration, and its
sparse cost sees the block alone."""

from __future__ import annotations

import numpy as np
import pytest

from common.envs import TASKS, TEST_TASKS, make_env
from common.envs.controllers import (
    noise_controller,
    random_pose_pd_controller,
    scripted_controller,
)
from common.envs.tasks import PointSuccess, PointTerm
from common.trajectory import Trajectory

ROBOTS = ("arm3", "arm4")


def test_blockpush_is_a_test_task_on_push_geometry():
    spec, push = TASKS["blockpush"], TASKS["push"]
    assert "blockpush" in TEST_TASKS and spec.is_test
    assert (spec.fragment, spec.object_joints, spec.points, spec.placements) == (
        push.fragment, push.object_joints, push.points, push.placements)
    assert spec.terms("shaped") == push.terms("shaped")
    assert spec.terms("sparse") == (PointTerm("block", "goal", 2.0, final=10.0),)
    assert spec.success == PointSuccess("block", "goal", 0.05)


@pytest.mark.parametrize("robot", ROBOTS)
def test_scripted_push_succeeds_in_every_condition(robot):
    env = make_env(robot, "blockpush")
    wins = [env.success(env.rollout(c, scripted_controller(env, c))) for c in range(8)]
    assert all(wins), f"scripted successes per condition: {wins}"


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("make", [noise_controller, random_pose_pd_controller],
                         ids=["noise", "pd_random_pose"])
def test_exploration_succeeds_in_under_5_percent(robot, make):
    env = make_env(robot, "blockpush")
    episodes = [(seed, c) for seed in range(10) for c in range(8)]
    wins = sum(env.success(env.rollout(c, make(env, 500 + seed), seed=seed))
               for seed, c in episodes)
    assert wins < 0.05 * len(episodes), f"{wins}/{len(episodes)} exploration successes"


@pytest.mark.parametrize("robot", ROBOTS)
def test_sparse_cost_sees_only_the_block(robot):
    """Arm states drawn at random, the block held at rest (at its start, then displaced): the
    sparse cost of every step is the same and its gradient in ``s_r`` zero; moving the block
    changes it, and the shaped cost sees the arm."""
    env = make_env(robot, "blockpush", T=20)
    rng = np.random.default_rng(0)
    X = np.repeat(env.x0(5)[None], env.T, axis=0)
    X[:, env.agent_slice] += rng.normal(0.0, 0.5, (env.T, env.agent_slice.stop))
    sparse, shaped = (env.cost(kind, 5, action_weight=0.0) for kind in ("sparse", "shaped"))
    costs = []
    for offset in (0.0, 0.06):
        X[:, env.joint_index["block_x"]] = offset
        traj = _replay(env, 5, X)
        e = sparse.expand(traj)
        assert np.ptp(e.l[:-1]) == 0.0  # the last step carries the final multiplier
        assert np.abs(e.lx[:, env.agent_slice]).max() == 0.0
        assert np.ptp(shaped.expand(traj).l[:-1]) > 0.0
        costs.append(e.l[0])
    assert costs[0] != costs[1]


def _replay(env, condition: int, X: np.ndarray) -> Trajectory:
    """A trajectory of condition ``condition`` through the states ``X`` (each set in turn,
    the points recorded there), with zero actions."""
    env.reset(condition)
    pos, jac = [], []
    for x in X:
        env.set_state(x)
        p, j = env.points()
        pos.append(p)
        jac.append(j)
    return Trajectory(X.copy(), np.zeros((len(X), env.dU)), np.array(pos), np.array(jac),
                      env.point_names, condition, 0)
