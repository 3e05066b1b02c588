"""A run's final outputs: the target's policies on disk and episodes.gif, one tile per test
condition, whose frames and outcomes are those of the policies' own mean-action episodes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from common.run.experiment import RunConfig
from common.run.views import animation
from common.run.views.animation import (
    BORDER,
    GIF_FILE,
    POLICIES_FILE,
    TILE,
    grid_frames,
    policy_tiles,
    replay_tiles,
    save_final_outputs,
)
from common.run.views.files import TRACKING_FILE
from common.trajopt.algorithm import initial_policy
from common.trajopt.io import load_policies

SMALL = dict(experiment="pull", T=20, samples=2, skill_iterations=1, iterations=1)


def _policies(cfg: RunConfig):
    env = cfg.make_env(cfg.spec.target_robot, cfg.spec.test_task)
    return env, {m: initial_policy(env, m, cfg.ilqg(env)) for m in env.test_conditions}


def test_final_outputs_are_the_policies_and_a_gif_of_every_condition(tmp_path):
    cfg = RunConfig(out=tmp_path, cache=tmp_path / "no-skills", **SMALL)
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
        assert 2 * side < height < 3 * side    # no source skill cached: two rows, the caption
        assert 2 <= gif.n_frames <= cfg.T // animation.STRIDE    # still frames are merged


def test_the_grid_shows_each_policys_own_episode(tmp_path):
    cfg = RunConfig(out=tmp_path, **SMALL)
    env, policies = _policies(cfg)
    steps = range(0, cfg.T, 5)
    frames = grid_frames([policy_tiles(env, policies, cfg.seed, steps, size=32)])
    assert len(frames) == len(steps)
    side = 32 + 2 * BORDER
    assert frames[0].shape == (side, len(env.test_conditions) * side, 3)
    for col, (m, tile) in enumerate(zip(env.test_conditions,
                                        policy_tiles(env, policies, cfg.seed, steps, 32),
                                        strict=True)):
        traj = env.rollout(m, lambda t, x, m=m: policies[m].act(t, x), seed=cfg.seed)
        assert tile[1] == bool(env.success(traj))
        # the tile's first frame is the condition's initial state, rendered alone
        env.reset(m, seed=cfg.seed)
        inner = (slice(BORDER, BORDER + 32), slice(col * side + BORDER, col * side + BORDER + 32))
        assert np.array_equal(frames[0][inner], env.render(32, 32))


def test_a_replayed_episode_looks_as_it_did_live(tmp_path):
    cfg = RunConfig(experiment="button", T=20, out=tmp_path)
    env, policies = _policies(cfg)
    steps = range(0, cfg.T, 4)
    live = policy_tiles(env, policies, cfg.seed, steps, size=32)
    demos = {m: (env.rollout(m, lambda t, x, m=m: policies[m].act(t, x), seed=cfg.seed).X, ok)
             for m, (_, ok) in zip(env.test_conditions, live, strict=True)}
    again = replay_tiles(env, demos, steps, size=32)
    for (frames, ok), (replayed, ok_again) in zip(live, again, strict=True):
        assert ok == ok_again
        assert all(np.array_equal(a, b) for a, b in zip(frames, replayed, strict=True))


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


@pytest.fixture(scope="module")
def inproc_run(tmp_path_factory):
    """A tiny ``run_local.py --inproc`` run: its folder, cache and printed output."""
    import contextlib
    import io

    import run_local

    root = tmp_path_factory.mktemp("inproc")
    argv = ["--inproc", "--experiment", "pull", "--T", "20", "--samples", "2",
            "--skill-iterations", "1", "--iterations", "2", "--embedding-epochs", "2",
            "--dtw-rounds", "1", "--out", str(root / "out"), "--cache", str(root / "c")]
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert run_local.main(argv) == 0
    return root / "out", root / "c", printed.getvalue()


@pytest.mark.slow
def test_run_local_inproc_writes_them_after_its_last_iteration(inproc_run):
    folder, _, out = inproc_run
    assert (f"wrote {folder / POLICIES_FILE}, {folder / GIF_FILE}, {folder / TRACKING_FILE}"
            in out)
    assert (folder / TRACKING_FILE).stat().st_size > 0
    with Image.open(folder / GIF_FILE) as gif:   # the source's demos on top
        assert gif.size[1] > 3 * (TILE + 2 * BORDER)
    env, _ = _policies(RunConfig(**SMALL))
    assert sorted(load_policies(folder / POLICIES_FILE)) == sorted(env.test_conditions)


@pytest.mark.slow
def test_tracking_measures_the_distance_along_the_policys_own_episode(inproc_run):
    from common.embedding.store import EMBEDDING_FILE, load_embedding
    from common.run.views.tracking import feature_distances

    folder, _, _ = inproc_run
    emb, policies = load_embedding(folder / EMBEDDING_FILE), load_policies(folder / POLICIES_FILE)
    env, _ = _policies(RunConfig(**SMALL))
    m = env.test_conditions[0]
    traj = env.rollout(m, lambda t, x: policies[m].act(t, x), seed=7)
    own = emb.g(traj.X[:, env.agent_slice])
    dist, ok = feature_distances(emb, own, env, m, policies[m], seed=7)
    assert dist.shape == (env.T,) and np.all(dist == 0) and ok == bool(env.success(traj))
    shifted, _ = feature_distances(emb, own + 1.0, env, m, policies[m], seed=7)
    np.testing.assert_allclose(shifted, np.sqrt(emb.feature_dim), rtol=1e-12)


@pytest.mark.slow
def test_the_initial_row_is_the_runs_own_decoded_start(inproc_run):
    from common.run.pipeline import all_feature_targets, target_optimizer

    folder, cache, _ = inproc_run
    cfg = RunConfig(**SMALL, embedding_epochs=2, dtw_rounds=1, out=folder, cache=cache)
    assert cfg.target_init == "decoded"   # pull's default
    scene = animation.Scene.of(cfg)
    assert scene.source is not None and scene.embedding is not None
    fbars = all_feature_targets(scene.embedding, scene.source)
    decoded = target_optimizer(cfg, scene.env, scene.embedding, fbars).policies
    env, pd = _policies(cfg)
    for m in env.test_conditions:
        np.testing.assert_array_equal(scene.first[m].k, decoded[m].k)
        assert not np.allclose(scene.first[m].k, pd[m].k)   # not the PD hold


def test_an_unreadable_source_skill_leaves_only_its_row_out(tmp_path):
    from common.run.pipeline import skill_spec

    cfg = RunConfig(out=tmp_path, cache=tmp_path / "cache", **SMALL)
    source = cfg.make_env(cfg.spec.source_robot, cfg.spec.test_task)
    entry = tmp_path / "cache" / skill_spec(cfg, cfg.spec.source_robot, cfg.spec.test_task,
                                            source.test_conditions).entry_name()
    entry.mkdir(parents=True)
    (entry / POLICIES_FILE).write_bytes(b"PK\x03\x04 cut short")   # a truncated entry
    (entry / "skill.json").write_text("{}")
    assert animation.cached_source_demos(cfg) is None
    assert save_final_outputs(cfg, _policies(cfg)[1], say=pytest.fail)[-1] == tmp_path / GIF_FILE
