"""``--init-policy decoded``: the target starts along the states that g read backwards gives for
the source's feature targets (every method with a transfer term), parsed by every command,
recorded by a sweep only when on; none and shaped keep the PD start."""

import argparse

import numpy as np
import pytest

from common.embedding import MappedEmbedding, Normalizer
from common.embedding.maps import LinearMap
from common.envs import make_env
from common.evaluation.cli import parse_args, sweep_from_args
from common.evaluation.execute import config_record
from common.run.experiment import EXPERIMENTS, RunConfig, add_run_args, run_config_from_args
from common.run.pipeline import decoded_reference, target_optimizer
from common.trajopt.algorithm import initial_policy

T = 20


def test_the_options_parse_and_default_to_the_experiments():
    p = argparse.ArgumentParser()
    add_run_args(p)
    cfg = run_config_from_args(p.parse_args([]))
    spec = EXPERIMENTS["button"]
    assert (cfg.target_init, cfg.tracking_gain) == (spec.init_policy, spec.init_gain)
    cfg = run_config_from_args(p.parse_args(["--init-policy", "decoded", "--init-gain", "3"]))
    assert (cfg.target_init, cfg.tracking_gain) == ("decoded", 3.0)
    for method in ("none", "shaped"):   # nothing to decode: the PD start
        assert RunConfig(method=method, init_policy="decoded").target_init == "pd"
    sweep = sweep_from_args(parse_args(["--experiment", "pull", "--methods", "ifs",
                                        "--init-policy", "decoded", "--init-gain", "2"]))
    assert (sweep.base.init_policy, sweep.base.init_gain) == ("decoded", 2.0)


def test_bad_values_are_refused():
    with pytest.raises(ValueError, match="initial policy"):
        RunConfig(init_policy="lqr")
    with pytest.raises(ValueError, match="init_gain"):
        RunConfig(init_gain=0.0)


def test_the_sweep_record_says_a_decoded_start_only():
    pd, decoded = RunConfig(init_policy="pd"), RunConfig(init_policy="decoded", init_gain=3.0)
    assert "init_policy" not in config_record(pd) and "init_gain" not in config_record(pd)
    assert (config_record(decoded)["init_policy"], config_record(decoded)["init_gain"]) == \
        ("decoded", 3.0)
    rest = {k: v for k, v in config_record(decoded).items() if k not in ("init_policy",
                                                                          "init_gain")}
    assert rest == config_record(pd)


def _identity_embedding(d: int) -> MappedEmbedding:
    """g = the normalised agent state itself (f likewise): read backwards exactly."""
    norm = Normalizer(np.zeros(d), np.ones(d))
    return MappedEmbedding("test", norm, LinearMap.identity(d), norm, LinearMap.identity(d))


def _inputs():
    env = make_env("arm4", "button", T=T)
    d = env.agent_slice.stop - env.agent_slice.start
    emb = _identity_embedding(d)
    x0 = {m: env.x0(m)[env.agent_slice] for m in env.test_conditions}
    paths = {m: x0[m] + np.linspace(0, 1, T)[:, None] * 0.1 * (1 + np.arange(d)) for m in x0}
    return env, emb, paths


def test_the_decoded_start_tracks_gs_inverse_of_the_feature_targets():
    env, emb, paths = _inputs()
    cfg = RunConfig(init_policy="decoded", init_gain=3.0, T=T)
    opt = target_optimizer(cfg, env, emb, paths)   # f̄ = g(path): the path comes back
    base = cfg.ilqg(env)
    for m in env.test_conditions:
        X_ref = decoded_reference(env, emb, paths[m], m)
        np.testing.assert_allclose(X_ref[:, env.agent_slice], paths[m], atol=1e-8)
        np.testing.assert_allclose(X_ref[:, env.env_slice],
                                   np.broadcast_to(env.x0(m)[env.env_slice], (T, 2)))
        policy = opt.policies[m]
        actions = np.einsum("tux,tx->tu", policy.K, X_ref) + policy.k
        np.testing.assert_allclose(actions, 0.0, atol=1e-9)   # on its reference: no push
        np.testing.assert_allclose(policy.K[0], 3.0 * initial_policy(env, m, base).K[0])


def test_pd_and_the_methods_without_transfer_start_from_pd():
    env, emb, paths = _inputs()
    for cfg in (RunConfig(init_policy="pd", T=T),
                RunConfig(method="none", init_policy="decoded", T=T)):
        opt = target_optimizer(cfg, env, emb, paths)
        for m in env.test_conditions:
            expected = initial_policy(env, m, cfg.ilqg(env))
            np.testing.assert_array_equal(opt.policies[m].k, expected.k)
            np.testing.assert_array_equal(opt.policies[m].K, expected.K)
