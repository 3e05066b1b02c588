"""The image experiment in process on tiny frames: the embedding sees the demos' frames, the
target's state carries g of each step's frame, its transfer cost is exactly quadratic in those
points, the pixel baselines run, and the views include the feature-point figure."""

from __future__ import annotations

import json

import numpy as np
import pytest

from common.embedding.store import EMBEDDING_FILE, load_embedding
from common.envs.observed import ObservedEnv
from common.run.experiment import RunConfig
from common.run.images import flat, render_demos
from common.run.inproc import run_inproc
from common.run.pipeline import (
    all_feature_targets,
    proxy_data,
    proxy_skills,
    source_test_skill,
    target_costs,
    target_env,
)
from common.run.views.animation import final_outputs_hook

TINY = dict(experiment="push-image", image_size=8, T=12, samples=2, skill_iterations=1,
            iterations=1)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("skills")


def test_options_refuse_what_an_image_run_cannot_do(tmp_path):
    with pytest.raises(ValueError, match="sees states"):
        RunConfig(experiment="button", image_size=16, out=tmp_path)
    with pytest.raises(ValueError, match="starts from pd"):
        RunConfig(experiment="push-image", init_policy="decoded", out=tmp_path)
    assert RunConfig(experiment="push-image", out=tmp_path).frame_size == (64, 64)
    assert RunConfig(experiment="push-state", out=tmp_path).frame_size is None


@pytest.mark.slow
def test_the_embedding_sees_frames_and_the_target_their_points(cache, tmp_path):
    cfg = RunConfig(out=tmp_path, cache=cache, **TINY)
    source, target = proxy_skills(cfg, "arm3"), proxy_skills(cfg, "arm4")
    data = proxy_data(cfg, source, target)
    assert data.source_dim == data.target_dim == 8 * 8 * 3
    frames = render_demos(source["reach"], 0, (8, 8))
    np.testing.assert_array_equal(data.source[next(iter(data.source))], flat(frames[0]))
    run_inproc(cfg, say=print, command="test", on_iteration=final_outputs_hook(cfg, say=print))
    assert (tmp_path / "features.png").stat().st_size > 0
    emb = load_embedding(tmp_path / EMBEDDING_FILE)
    assert emb.method == "ifs" and emb.feature_dim == 32 and emb.map_S is not None
    env = target_env(cfg, emb)
    assert isinstance(env, ObservedEnv) and env.dX == 12 + 32
    fbars = all_feature_targets(emb, source_test_skill(cfg), cfg.frame_size)
    traj = env.rollout(4, lambda t, x: np.zeros(env.dU), seed=0)
    transfer = target_costs(cfg, env, emb, fbars, 0)[4].expand(traj)
    sparse = env.cost("sparse", 4).expand(traj)
    points = traj.X[:, env.feature_slice] - fbars[4]
    weight = transfer.lxx[0, env.feature_slice, env.feature_slice][0, 0] \
        - sparse.lxx[0, env.feature_slice, env.feature_slice][0, 0]
    np.testing.assert_allclose(transfer.l - sparse.l, 0.5 * weight * (points ** 2).sum(1))
    np.testing.assert_allclose((transfer.lx - sparse.lx)[:, env.feature_slice], weight * points)
    extra = json.loads((tmp_path / "results.json").read_text())["extra"]
    assert -10 < extra["embedding_quality"]["ee_r2_source"] <= 1
    assert extra["frames"]["size"] == [8, 8] and extra["frames"]["renderer"]


@pytest.mark.slow
@pytest.mark.parametrize("method", ["random", "cca", "kcca-linear", "none"])
def test_the_pixel_baselines_run(method, cache, tmp_path):
    cfg = RunConfig(method=method, out=tmp_path, cache=cache, **TINY)
    res = run_inproc(cfg, say=lambda _m: None, command="test")
    assert len(res.success_rate) == 1
    assert (tmp_path / EMBEDDING_FILE).is_file() == (method != "none")
