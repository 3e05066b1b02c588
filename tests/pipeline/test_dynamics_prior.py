"""``--dynamics-prior proxies``: the target's GMM prior starts from its own robot's proxy-skill
demos, laid out as episodes of the test task; parsed by every command, recorded by a sweep only
when on, for every method alike."""

import numpy as np
import pytest

from common.envs import make_env
from common.evaluation.cli import parse_args, sweep_from_args
from common.evaluation.execute import config_record
from common.run.experiment import RunConfig
from common.run.pipeline import as_test_episodes, prefill_prior, target_optimizer
from common.run.skills import Skill, SkillSpec
from common.trajopt.algorithm import ILQG

T = 20


def _skill(robot: str, task: str, seed: int) -> Skill:
    """A skill of random demos (two per condition): only their shapes and values matter here."""
    env = make_env(robot, task, T=T)
    rng = np.random.default_rng(seed)
    conditions = env.train_conditions[:2]
    X = {m: rng.standard_normal((2, T, env.dX)) for m in conditions}
    U = {m: rng.standard_normal((2, T, env.dU)) for m in conditions}
    return Skill(SkillSpec(robot, task, tuple(conditions), demos=2, seed=seed, T=T), X, U,
                 {m: np.ones(2, bool) for m in conditions}, (), (), {}, {})


def test_proxy_demos_become_test_episodes_with_the_object_at_rest():
    env = make_env("arm4", "button", T=T)
    skills = {"reach": _skill("arm4", "reach", 0), "push": _skill("arm4", "push", 1)}
    X, U = as_test_episodes(env, skills)
    assert X.shape == (8, T, env.dX) and U.shape == (8, T, env.dU)
    reach = make_env("arm4", "reach", T=T)
    first = skills["reach"].X[reach.train_conditions[0]]
    np.testing.assert_array_equal(X[:2, :, env.agent_slice], first[:, :, reach.agent_slice])
    np.testing.assert_array_equal(U[:2], skills["reach"].U[reach.train_conditions[0]])
    rest = env.x0(env.test_conditions[0])[env.env_slice]
    np.testing.assert_array_equal(X[:, :, env.env_slice], np.broadcast_to(rest, (8, T, 2)))


def test_the_prior_holds_the_demos_before_the_first_samples_and_the_run_goes_on():
    env = make_env("arm4", "button", T=T)
    skills = {"reach": _skill("arm4", "reach", 0)}
    cfg = RunConfig(method="shaped", dynamics_prior="proxies", T=T, samples=2)
    opt = target_optimizer(cfg, env, None, None, skills)
    assert opt.prior.gmm is not None and list(opt.prior.conditions) == [-1] * 4
    log = opt.iterate({m: env.cost("shaped", m) for m in env.test_conditions})
    assert np.isfinite(log.cost) and len(opt.prior.X) == 4 + 2 * len(env.test_conditions)
    fresh = target_optimizer(RunConfig(method="shaped", T=T, samples=2), env, None, None)
    assert fresh.prior.gmm is None
    with pytest.raises(ValueError, match="proxy skills"):
        target_optimizer(cfg, env, None, None)


def test_demos_of_another_length_are_refused():
    env = make_env("arm4", "button", T=T + 1)
    opt = ILQG(env, env.test_conditions)
    with pytest.raises(ValueError, match="do not fit"):
        prefill_prior(opt, env, {"reach": _skill("arm4", "reach", 0)})


def test_the_option_parses_and_the_sweep_records_it_only_when_on():
    sweep = sweep_from_args(parse_args(["--experiment", "button", "--methods", "none",
                                        "--dynamics-prior", "proxies"]))
    assert sweep.base.target_prior == "proxies"
    assert RunConfig().target_prior == "fresh"
    with pytest.raises(ValueError, match="dynamics prior"):
        RunConfig(dynamics_prior="global")
    on, off = RunConfig(dynamics_prior="proxies"), RunConfig(dynamics_prior="fresh")
    assert config_record(on)["dynamics_prior"] == "proxies"
    assert "dynamics_prior" not in config_record(off)
    assert {k: v for k, v in config_record(on).items() if k != "dynamics_prior"} == \
        config_record(off)
