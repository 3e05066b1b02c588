"""The result folders' experiment scripts record the command that makes their runs again."""

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from common.run import experiment, inproc, pipeline
from common.run.experiment import RunConfig
from common.run.results import load_results
from common.run.scripts import run_patched, run_script, script_command

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p for p in (ROOT / "docs/results").glob("*/run.py"))


def test_the_command_names_the_script_from_the_repo_root_and_quotes_its_arguments():
    got = script_command(ROOT / "docs/results/dtw-epochs/run.py", ["--seed", "3", "--out", "a b"])
    assert got == "python docs/results/dtw-epochs/run.py --seed 3 --out 'a b'"


def test_a_script_outside_the_repo_is_refused():
    with pytest.raises(ValueError):
        script_command("/tmp/elsewhere.py", [])


def test_run_script_hands_the_config_and_the_processs_command_to_the_product(monkeypatch):
    seen = {}

    def fake_run_inproc(cfg, say, command):
        seen.update(cfg=cfg, command=command)
        return "results"

    monkeypatch.setattr(inproc, "run_inproc", fake_run_inproc)
    monkeypatch.setattr(sys, "argv", ["run.py", "--seed", "2"])
    assert run_script("the config", ROOT / "docs/results/via-proxy/run.py") == "results"
    assert seen == {"cfg": "the config", "command": "python docs/results/via-proxy/run.py --seed 2"}


def test_run_patched_parses_the_run_options_then_patches_then_runs(monkeypatch):
    order = []

    def fake_run_inproc(cfg, say, command):
        order.append(("run", cfg.seed, cfg.experiment, command))

    monkeypatch.setattr(inproc, "run_inproc", fake_run_inproc)
    monkeypatch.setattr(sys, "argv", ["run.py", "--experiment", "pull", "--seed", "7",
                                      "--extra", "2"])
    script = ROOT / "docs/results/button-keep-solved/run.py"
    assert run_patched(script, "what", lambda ns: order.append(("patch", ns.extra)),
                       lambda p: p.add_argument("--extra", type=int)) == 0
    assert order == [("patch", 2), ("run", 7, "pull",
                                    "python docs/results/button-keep-solved/run.py "
                                    "--experiment pull --seed 7 --extra 2")]


def test_run_patched_checks_the_options_against_what_the_patch_registered(monkeypatch):
    seen = []
    monkeypatch.setattr(inproc, "run_inproc", lambda cfg, say, command: seen.append(cfg))
    monkeypatch.setattr(experiment, "EXPERIMENTS", dict(experiment.EXPERIMENTS))  # restored after
    monkeypatch.setattr(sys, "argv", ["run.py", "--experiment", "pull", "--proxies", "reachvia"])

    def register(_options):
        pull = experiment.EXPERIMENTS["pull"]
        experiment.EXPERIMENTS["pull"] = replace(pull, proxies=("reach", "reachvia"))

    assert run_patched(ROOT / "docs/results/via-proxy/run.py", "what", register) == 0
    assert [cfg.proxy_tasks for cfg in seen] == [("reachvia",)]


def test_change_embedding_config_changes_the_products_settings_and_keeps_the_rest(monkeypatch):
    monkeypatch.setattr(pipeline, "_EMBEDDING_CHANGES", [])  # restored after
    cfg = RunConfig(experiment="pull")
    before = pipeline.embedding_config(cfg)
    pipeline.change_embedding_config(lambda c: replace(c, ifs=replace(c.ifs, feature_dim=3)))
    after = pipeline.embedding_config(cfg)
    assert after.ifs.feature_dim == 3 != before.ifs.feature_dim
    assert after == replace(before, ifs=replace(before.ifs, feature_dim=3))
    assert after.members == before.members == 3     # pull's own settings still come through


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.parent.name)
def test_every_experiment_script_starts_and_explains_itself(script):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}   # this checkout's code, installed or not
    out = subprocess.run([sys.executable, str(script), "--help"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "--experiment" in out.stdout and "--seed" in out.stdout


# The scripts whose runs this code can make, with the options of their own a short run needs
# (those written against code since removed left docs/results; their READMEs name the commit).
RUNS_HERE = {
    "button-keep-solved": ["--experiment", "button", "--keep-from", "1"],
    "dtw-rate": ["--experiment", "button", "--alignment", "dtw", "--gamma", "1.5"],
    "early-weight": ["--experiment", "pull", "--early-weight", "3", "--early-fraction", "0.3"],
    "ifs-feature-dim": ["--experiment", "pull", "--feature-dim", "3"],
    "oracle-features": ["--experiment", "pull", "--oracle-samples", "200", "--oracle-steps", "20"],
    "positions-only": ["--experiment", "pull"],
    "via-proxy": ["--experiment", "pull"],
}
TINY = ["--T", "20", "--samples", "2", "--skill-iterations", "1", "--iterations", "1",
        "--embedding-epochs", "2"]


def test_every_script_is_runnable_here():
    assert {p.parent.name for p in SCRIPTS} == set(RUNS_HERE)


def _short_run(name: str, options: list[str], out: Path,
               tmp_path_factory) -> subprocess.CompletedProcess:
    cache = tmp_path_factory.getbasetemp() / "script-skills"    # shared: skills learned once
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    return subprocess.run([sys.executable, str(ROOT / "docs/results" / name / "run.py"),
                           *options, *TINY, "--out", str(out), "--cache", str(cache)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RUNS_HERE))
def test_each_runnable_script_makes_a_short_run(name, tmp_path_factory):
    """A script that only explains itself can still fail at its first run (two did, when the
    product began reading a fit's pairing): run each for one tiny iteration."""
    out = tmp_path_factory.mktemp(name)
    done = _short_run(name, RUNS_HERE[name], out, tmp_path_factory)
    assert done.returncode == 0, done.stderr[-3000:]
    results = load_results(out / "results.json")
    assert results.experiment == RUNS_HERE[name][1] and len(results.success_rate) == 1
    assert results.command.startswith(f"python docs/results/{name}/run.py ")
