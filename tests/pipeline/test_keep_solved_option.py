"""``--keep-solved-from``: parsed by every command, checked, handed to the target's optimiser
(not to the known skills'), recorded by a sweep only when on, and the run's results list the
conditions sent back."""

import argparse
from dataclasses import replace

import pytest

from common.envs import make_env
from common.evaluation.cli import parse_args, sweep_from_args
from common.evaluation.execute import config_record
from common.run.experiment import RunConfig, add_run_args, run_config_from_args
from common.run.inproc import run_inproc
from common.run.pipeline import run_results
from common.trajopt.defaults import config_for


def test_the_option_reaches_the_target_and_only_it():
    p = argparse.ArgumentParser()
    add_run_args(p)
    assert run_config_from_args(p.parse_args([])).keep_solved_from is None
    cfg = run_config_from_args(p.parse_args(["--experiment", "pull", "--keep-solved-from", "8"]))
    env = make_env("tendon3", "pull")
    assert cfg.ilqg(env).keep_solved_from == 8 and cfg.ilqg(env).reject_worse
    assert RunConfig(experiment="pull").ilqg(env).keep_solved_from is None
    assert config_for(env).keep_solved_from is None   # the known skills' optimiser
    sweep = sweep_from_args(parse_args(["--experiment", "pull", "--methods", "ifs",
                                        "--keep-solved-from", "8"]))
    assert sweep.base.keep_solved_from == 8


def test_an_iteration_before_the_first_is_refused():
    with pytest.raises(ValueError, match="keep_solved_from"):
        RunConfig(keep_solved_from=0)


def test_the_sweep_record_holds_it_only_when_on():
    off, on = RunConfig(experiment="pull"), RunConfig(experiment="pull", keep_solved_from=8)
    assert "keep_solved_from" not in config_record(off)
    assert config_record(on)["keep_solved_from"] == 8
    assert {k: v for k, v in config_record(on).items() if k != "keep_solved_from"} == \
        config_record(off)


def test_the_results_list_what_was_sent_back(tmp_path):
    cfg = RunConfig(experiment="pull", method="shaped", T=20, samples=2, iterations=2,
                    keep_solved_from=1, out=tmp_path)
    res = run_inproc(cfg, say=lambda _m: None, command="test")
    assert res.extra["kept_solved"] == []   # nothing solved in two iterations of 20 steps
    env = make_env("tendon3", "pull", T=20)
    log = replace(_a_log(cfg, env), iteration=4, kept_solved=(2, 5))
    assert run_results(cfg, env, [log], 0.0, "t", "inproc").extra["kept_solved"] == \
        [[5, 2], [5, 5]]
    off = replace(cfg, keep_solved_from=None)
    assert "kept_solved" not in run_results(off, env, [log], 0.0, "t", "inproc").extra


def _a_log(cfg: RunConfig, env):
    from common.trajopt import ILQG

    opt = ILQG(env, env.test_conditions, cfg.ilqg(env))
    return opt.iterate({m: env.cost("shaped", m) for m in env.test_conditions})


def test_a_sweeps_report_counts_the_reversions(tmp_path):
    from common.evaluation.cli import main

    args = ["--experiment", "pull", "--methods", "none", "--seeds", "0", "--iterations", "2",
            "--T", "20", "--samples", "2", "--keep-solved-from", "1", "--out", str(tmp_path),
            "--cache", str(tmp_path / "cache")]
    assert main(args) == 0
    report = (tmp_path / "report.md").read_text()
    assert "solved conditions kept from iteration 1 (`--keep-solved-from`): 0 reversions in " \
           "0 of 1 runs" in report


def test_the_reversion_count_adds_up_over_runs():
    from common.evaluation.report import _kept_solved_line
    from common.run.results import RunResults

    def run(kept):
        return RunResults("pull", "ifs", "time", 0, [0.0], 20, 1.0, extra={"kept_solved": kept})

    done = {"ifs-time": [run([[9, 7], [12, 7]]), run([])], "none": [run([[3, 1]])]}
    assert _kept_solved_line(8, done) == [
        "- solved conditions kept from iteration 8 (`--keep-solved-from`): 3 reversions in 2 "
        "of 3 runs (each run's `extra.kept_solved`)"]
    assert _kept_solved_line(None, done) == []
