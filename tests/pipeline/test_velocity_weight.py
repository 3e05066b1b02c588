"""How loud the velocities are in the embedding's input: the normaliser's velocity weight, the
experiments' defaults, the option, and what a sweep and the learner's fit tag record."""

import argparse

import numpy as np
import pytest

from common.embedding.normalize import DEFAULT_STD_FLOOR, Normalizer
from common.evaluation.execute import config_record
from common.run.experiment import RunConfig, add_run_args, run_config_from_args
from common.run.pipeline import embedding_config
from services.embedding_learner.core import fit_tag


def _states(seed: int = 0, d: int = 6) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(200, d)) * rng.uniform(0.1, 3.0, size=d) + rng.normal(size=d)


def test_the_weight_divides_only_the_velocity_halfs_std():
    x = _states()
    plain, weighted = Normalizer.fit(x), Normalizer.fit(x, velocity_weight=0.3)
    np.testing.assert_array_equal(weighted.mean, plain.mean)
    np.testing.assert_array_equal(weighted.std[:3], plain.std[:3])
    np.testing.assert_allclose(weighted.std[3:], plain.std[3:] / 0.3)
    z = weighted(x)
    np.testing.assert_allclose(z.std(axis=0), [1, 1, 1, 0.3, 0.3, 0.3], rtol=1e-9)


def test_weight_one_is_the_plain_normalisation_exactly():
    x = _states(1)
    assert np.array_equal(Normalizer.fit(x, velocity_weight=1.0).std,
                          np.maximum(x.std(axis=0), DEFAULT_STD_FLOOR))


@pytest.mark.parametrize("weight", [0.0, -0.5, 1.5])
def test_a_weight_outside_0_1_is_refused(weight):
    with pytest.raises(ValueError, match="velocity_weight"):
        Normalizer.fit(_states(), velocity_weight=weight)
    with pytest.raises(ValueError, match="velocity_weight"):
        RunConfig(velocity_weight=weight)


def test_a_state_without_equal_halves_is_refused_when_weighted():
    x = _states(d=5)
    Normalizer.fit(x)   # unweighted: any width
    with pytest.raises(ValueError, match="equal halves"):
        Normalizer.fit(x, velocity_weight=0.5)


def test_the_experiments_defaults_and_the_option():
    assert RunConfig(experiment="button").velocities == 1.0
    assert RunConfig(experiment="pull").velocities == 0.1
    assert RunConfig(experiment="pull", velocity_weight=1.0).velocities == 1.0
    assert embedding_config(RunConfig(experiment="pull")).velocity_weight == 0.1
    assert embedding_config(RunConfig(experiment="button")).velocity_weight == 1.0


def test_the_command_line_option_reaches_the_run():
    p = argparse.ArgumentParser()
    add_run_args(p)
    assert run_config_from_args(p.parse_args(["--experiment", "pull"])).velocities == 0.1
    cfg = run_config_from_args(p.parse_args(["--experiment", "pull", "--velocity-weight", "1"]))
    assert cfg.velocities == 1.0


def test_the_run_record_and_the_fit_tag_hold_the_weight_used():
    default, explicit = RunConfig(experiment="pull"), RunConfig(experiment="pull",
                                                                velocity_weight=0.1)
    assert config_record(default)["velocity_weight"] == 0.1
    assert config_record(default) == config_record(explicit)
    plain = RunConfig(experiment="pull", velocity_weight=1.0)
    assert config_record(plain) != config_record(default)
    assert fit_tag(plain) != fit_tag(default)
    assert "-v" not in fit_tag(RunConfig(experiment="button"))
