"""A run's final outputs: the target's policies on disk and episodes.gif, one tile per test
condition, whose frames and outcomes are those of the policies' own mean-action episodes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from common import animation
from common.animation import (
    BORDER,
    GIF_FILE,
    POLICIES_FILE,
    TILE,
    condition_grid,
    save_final_outputs,
)
from common.experiment import RunConfig
from common.trajopt.algorithm import initial_policy
from common.trajopt.io import load_policies

SMALL = dict(experiment="pull", T=20, samples=2, skill_iterations=1, iterations=1)


def _policies(cfg: RunConfig):
    env = cfg.make_env(cfg.spec.target_robot, cfg.spec.test_task)
    return env, {m: initial_policy(env, m, cfg.ilqg(env)) for m in env.test_conditions}


def test_final_outputs_are_the_policies_and_a_gif_of_every_condition(tmp_path):
    cfg = RunConfig(out=tmp_path, **SMALL)
    env, policies = _policies(cfg)
    written = save_final_outputs(cfg, policies, say=pytest.fail)
    assert written == [tmp_path / POLICIES_FILE, tmp_path / GIF_FILE]
    back = load_policies(tmp_path / POLICIES_FILE)
    assert sorted(back) == sorted(policies)
    for m, pol in policies.items():
        assert np.array_equal(back[m].K, pol.K) and np.array_equal(back[m].k, pol.k)
    side = TILE + 2 * BORDER
    with Image.open(tmp_path / GIF_FILE) as gif:
        width, height = gif.size
        assert width == len(env.test_conditions) * side
        assert height > 2 * side                                 # two rows under the caption
        assert 2 <= gif.n_frames <= cfg.T // animation.STRIDE    # still frames are merged


def test_the_grid_shows_each_policys_own_episode(tmp_path):
    cfg = RunConfig(out=tmp_path, **SMALL)
    env, policies = _policies(cfg)
    frames, success = condition_grid(env, [policies], cfg.seed, size=32, stride=5)
    assert len(frames) == len(range(0, cfg.T, 5))
    assert frames[0].shape == (32 + 2 * BORDER, len(env.test_conditions) * (32 + 2 * BORDER), 3)
    for col, m in enumerate(env.test_conditions):
        traj = env.rollout(m, lambda t, x, m=m: policies[m].act(t, x), seed=cfg.seed)
        assert success[0][col] == bool(env.success(traj))
        # the tile's first frame is the condition's initial state, rendered alone
        env.reset(m, seed=cfg.seed)
        x0 = (slice(BORDER, BORDER + 32), slice(col * (32 + 2 * BORDER) + BORDER,
                                                col * (32 + 2 * BORDER) + BORDER + 32))
        assert np.array_equal(frames[0][x0], env.render(32, 32))


def test_a_tile_is_framed_green_only_where_its_episode_succeeds():
    frame = np.zeros((4, 4, 3), dtype=np.uint8)
    won, lost = animation._framed([frame], True)[0], animation._framed([frame], False)[0]
    assert tuple(won[0, 0]) == animation._GREEN and tuple(lost[0, 0]) == animation._GREY
    assert not won[BORDER:-BORDER, BORDER:-BORDER].any()        # the frame itself untouched


def test_a_gif_that_cannot_be_rendered_costs_nothing_but_itself(tmp_path, monkeypatch):
    def no_gl(*_args, **_kwargs):
        raise RuntimeError("no OpenGL context")

    monkeypatch.setattr(animation, "save_episodes_gif", no_gl)
    cfg = RunConfig(out=tmp_path, **SMALL)
    said: list[str] = []
    written = save_final_outputs(cfg, _policies(cfg)[1], say=said.append)
    assert written == [tmp_path / POLICIES_FILE] and (tmp_path / POLICIES_FILE).is_file()
    assert said == [f"{GIF_FILE} not written: RuntimeError: no OpenGL context"]
    assert not (tmp_path / GIF_FILE).exists()


def test_run_local_inproc_writes_them_after_its_last_iteration(tmp_path, capsys):
    import run_local

    argv = ["--inproc", "--experiment", "pull", "--T", "20", "--samples", "2",
            "--skill-iterations", "1", "--iterations", "2", "--embedding-epochs", "2",
            "--dtw-rounds", "1", "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "c")]
    assert run_local.main(argv) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'out' / POLICIES_FILE} and {tmp_path / 'out' / GIF_FILE}" in out
    assert (tmp_path / "out" / GIF_FILE).stat().st_size > 0
    env, _ = _policies(RunConfig(**SMALL))
    assert sorted(load_policies(tmp_path / "out" / POLICIES_FILE)) == sorted(env.test_conditions)
