"""The tasks are what the paper needs: test tasks are sparse (exploration almost never succeeds)
yet solvable (a scripted controller that knows the geometry does); the tendon arm's state holds
tendon quantities only; the sparse cost only moves when the object does; rendering works."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from common.envs import PAIRS, TEST_TASKS, make_env
from common.envs.controllers import (
    noise_controller,
    random_pose_pd_controller,
    scripted_controller,
)
from common.envs.tasks import OffsetTerm

TEST_PAIRS = [p for p in PAIRS if p[1] in TEST_TASKS]
EXPLORATION = {"noise": noise_controller, "pd_random_pose": random_pose_pd_controller}

# Conditions (of 8) on which the scripted controller must succeed, per pair: a floor under
# what it reaches today, so that geometry changes that break solvability fail here.
SCRIPTED_FLOOR = {("arm3", "reach"): 8, ("arm4", "reach"): 8, ("tendon3", "reach"): 8,
                  ("arm3", "button"): 8, ("arm4", "button"): 8, ("arm3", "push"): 8,
                  ("arm4", "push"): 8, ("arm3", "pull"): 8, ("tendon3", "pull"): 8,
                  ("arm3", "peg"): 8, ("arm4", "peg"): 8, ("arm3", "blockpush"): 8,
                  ("arm4", "blockpush"): 8}


@pytest.mark.slow
@pytest.mark.parametrize("pair", TEST_PAIRS, ids=lambda p: f"{p[0]}-{p[1]}")
@pytest.mark.parametrize("kind", sorted(EXPLORATION))
def test_exploration_rarely_succeeds_on_test_tasks(pair, kind):
    env = make_env(*pair)
    make = EXPLORATION[kind]
    wins = sum(env.success(env.rollout(i % 8, make(env, 1000 + i), seed=i)) for i in range(200))
    assert wins < 10, f"{kind} exploration succeeded {wins}/200 times on {pair}"


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]}-{p[1]}")
def test_scripted_controller_solves_the_task(pair):
    env = make_env(*pair)
    wins = [env.success(env.rollout(c, scripted_controller(env, c))) for c in range(8)]
    assert sum(wins) >= SCRIPTED_FLOOR[pair], f"scripted successes per condition: {wins}"


@pytest.mark.parametrize("robot", ["arm3", "arm4"])
def test_peg_offset_term_vanishes_with_the_peg_inserted_along_the_slot(robot):
    """The offset term compares ``peg_tip − ee`` with ``slot_bottom − slot_mouth``: zero (up to
    the slot's play) where the scripted controller has inserted the peg, large at the start."""
    env = make_env(robot, "peg")
    (term,) = [t for t in env.task_spec.shaped if isinstance(t, OffsetTerm)]
    for c in (0, 7):
        traj = env.rollout(c, scripted_controller(env, c))
        assert env.success(traj)
        segment = env.marker(term.marker, c) - env.marker(term.marker_base, c)
        offset = traj.point(term.point)[0] - traj.point(term.base)[0] - segment
        assert np.linalg.norm(offset[-1]) < 0.02
        assert np.linalg.norm(offset[0]) > 0.05


def test_tendon_state_is_tendon_lengths_and_velocities_only():
    env = make_env("tendon3", "pull", T=10)
    env.reset(0)
    for t in range(5):
        x = env.step(np.full(env.dU, 0.5 * (-1) ** t))
    np.testing.assert_array_equal(x[env.position_slice], env.data.ten_length)
    np.testing.assert_array_equal(x[env.velocity_slice], env.data.ten_velocity)
    q = env.data.qpos[env._robot_qadr]
    assert not np.isclose(x[env.agent_slice][:, None], q[None, :]).any()


@pytest.mark.parametrize("joint", ["shoulder", "elbow"])
def test_tendon1_spans_shoulder_and_elbow(joint):
    env = make_env("tendon3", "reach", T=5)
    env.reset(0)
    before = env.state()[0]
    env.data.qpos[env.model.joint(joint).qposadr[0]] += 0.2
    mujoco.mj_step1(env.model, env.data)
    assert abs(env.state()[0] - before) > 1e-3


def test_tendon_state_round_trips_through_joint_angles():
    env = make_env("tendon3", "pull", T=30)
    traj = env.rollout(3, noise_controller(env, 5))
    for x in traj.X[::7]:
        env.set_state(x)
        np.testing.assert_allclose(env.state(), x, atol=1e-9)


@pytest.mark.parametrize("pair", TEST_PAIRS, ids=lambda p: f"{p[0]}-{p[1]}")
def test_sparse_cost_is_constant_until_the_object_moves(pair):
    env = make_env(*pair, T=40)
    swing = noise_controller(env, 7, std=0.5)  # stays near home: never touches the object
    traj = env.rollout(0, swing)
    assert np.abs(traj.X[:, env.env_slice]).max() == 0.0
    assert np.ptp(traj.X[:, env.position_slice], axis=0).min() > 1e-3
    sparse = env.cost("sparse", 0, action_weight=0.0).expand(traj)
    (term,) = env.task_spec.terms("sparse")  # one term, on the object
    assert np.ptp(sparse.l[:-1]) == 0.0 and np.abs(sparse.lx[:, env.agent_slice]).max() == 0.0
    assert sparse.l[-1] == pytest.approx(term.final * sparse.l[0])  # its final multiplier
    shaped = env.cost("shaped", 0, action_weight=0.0).expand(traj)
    assert np.ptp(shaped.l) > 0.0


@pytest.mark.parametrize("pair", [("arm3", "button"), ("tendon3", "pull")])
def test_render_gives_a_nonempty_image(pair):
    env = make_env(*pair, T=5)
    env.reset(4)
    before = env.data.qpos.copy()
    img = env.render(64, 48)
    assert img.shape == (48, 64, 3) and img.dtype == np.uint8
    assert img.std() > 5
    np.testing.assert_array_equal(env.data.qpos, before)
