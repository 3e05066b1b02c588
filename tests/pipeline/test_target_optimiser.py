"""The target's optimiser settings: the experiment's update rejection and KL step on top of the
robot's defaults; the known skills keep the defaults."""

import pytest

from common.envs import make_env
from common.run.experiment import EXPERIMENTS, RunConfig
from common.trajopt.defaults import config_for


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_target_takes_the_experiments_settings(name):
    spec = EXPERIMENTS[name]
    env = make_env(spec.target_robot, spec.test_task)
    cfg = RunConfig(experiment=name, seed=3, samples=4).ilqg(env)
    assert (cfg.kl_step, cfg.reject_worse) == (spec.kl_step, spec.reject_worse)
    assert (cfg.seed, cfg.num_samples) == (3, 4)
    assert cfg.pd_gains == config_for(env).pd_gains


def test_button_steps_twice_as_far_and_skills_keep_the_default():
    env = make_env("arm4", "button")
    assert RunConfig(experiment="button").ilqg(env).kl_step == 2.0
    assert RunConfig(experiment="pull").ilqg(make_env("tendon3", "pull")).kl_step == 1.0
    assert config_for(env).kl_step == 1.0  # the known skills' optimiser (common.run.skills)
