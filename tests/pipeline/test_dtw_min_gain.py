"""The DTW re-pairing's minimum gain: the option, its range, and where a run records it."""

import argparse

import pytest

from common.evaluation.cli import parse_args, sweep_from_args
from common.evaluation.execute import config_record
from common.experiment import RunConfig, add_run_args, run_config_from_args
from common.pipeline import embedding_config
from services.embedding_learner.core import fit_tag


def test_the_option_reaches_the_embedding_and_is_recorded():
    p = argparse.ArgumentParser()
    add_run_args(p)
    plain = run_config_from_args(p.parse_args(["--alignment", "dtw"]))
    gained = run_config_from_args(p.parse_args(["--alignment", "dtw", "--dtw-min-gain", "0.1"]))
    assert plain.dtw_min_gain == 0.0 and gained.dtw_min_gain == 0.1
    assert embedding_config(gained).ifs.dtw_min_gain == 0.1
    assert config_record(gained)["dtw_min_gain"] == 0.1
    assert config_record(gained) != config_record(plain)
    assert fit_tag(gained) != fit_tag(plain) and "-g" not in fit_tag(plain)
    sweep = sweep_from_args(parse_args(["--experiment", "button", "--dtw-min-gain", "0.2"]))
    assert sweep.base.dtw_min_gain == 0.2


@pytest.mark.parametrize("bad", [-0.1, 1.0])
def test_a_gain_outside_zero_one_is_refused(bad):
    with pytest.raises(ValueError, match="dtw_min_gain"):
        RunConfig(dtw_min_gain=bad)
