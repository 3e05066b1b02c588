"""The evaluation on tiny sizes: the statistics on known inputs, the sweep's plan, and a tiny
sweep (2 methods × 2 seeds) through the command line: the report's files and columns, and a
second run that reuses every finished run."""

import csv
import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from common.evaluation import (
    CSV_COLUMNS,
    SweepConfig,
    area_under_curve,
    bootstrap_ci,
    finished_results,
    iterations_to,
    plan_runs,
    summarize,
)
from common.evaluation.cli import main
from common.evaluation.stats import paired_auc_difference
from common.run.experiment import EXPERIMENTS, METHODS
from common.run.results import RunResults

TINY = ["--experiment", "pull", "--methods", "ifs", "none", "--alignments", "time",
        "--seeds", "0", "1", "--iterations", "2", "--T", "20", "--samples", "2",
        "--skill-iterations", "1", "--embedding-epochs", "2"]


def test_bootstrap_interval_contains_the_mean_and_is_reproducible():
    x = np.random.default_rng(0).uniform(size=(5, 7))
    mean, lo, hi = bootstrap_ci(x)
    assert np.allclose(mean, x.mean(axis=0))
    assert np.all(lo <= mean) and np.all(mean <= hi) and np.all(lo < hi)
    again = bootstrap_ci(x)
    assert np.array_equal(lo, again[1]) and np.array_equal(hi, again[2])


def test_bootstrap_of_identical_seeds_has_no_width():
    mean, lo, hi = bootstrap_ci(np.full((4, 3), 0.25))
    assert np.allclose([mean, lo, hi], 0.25)


def test_iterations_to_level_and_area_on_a_known_curve():
    curve = [0.0, 0.3, 0.6, 0.95, 1.0]
    assert iterations_to(curve, 0.6) == 3
    assert iterations_to(curve, 0.9) == 4
    assert iterations_to([0.0, 0.5], 0.6) is None
    assert area_under_curve([0.0, 0.5, 1.0]) == pytest.approx(0.5)
    assert area_under_curve([1.0, 1.0]) == 1.0


def test_paired_auc_difference_removes_the_seeds_shared_variance():
    base = {0: [0.0, 0.2, 0.4], 1: [0.5, 0.7, 0.9], 2: [0.1, 0.1, 0.4]}
    def runs(shift):
        return [RunResults("pull", "ifs", "time", s, [v + shift for v in c], 20, 1.0)
                for s, c in base.items()]
    a, b = summarize("a", runs(0.0)), summarize("b", runs(0.1))
    assert b.auc.lo < a.auc.hi                     # unpaired, the intervals overlap
    d = paired_auc_difference(a, b)
    assert (d.mean, d.lo, d.hi) == pytest.approx((0.1, 0.1, 0.1))
    only_one = summarize("c", runs(0.0)[:1])
    assert paired_auc_difference(only_one, b).mean == pytest.approx(0.1)
    other_seed = RunResults("pull", "ifs", "time", 9, [0.0], 20, 1.0)
    assert paired_auc_difference(a, summarize("d", [other_seed])) is None


def test_plan_covers_every_method_alignment_and_proxy_once_per_seed():
    sweep = SweepConfig("button", METHODS, ("time", "dtw"), ablation=True, seeds=(0, 1))
    runs = plan_runs(sweep)
    names = list(dict.fromkeys(r.name for r in runs))
    embedding_methods = [m for m in METHODS if m not in ("none", "shaped")]
    assert len(names) == 2 * len(embedding_methods) + 2 + 3
    assert {"ifs-time", "ifs-dtw", "none", "shaped", "ifs-time-reach", "ifs-time-peg"} <= set(
        names)
    assert len(runs) == 2 * len(names)
    assert len({r.cfg.out for r in runs}) == len(runs)
    with pytest.raises(ValueError, match="single proxy"):
        SweepConfig("pull", ablation=True)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("evaluation")
    args = [*TINY, "--out", str(root / "report"), "--cache", str(root / "cache")]
    assert main(args) == 0
    return root / "report", args


