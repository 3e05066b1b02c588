"""The ``workspace`` camera frames everything of the image experiment (the base, both arms'
episodes, every condition's block and goal) and little more; stored states render to the very
pixels rendered live; the GL implementation is named."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from common.envs import make_env
from common.envs.controllers import noise_controller, scripted_controller
from common.envs.render import WORKSPACE_CAMERA, gl_info

ROBOTS = ("arm3", "arm4")
SIZE = 64
RIM = np.array([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)], dtype=float)
BLOCK_RADIUS = 0.04  # assets/push.xml: the block and the goal disc


def project(model: mujoco.MjModel, data: mujoco.MjData, points: np.ndarray,
            size: int = SIZE) -> np.ndarray:
    """Pixel coordinates ``[N, 2]`` (column, row; 0 at the top left corner's edge) of world
    ``points`` ``[N, 3]`` in a square ``size`` px frame of the workspace camera."""
    cam = model.camera(WORKSPACE_CAMERA).id
    R, eye = data.cam_xmat[cam].reshape(3, 3), data.cam_xpos[cam]
    v = (points - eye) @ R  # camera frame: x right, y up, looking along -z
    f = 0.5 * size / math.tan(math.radians(model.cam_fovy[cam]) / 2)
    return np.c_[0.5 * size + f * v[:, 0] / -v[:, 2], 0.5 * size - f * v[:, 1] / -v[:, 2]]


def _link_rims(env) -> np.ndarray:
    """Points on the outline of every arm link's capsule (both ends, four sides)."""
    m, d = env.model, env.data
    out = []
    for g in range(m.ngeom):
        if m.geom(g).name.startswith("link"):
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
            half, radius = m.geom_size[g, 1], m.geom_size[g, 0]
            for end in (d.geom_xpos[g] + half * axis, d.geom_xpos[g] - half * axis):
                out.append(end + radius * RIM)
    return np.concatenate(out)


def _workspace_points(robot: str) -> np.ndarray:
    """What the camera must see for ``robot``: the base, the arm's links in every step of the
    scripted blockpush (all 8 conditions) and reach (training conditions) episodes, and the
    block's outline along the way and the goal's, each with its outline."""
    points = [np.array([0.04, 0.04, 0.0]) * RIM]
    for task, conditions in (("blockpush", range(8)), ("reach", range(4))):
        env = make_env(robot, task)
        for c in conditions:
            control = scripted_controller(env, c)
            env.reset(c)
            for t in range(env.T):
                mujoco.mj_kinematics(env.model, env.data)
                points.append(_link_rims(env))
                if task == "blockpush":
                    points.append(env.data.site("block").xpos + BLOCK_RADIUS * RIM)
                env.step(control(t, env.state()))
            for marker in ("goal",) if task == "blockpush" else ("target",):
                points.append(env.marker(marker, c) + BLOCK_RADIUS * RIM)
    return np.concatenate(points)


@pytest.fixture(scope="module")
def pixels() -> dict[str, np.ndarray]:
    out = {}
    for robot in ROBOTS:
        env = make_env(robot, "blockpush")
        mujoco.mj_forward(env.model, env.data)
        out[robot] = project(env.model, env.data, _workspace_points(robot))
    return out


def test_workspace_camera_is_the_same_for_both_robots_and_looks_straight_down():
    poses = []
    for robot in (*ROBOTS, "tendon3"):
        env = make_env(robot, "reach")
        mujoco.mj_forward(env.model, env.data)
        cam = env.model.camera(WORKSPACE_CAMERA).id
        poses.append((env.data.cam_xpos[cam].copy(), env.data.cam_xmat[cam].copy(),
                      env.model.cam_fovy[cam]))
        np.testing.assert_allclose(env.data.cam_xmat[cam].reshape(3, 3)[:, 2], [0, 0, 1])
    for pose in poses[1:]:
        for a, b in zip(poses[0], pose, strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("robot", ROBOTS)
def test_workspace_camera_sees_everything_with_little_to_spare(pixels, robot):
    """Every point is in the frame, at least a pixel from its edges; and the frame is tight:
    on each side something comes within 3 px (at 64 px) of the edge, for one robot or the
    other."""
    px = pixels[robot]
    assert px.min() >= 1.0 and px.max() <= SIZE - 1.0, (px.min(0), px.max(0))
    both = np.concatenate(list(pixels.values()))
    margins = np.r_[both.min(0), SIZE - both.max(0)]
    assert margins.max() < 3.0, f"margins (left, top, right, bottom): {margins}"


@pytest.mark.parametrize("robot", ROBOTS)
def test_block_goal_and_arm_show_in_their_colours(robot):
    """At 64 px the block's centre pixel is white, the goal's red and the ee's link blue, in
    every condition (the projection and the rendering agree)."""
    env = make_env(robot, "blockpush")
    for c in range(8):
        env.reset(c)
        img = env.render(SIZE, SIZE, WORKSPACE_CAMERA).astype(int)
        mujoco.mj_forward(env.model, env.data)
        wrist = env.data.site("ee").xpos - 0.03 * env.data.site("ee").xmat.reshape(3, 3)[:, 0]
        names = ("block", "goal")
        spots = [env.data.site(n).xpos for n in names] + [wrist]
        (bc, br), (gc, gr), (ac, ar) = project(env.model, env.data, np.array(spots)).astype(int)
        r, g, b = img[br, bc]
        assert min(r, g, b) > 180, f"block pixel {img[br, bc]} in condition {c}"
        r, g, b = img[gr, gc]
        assert r > 150 and g < 80 and b < 80, f"goal pixel {img[gr, gc]} in condition {c}"
        r, g, b = img[ar, ac]
        assert b > 120 and b > r + 40, f"link pixel {img[ar, ac]} in condition {c}"


@pytest.mark.parametrize("pair", [("arm3", "blockpush"), ("arm4", "blockpush"),
                                  ("tendon3", "pull")], ids=lambda p: f"{p[0]}-{p[1]}")
def test_render_states_reproduces_the_live_frames(pair):
    """Frames rendered during an episode equal ``render_states`` of its recorded states, bit
    for bit, rendered later while the env is in another episode, which stays untouched."""
    env = make_env(*pair, T=30)
    condition = 4
    scripted = scripted_controller(env, condition)
    noise = noise_controller(env, 3, std=0.3)
    live = []

    def control(t: int, x: np.ndarray) -> np.ndarray:
        live.append(env.render(48, 48, WORKSPACE_CAMERA))
        return scripted(t, x) + noise(t, x)

    traj = env.rollout(condition, control)
    assert np.ptp(traj.X[:, env.env_slice]) > 0 or pair[1] != "blockpush"  # the block moved
    env.reset(1, seed=2)
    env.step(np.full(env.dU, 0.3))
    before = env.state(), env.data.qpos.copy(), env.model.body_pos.copy()
    frames = env.render_states(traj.X, condition, 48, 48)
    assert frames.shape == (env.T, 48, 48, 3) and frames.dtype == np.uint8
    assert np.array_equal(frames, np.stack(live))
    np.testing.assert_array_equal(env.state(), before[0])
    np.testing.assert_array_equal(env.data.qpos, before[1])
    np.testing.assert_array_equal(env.model.body_pos, before[2])
    assert not np.array_equal(env.render_states(traj.X[:1], 0, 48, 48)[0], frames[0])


def test_render_states_refuses_bad_states():
    env = make_env("arm3", "blockpush", T=5)
    with pytest.raises(ValueError, match="shape"):
        env.render_states(np.zeros(env.dX), 0)
    with pytest.raises(ValueError, match="finite"):
        env.render_states(np.full((2, env.dX), np.nan), 0)
    with pytest.raises(ValueError, match="condition"):
        env.render_states(np.zeros((2, env.dX)), 8)


def test_gl_info_names_the_implementation():
    info = gl_info()
    assert set(info) >= {"vendor", "renderer", "version", "mujoco_gl", "mujoco"}
    for key in ("vendor", "renderer", "version", "mujoco"):
        assert isinstance(info[key], str) and info[key].strip(), key
    env = make_env("arm3", "blockpush", T=5)  # rendering still works after the query
    assert env.render(32, 32, WORKSPACE_CAMERA).std() > 5
