"""Plugins: read from the command line before the options are checked, carried to every
process of a run, recorded beside a run, and the documented example runs end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from common.evaluation.execute import config_record
from common.run.experiment import RunConfig
from common.run.plugins import load_plugins, plugins_digest, plugins_in_argv
from services.launcher import run_config_argv
from tests.transport._procs import REPO_ROOT, Child

EXAMPLE = "docs/examples/late_reach.py"
METHOD_EXAMPLE = "docs/examples/pca_regression.py"
TINY = ["--T", "20", "--samples", "2", "--skill-iterations", "1", "--iterations", "1",
        "--embedding-epochs", "2"]


def test_the_plugins_are_read_off_a_command_line_wherever_they_are():
    assert plugins_in_argv(["--seed", "3", "--plugins", "a.py", "b", "--inproc"]) == ["a.py", "b"]
    assert plugins_in_argv(["--experiment", "x"]) == []


def test_a_missing_plugin_is_an_error_naming_it(tmp_path):
    with pytest.raises(ImportError, match="nowhere.py'. no such file$"):
        load_plugins([str(tmp_path / "nowhere.py")])
    with pytest.raises(ImportError, match=r"no such file \(relative to /"):   # says from where
        load_plugins(["plugins_here/nowhere.py"])
    with pytest.raises(ImportError, match="no_such_module_here"):
        load_plugins(["no_such_module_here"])


def test_a_run_records_its_plugins_and_their_code(tmp_path):
    plugin = tmp_path / "empty_plugin.py"
    plugin.write_text("VALUE = 1\n")
    plain = config_record(RunConfig())
    assert "plugins" not in plain and "plugins_code" not in plain  # as before plugins existed
    record = config_record(RunConfig(plugins=(str(plugin),)))
    assert record["plugins"] == [str(plugin)] and record["plugins_code"]
    digest = record["plugins_code"]
    plugin.write_text("VALUE = 2\n")
    edited = plugins_digest([str(plugin)])
    assert edited != digest                              # an edited plugin is another run
    plugin.write_text('"""A docstring changes nothing."""\nVALUE = 2  # nor a comment\n')
    assert plugins_digest([str(plugin)]) == edited


def test_the_launcher_passes_the_plugins_to_its_services():
    argv = run_config_argv(RunConfig(plugins=(EXAMPLE,), experiment="late_reach"))
    i = argv.index("--plugins")
    assert argv[i + 1] == EXAMPLE and "--experiment" in argv
    assert "--plugins" not in run_config_argv(RunConfig())


@pytest.mark.slow
def test_an_unknown_experiment_without_its_plugin_is_refused():
    with Child(["run_local.py", "--inproc", "--experiment", "late_reach"]) as child:
        assert child.wait(60) == 2
        assert "invalid choice: 'late_reach'" in child.transcript()


@pytest.mark.slow
def test_the_example_plugins_run_in_process_and_distributed_alike(tmp_path):
    # a task, an experiment and an embedding method of the examples', in every process
    outs = {}
    for mode in ("inproc", "distributed"):
        outs[mode] = tmp_path / mode
        argv = ["run_local.py", "--plugins", EXAMPLE, METHOD_EXAMPLE, "--experiment",
                "late_reach", "--method", "pca-regression", *TINY, "--out", str(outs[mode]),
                "--cache", str(tmp_path / "cache")]
        with Child(argv + (["--inproc"] if mode == "inproc" else [])) as child:
            assert child.wait(240) == 0, child.transcript()
    runs = {m: json.loads((out / "results.json").read_text()) for m, out in outs.items()}
    for run in runs.values():
        assert (run["experiment"], run["method"]) == ("late_reach", "pca-regression")
    assert runs["distributed"]["extra"]["mode"] == "distributed"
    assert runs["inproc"]["extra"]["cost"] == runs["distributed"]["extra"]["cost"]
    assert Path(REPO_ROOT / EXAMPLE).is_file()


def test_a_learner_refits_rather_than_serve_a_fit_made_by_other_plugin_code(tmp_path):
    from services.embedding_learner.core import fit_provenance

    plugin = tmp_path / "method_plugin.py"
    plugin.write_text("A = 1\n")
    assert "plugins" not in fit_provenance()       # stored fits of plain runs stay valid
    before = fit_provenance([str(plugin)])
    plugin.write_text("A = 2\n")
    after = fit_provenance([str(plugin)])
    assert before["code"] == after["code"] and before["plugins"] != after["plugins"]


@pytest.mark.slow
def test_ilqg_alone_learns_a_plugin_task(tmp_path):
    argv = ["-m", "common.run.learn_skill", "--plugins", EXAMPLE, "--robot", "arm4",
            "--task", "late_reach", "--cost", "sparse", "--iterations", "1", "--seeds", "0",
            "--T", "20", "--out", str(tmp_path)]
    with Child(argv) as child:
        assert child.wait(120) == 0, child.transcript()
    payload = json.loads((tmp_path / "results.json").read_text())
    assert len(payload["per_seed"]["0"]["logs"]) == 1


@pytest.mark.slow
def test_the_robot_example_registers_a_five_link_arm():
    code = ("from common.run.plugins import load_plugins; load_plugins(['docs/examples/arm5.py']); "
            "from common.envs import make_env; from common.run.experiment import RunConfig; "
            "env = make_env('arm5', 'peg', T=10); "
            "print('dims', env.dX, env.dU, RunConfig(experiment='arm5_button').spec.target_robot)")
    with Child(["-c", code]) as child:
        assert child.wait(60) == 0, child.transcript()
        assert "dims 10 5 arm5" in child.transcript()   # 5 angles + 5 velocities; 5 motors


@pytest.mark.slow
def test_help_lists_what_the_plugins_register():
    with Child(["run_local.py", "--plugins", "docs/examples/arm5.py", METHOD_EXAMPLE,
                "--help"]) as child:
        assert child.wait(60) == 0, child.transcript()
        text = child.transcript()
    assert "arm5_button" in text and "pca-regression" in text
