"""The in-process experiment on tiny sizes: every method runs a short transfer, the results
file has its fields, and a second run loads the skills from the cache."""

import json
from dataclasses import replace

import pytest

from common.embedding import mean_step_offset
from common.embedding.store import EMBEDDING_FILE, load_embedding
from common.run.experiment import METHODS, RunConfig
from common.run.inproc import run_inproc
from common.run.pipeline import learn_embedding, proxy_data, proxy_skills

TINY = dict(experiment="pull", T=20, samples=2, skill_iterations=1, iterations=1,
            embedding_epochs=2, dtw_rounds=1)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("skills")


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_a_short_transfer(method, cache, tmp_path):
    cfg = RunConfig(method=method, out=tmp_path, cache=cache, **TINY)
    res = run_inproc(cfg, say=lambda _m: None, command="test")
    data = json.loads((tmp_path / "results.json").read_text())
    for key in ("experiment", "method", "alignment", "seed", "success_rate",
                "episodes_per_iteration", "wall_s"):
        assert key in data
    assert data["method"] == method and len(data["success_rate"]) == cfg.iterations
    assert data["episodes_per_iteration"] == 2 * 4
    assert res.success_rate == data["success_rate"]
    assert (tmp_path / "curve.png").stat().st_size > 0
    assert (tmp_path / EMBEDDING_FILE).is_file() == cfg.uses_embedding
    if method not in ("none", "shaped"):
        assert load_embedding(tmp_path / EMBEDDING_FILE).method == method
        quality = data["extra"]["embedding_quality"]
        assert quality["ee_std"] > 0 and all(v == v for v in quality.values())  # no NaN
        assert data["extra"]["pairing"] == {"version": 0, "mean_step_offset": 0.0}  # time pairs


@pytest.mark.slow
def test_skills_are_cached_and_dtw_repairs(cache, tmp_path):
    # gain 0: DTW's re-pairing is taken, whatever it gains (on these tiny demos ifs's DTW path
    # is the diagonal, CCA's is not)
    cfg = RunConfig(method="cca", alignment="dtw", dtw_min_gain=0.0, out=tmp_path, cache=cache,
                    **TINY)
    first = proxy_skills(cfg, "arm3")
    entries = sorted(p.name for p in cache.iterdir())
    again = proxy_skills(cfg, "arm3")
    assert sorted(p.name for p in cache.iterdir()) == entries
    assert (again["reach"].X[0] == first["reach"].X[0]).all()
    data = proxy_data(cfg, first, proxy_skills(cfg, "tendon3"))
    fit = learn_embedding(cfg, data)
    assert fit.pairing.version == 1          # one DTW re-pairing round after the time pairing
    assert mean_step_offset(fit.pairing) > 0
    time_fit = learn_embedding(replace(cfg, alignment="time"), data)
    assert time_fit.pairing.version == 0
    assert learn_embedding(replace(cfg, dtw_min_gain=0.99), data).pairing.version == 0


def test_bad_options_name_the_choices():
    with pytest.raises(ValueError, match="choose one of"):
        RunConfig(method="magic")
    with pytest.raises(ValueError, match="proxy"):
        RunConfig(experiment="pull", proxies=("peg",))


@pytest.mark.slow
def test_same_seed_same_run(cache, tmp_path):
    """Skills, embedding and target iterations are all seeded: two runs agree exactly."""
    cfg = RunConfig(method="ifs", out=tmp_path / "a", cache=cache, **TINY)
    a = run_inproc(cfg, say=lambda _m: None, command="test")
    b = run_inproc(replace(cfg, out=tmp_path / "b"), say=lambda _m: None, command="test")
    assert a.extra["cost"] == b.extra["cost"]
    c = run_inproc(replace(cfg, seed=1, out=tmp_path / "c"), say=lambda _m: None, command="t")
    assert c.extra["cost"] != a.extra["cost"]


@pytest.mark.slow
def test_unit_transfer_scale_divides_by_the_feature_spread(cache, tmp_path):
    """With transfer_scale=unit the transfer term is the raw one over the spread of f̄."""
    import numpy as np

    from common.run.pipeline import (
        all_feature_targets,
        feature_spread,
        source_test_skill,
        target_costs,
    )

    cfg = RunConfig(method="cca", out=tmp_path, cache=cache, **TINY)
    emb = learn_embedding(cfg, proxy_data(cfg, proxy_skills(cfg, "arm3"),
                                          proxy_skills(cfg, "tendon3"))).embedding
    fbars = all_feature_targets(emb, source_test_skill(cfg))
    env = cfg.make_env("tendon3", "pull")
    traj = env.rollout(4, lambda t, x: np.zeros(env.dU))
    sparse = env.cost("sparse", 4).expand(traj).l
    terms = {scale: target_costs(replace(cfg, transfer_scale=scale), env, emb, fbars, 0)[4]
             .expand(traj).l - sparse for scale in ("unit", "raw")}
    spread = feature_spread(fbars)
    assert spread > 0 and not np.isclose(spread, 1.0)
    np.testing.assert_allclose(terms["unit"] * spread, terms["raw"], rtol=1e-9)


@pytest.mark.parametrize("method", ["shaped", "none"])
def test_costs_without_transfer_stay_the_same_objects_across_the_alpha_decay(method, tmp_path):
    """α's decay must not hand shaped or sparse-only targets new cost objects (the optimiser
    would skip a step adaptation at the decay for an objective that did not change)."""
    from common.run.pipeline import TargetCosts

    cfg = RunConfig(experiment="pull", method=method, out=tmp_path, cache=tmp_path)
    schedule = cfg.alpha_schedule
    assert schedule.late_alpha is not None and schedule.late_alpha != schedule.alpha
    costs = TargetCosts(cfg, cfg.make_env("tendon3", "pull"))
    before = costs(None, None, schedule.decay_from - 1)
    after = costs(None, None, schedule.decay_from)
    assert all(after[m] is before[m] for m in before)
