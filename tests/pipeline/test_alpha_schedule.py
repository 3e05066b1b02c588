"""The transfer weight's schedule: the experiment's default and the options that replace it."""

import argparse

import pytest

from common.run.experiment import (
    EXPERIMENTS,
    AlphaSchedule,
    RunConfig,
    add_run_args,
    run_config_from_args,
)


def _parse(*argv: str) -> RunConfig:
    parser = argparse.ArgumentParser()
    add_run_args(parser)
    return run_config_from_args(parser.parse_args(list(argv)))


def test_schedule_switches_at_decay_from():
    s = AlphaSchedule(10.0, late_alpha=5.0, decay_from=12)
    assert [s.at(i) for i in (0, 11, 12, 19)] == [10.0, 10.0, 5.0, 5.0]
    assert AlphaSchedule(2.0).at(100) == 2.0


def test_default_is_the_experiments_schedule():
    for name, spec in EXPERIMENTS.items():
        assert RunConfig(experiment=name).alpha_schedule == spec.alpha
    assert EXPERIMENTS["pull"].alpha.late_alpha is not None  # pull's α decays (the paper)


def test_alpha_alone_is_constant_and_the_other_options_replace_parts():
    spec = EXPERIMENTS["pull"].alpha
    constant = _parse("--experiment", "pull", "--alpha", "3").alpha_schedule
    assert [constant.at(i) for i in range(30)] == [3.0] * 30
    assert _parse("--experiment", "pull", "--decay-from", "4").alpha_schedule == AlphaSchedule(
        spec.alpha, spec.late_alpha, 4)
    assert _parse("--experiment", "pull", "--late-alpha", "0.5").alpha_schedule == AlphaSchedule(
        spec.alpha, 0.5, spec.decay_from)
    full = _parse("--experiment", "button", "--alpha", "10", "--late-alpha", "1",
                  "--decay-from", "8")
    assert full.alpha_schedule == AlphaSchedule(10.0, 1.0, 8)


def test_negative_decay_from_is_refused():
    with pytest.raises(ValueError, match="decay_from"):
        RunConfig(experiment="pull", decay_from=-1)
