"""How many canonical directions CCA and KCCA keep: the option, its reach into the fit, and
what a run records (another count is another run for cca and kcca-*, the same run for others)."""

import argparse

import numpy as np
import pytest

from common.embedding.data import ProxyData, TrajKey
from common.evaluation.cli import parse_args, sweep_from_args
from common.evaluation.execute import config_record
from common.run.experiment import CANONICAL_METHODS, RunConfig, add_run_args, run_config_from_args
from common.run.pipeline import embedding_config, learn_embedding
from services.embedding_learner.core import fit_tag


def _two_views(seed: int = 0) -> ProxyData:
    """Source (6-d) and target (8-d) states that are two linear views of one 3-d latent."""
    rng = np.random.default_rng(seed)
    view_s, view_t = rng.normal(size=(3, 6)), rng.normal(size=(3, 8))
    src, tgt = {}, {}
    for c in range(4):
        z = rng.normal(size=(30, 3))
        src[TrajKey("reach", c, 0)] = z @ view_s + 0.01 * rng.normal(size=(30, 6))
        tgt[TrajKey("reach", c, 0)] = z @ view_t + 0.01 * rng.normal(size=(30, 8))
    return ProxyData(src, tgt, "arm3", "arm4")


def test_fewer_than_one_direction_is_refused():
    with pytest.raises(ValueError, match="cca_dim"):
        RunConfig(method="cca", cca_dim=0)


def test_only_the_canonical_methods_read_it():
    assert CANONICAL_METHODS == ("cca", "kcca-linear", "kcca-quad", "kcca-rbf")
    for method in CANONICAL_METHODS:
        cfg = embedding_config(RunConfig(method=method, cca_dim=2))
        assert cfg.cca.feature_dim == cfg.kcca.feature_dim == 2
    ifs = embedding_config(RunConfig(method="ifs", cca_dim=2))
    assert ifs == embedding_config(RunConfig(method="ifs"))
    assert ifs.cca.feature_dim is None and ifs.kcca.feature_dim is None   # every direction


def test_the_command_line_option_reaches_the_run():
    p = argparse.ArgumentParser()
    add_run_args(p)
    assert run_config_from_args(p.parse_args(["--method", "cca"])).cca_dim is None
    cfg = run_config_from_args(p.parse_args(["--method", "kcca-quad", "--cca-dim", "3"]))
    assert cfg.canonical_directions == 3
    sweep = sweep_from_args(parse_args(["--experiment", "pull", "--methods", "cca", "ifs",
                                        "--cca-dim", "4"]))
    assert sweep.base.cca_dim == 4


def test_the_fit_keeps_that_many_directions():
    data = _two_views()
    every = learn_embedding(RunConfig(method="cca", proxies=("reach",)), data).embedding
    two = learn_embedding(RunConfig(method="cca", proxies=("reach",), cca_dim=2),
                          data).embedding
    assert every.feature_dim == 6 and two.feature_dim == 2
    x = data.source_states()[:5]
    np.testing.assert_allclose(two.f(x), every.f(x)[:, :2])   # the two most correlated


def test_the_run_record_and_the_fit_tag_tell_the_counts_apart_where_they_matter():
    cca, cca2 = RunConfig(method="cca"), RunConfig(method="cca", cca_dim=2)
    assert config_record(cca)["cca_dim"] is None and config_record(cca2)["cca_dim"] == 2
    assert config_record(cca) != config_record(cca2) and fit_tag(cca) != fit_tag(cca2)
    ifs, ifs2 = RunConfig(method="ifs"), RunConfig(method="ifs", cca_dim=2)
    assert config_record(ifs) == config_record(ifs2) and fit_tag(ifs) == fit_tag(ifs2)