@pytest.mark.slow
def test_report_has_its_files_and_columns(report):
    out, _ = report
    for name in ("report.md", "table.md", "table.csv", "figure_time.png", "strips.png"):
        assert (out / name).stat().st_size > 0, name
    for run in ("ifs-time", "none"):
        for seed in (0, 1):
            folder = out / "runs" / run / f"seed{seed}"
            for name in ("results.json", "config.json", "policies.npz"):
                assert (folder / name).is_file(), folder / name
            recorded = json.loads((folder / "config.json").read_text())
            assert recorded["machine"]["cpu"] and recorded["machine"]["cores"]
    with (out / "table.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == CSV_COLUMNS
    assert [r["name"] for r in rows] == ["ifs-time", "none"]
    assert all(r["n_seeds"] == "2" and r["iterations"] == "2" for r in rows)
    text = (out / "report.md").read_text()
    for needle in ("python -m common.evaluation", "mujoco", "torch", "numpy",
                   "eclipse-zenoh", "machine cores", "| ifs-time |", "- transfer weight: α = ",
                   f"- embedding members: {EXPERIMENTS['pull'].embedding_members}\n",
                   f"- velocity weight of the embedding's input: "
                   f"{EXPERIMENTS['pull'].velocity_weight:g}\n",
                   "- canonical directions of cca and kcca-*: all\n",
                   "## Per seed", "| curve | seed 0 | seed 1 |"):
        assert needle in text


def test_per_seed_table_reads_each_seed_at_the_bar_iteration():
    from common.evaluation.report import bar_iteration, per_seed_table

    def run(seed, curve):
        return RunResults("pull", "ifs", "time", seed, curve, 20, 1.0, "cmd")

    long = [0.0] * 14 + [0.75] + [1.0] * 5    # 20 iterations, 0.75 at the 15th (pull's bar)
    done = {"ifs-time": [run(3, long), run(1, [0.2, 0.4])], "none": [run(1, [0.0, 0.0])]}
    lines = per_seed_table(bar_iteration("pull", 20), done).splitlines()
    assert lines[0] == "| curve | seed 1 | seed 3 |"
    # seed 1's runs are shorter than the bar: their last iteration is read
    assert lines[2] == f"| ifs-time | 0.40 · 0.30 | 0.75 · {np.mean(long):.2f} |"
    assert lines[3] == "| none | 0.00 · 0.00 | — |"


def test_schedule_in_words_counts_iterations_from_one():
    from common.evaluation.report import describe_schedule
    from common.run.experiment import AlphaSchedule

    assert describe_schedule(AlphaSchedule(1.0)) == "α = 1 throughout"
    # at(12) is the 13th iteration, the first with the late weight
    assert describe_schedule(AlphaSchedule(10.0, 5.0, 12)) == "α = 10 for iterations 1–12, then 5"


@pytest.mark.slow
def test_a_second_run_reuses_finished_runs(report):
    out, args = report
    before = {p: p.stat().st_mtime_ns for p in out.glob("runs/*/seed*/results.json")}
    assert main(args) == 0
    assert "0 ran, 4 reused" in (out / "report.md").read_text()
    assert {p: p.stat().st_mtime_ns for p in before} == before


@pytest.mark.slow
def test_report_only_keeps_strips_whose_policies_are_gone(report, tmp_path):
    """A fresh clone has the runs but not their policies.npz: --report-only must not redraw
    the committed strips with rows missing."""
    out, args = report
    clone = tmp_path / "clone"
    shutil.copytree(out, clone)
    for policies in clone.glob("runs/*/seed*/policies.npz"):
        policies.unlink()
    strips = (clone / "strips.png").read_bytes()
    clone_args = [a if a != str(out) else str(clone) for a in args]
    assert main([*clone_args, "--report-only"]) == 0
    assert (clone / "strips.png").read_bytes() == strips
    assert "![strips](strips.png)" in (clone / "report.md").read_text()


@pytest.mark.slow
def test_a_changed_configuration_is_not_reused(report, monkeypatch):
    out, args = report
    from common.evaluation.cli import parse_args, sweep_from_args

    run = plan_runs(sweep_from_args(parse_args(args)))[0]
    assert finished_results(run.cfg) is not None
    assert finished_results(replace(run.cfg, iterations=3)) is None
    assert finished_results(replace(run.cfg, samples=3)) is None
    from common.evaluation import execute

    real = execute.package_versions
    monkeypatch.setattr(execute, "package_versions",
                        lambda packages: {**real(packages), "mujoco": "9.9.9"})
    assert finished_results(run.cfg) is None, "a run made under another MuJoCo was reused"


@pytest.mark.slow
def test_a_run_record_gives_back_its_configuration(report):
    out, args = report
    from common.evaluation.cli import parse_args, sweep_from_args
    from common.evaluation.execute import config_from_record, config_record

    for run in plan_runs(sweep_from_args(parse_args(args))):
        record = json.loads((Path(run.cfg.out) / "config.json").read_text())["config"]
        cfg = config_from_record(record, out=Path(run.cfg.out), cache=run.cfg.cache)
        # defaults come back resolved (proxies, members, ...): the same run, the same record
        assert config_record(cfg) == record
        assert (cfg.out, cfg.cache, cfg.seed) == (Path(run.cfg.out), run.cfg.cache, run.cfg.seed)


@pytest.mark.slow
def test_episodes_command_renders_a_sweep_runs_gif(report, tmp_path, capsys):
    from PIL import Image

    from common.evaluation.episodes import main as episodes
    from common.run.views.animation import BORDER, GIF_FILE, TILE
    from common.run.views.files import TRACKING_FILE

    out, args = report
    run = tmp_path / "ifs-time-seed0"
    shutil.copytree(out / "runs" / "ifs-time" / "seed0", run)
    cache = args[args.index("--cache") + 1]
    assert episodes([str(run), "--cache", cache]) == 0
    assert capsys.readouterr().out == f"wrote {run / GIF_FILE}, {run / TRACKING_FILE}\n"
    with Image.open(run / GIF_FILE) as gif:     # the sweep's cache: the source's row on top
        assert gif.size[1] > 3 * (TILE + 2 * BORDER)
    (run / "policies.npz").unlink()               # a committed folder: no policies, no GIF
    assert episodes([str(run)]) == 1
    assert "holds no policies.npz" in capsys.readouterr().err


@pytest.mark.slow
def test_episodes_command_names_a_missing_plugin_and_goes_on(report, tmp_path, capsys):
    from common.evaluation.episodes import main as episodes

    out, _ = report
    bad = tmp_path / "bad"
    shutil.copytree(out / "runs" / "ifs-time" / "seed0", bad)
    record = json.loads((bad / "config.json").read_text())
    record["config"]["plugins"] = ["no_such_plugin_file.py"]
    (bad / "config.json").write_text(json.dumps(record))
    good = tmp_path / "good"
    shutil.copytree(out / "runs" / "ifs-time" / "seed0", good)
    assert episodes([str(bad), str(good)]) == 1
    captured = capsys.readouterr()
    assert "no_such_plugin_file.py" in captured.err and f"wrote {good}" in captured.out


def test_every_shared_run_option_reaches_the_sweeps_runs(tmp_path):
    """The sweep's command line takes the run options of every shared group; each one given
    must reach the runs' configuration (a field left out of the base would be silently
    ignored: it once was, for a new option)."""
    from common.evaluation.cli import parse_args, sweep_from_args

    given = {"alpha": ("2.5", 2.5), "keep_solved_from": ("4", 4), "dtw_min_gain": ("0.2", 0.2),
             "embedding_holdout": ("0.1", 0.1), "velocity_weight": ("0.5", 0.5),
             "embedding_epochs": ("7", 7), "cca_dim": ("3", 3), "embedding_members": ("2", 2)}
    argv = ["--experiment", "button", "--out", str(tmp_path)]
    for name, (text, _) in given.items():
        argv += [f"--{name.replace('_', '-')}", text]
    base = sweep_from_args(parse_args(argv)).base
    for name, (_, value) in given.items():
        assert getattr(base, name) == value, name
