"""The DTW re-pairing's minimum gain: the option, its range, and where a run records it
(its effect on the EM: tests/pipeline/test_inproc.py)."""

import argparse

import pytest

from common.evaluation.cli import parse_args, sweep_from_args
from common.evaluation.execute import config_record
from common.run.experiment import RunConfig, add_run_args, run_config_from_args
from services.embedding_learner.core import fit_tag


def test_the_option_is_parsed_and_recorded():
    p = argparse.ArgumentParser()
    add_run_args(p)
    default = run_config_from_args(p.parse_args(["--alignment", "dtw"]))
    always = run_config_from_args(p.parse_args(["--alignment", "dtw", "--dtw-min-gain", "0"]))
    assert default.dtw_min_gain == 0.1 and always.dtw_min_gain == 0.0
    assert config_record(default)["dtw_min_gain"] == 0.1
    assert config_record(default) != config_record(always)
    assert fit_tag(default) != fit_tag(always) and "-g" not in fit_tag(always)
    sweep = sweep_from_args(parse_args(["--experiment", "button", "--dtw-min-gain", "0.2"]))
    assert sweep.base.dtw_min_gain == 0.2


def test_time_pairing_fits_are_named_without_the_gain():
    # time pairing never re-pairs, so its fits are the same whatever the gain
    assert fit_tag(RunConfig(dtw_min_gain=0.1)) == fit_tag(RunConfig(dtw_min_gain=0.0))
    assert "-g0.1" in fit_tag(RunConfig(alignment="dtw"))


@pytest.mark.parametrize("bad", [-0.1, 1.0])
def test_a_gain_outside_zero_one_is_refused(bad):
    with pytest.raises(ValueError, match="dtw_min_gain"):
        RunConfig(dtw_min_gain=bad)
