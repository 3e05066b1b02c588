"""How many embedding fits a run uses: the experiment's default, the option, and what the
sweep records (so that runs with another count are not reused)."""

import pytest

from common.evaluation.execute import config_record
from common.run.experiment import RunConfig
from common.run.pipeline import embedding_config


def test_the_experiments_defaults_and_the_option():
    assert RunConfig(experiment="button").members == 1
    assert RunConfig(experiment="pull").members == 3
    assert RunConfig(experiment="pull", embedding_members=1).members == 1
    assert embedding_config(RunConfig(experiment="pull")).members == 3


def test_fewer_than_one_member_is_refused():
    with pytest.raises(ValueError, match="embedding_members"):
        RunConfig(embedding_members=0)


def test_the_run_record_holds_the_count_used():
    default, explicit = RunConfig(experiment="pull"), RunConfig(experiment="pull",
                                                                embedding_members=3)
    assert config_record(default)["embedding_members"] == 3
    assert config_record(default) == config_record(explicit)
    one = RunConfig(experiment="pull", embedding_members=1)
    assert config_record(one) != config_record(default)
