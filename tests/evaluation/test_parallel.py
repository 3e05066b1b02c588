"""``--jobs``: the seeds dealt to worker processes give the same runs as one process, one
report, the parent's command in every run's record; a run that failed is collected as failed."""

import json
from pathlib import Path

import pytest

from common.evaluation import plan_runs
from common.evaluation.cli import main, parse_args, sweep_from_args
from common.evaluation.execute import ERROR_FILE, run_sweep
from common.evaluation.parallel import seed_groups

from .test_evaluation import TINY


def test_seeds_are_dealt_round_robin_into_non_empty_groups():
    assert seed_groups((0, 1, 2, 3, 4), 2) == [(0, 2, 4), (1, 3)]
    assert seed_groups((7,), 4) == [(7,)]
    with pytest.raises(ValueError, match="jobs"):
        seed_groups((0, 1), 0)


def _runs(out: Path) -> dict[str, dict]:
    return {str(p.parent.relative_to(out)): json.loads(p.read_text())
            for p in sorted(out.glob("runs/*/seed*/results.json"))}


@pytest.mark.slow
def test_two_workers_make_the_runs_one_process_makes(tmp_path, capsys):
    one = [*TINY, "--out", str(tmp_path / "one"), "--cache", str(tmp_path / "c1")]
    two = [*TINY, "--out", str(tmp_path / "two"), "--cache", str(tmp_path / "c2"), "--jobs", "2"]
    assert main(one) == 0 and main(two) == 0
    a, b = _runs(tmp_path / "one"), _runs(tmp_path / "two")
    assert sorted(a) == sorted(b) == ["runs/ifs-time/seed0", "runs/ifs-time/seed1",
                                      "runs/none/seed0", "runs/none/seed1"]
    for name in a:
        assert a[name]["success_rate"] == b[name]["success_rate"]
        assert a[name]["extra"]["cost"] == b[name]["extra"]["cost"], name
    record = json.loads((tmp_path / "two/runs/none/seed1/config.json").read_text())
    assert record["command"].endswith("--jobs 2")      # the parent's, not the worker's
    report = (tmp_path / "two" / "report.md").read_text()
    assert "--jobs 2" in report and "4 ran" in report
    out = capsys.readouterr().out
    assert "worker 1/2: seeds 0" in out and "worker 2/2: seeds 1" in out


def test_a_run_that_failed_is_collected_as_failed(tmp_path):
    sweep = sweep_from_args(parse_args([*TINY, "--out", str(tmp_path)]))
    runs = plan_runs(sweep)
    folder = Path(runs[0].cfg.out)
    folder.mkdir(parents=True)
    (folder / ERROR_FILE).write_text("Traceback ...")
    statuses = [o.status for o in run_sweep(runs, "cmd", say=lambda _m: None, execute=False)]
    assert statuses == ["failed", *["missing"] * (len(runs) - 1)]


@pytest.mark.slow
def test_a_worker_that_fails_fails_the_sweep_and_its_runs_are_missing(tmp_path, capfd):
    plugin = tmp_path / "fails_in_workers.py"
    plugin.write_text("import sys\n"
                      "if '--worker-of' in sys.argv:\n"
                      "    raise RuntimeError('this worker cannot start')\n")
    args = [*TINY, "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "c"),
            "--plugins", str(plugin), "--jobs", "2"]
    assert main(args) == 1
    out = capfd.readouterr()
    assert "worker 1 exited 1" in out.out and "worker 2 exited 1" in out.out
    assert "this worker cannot start" in out.err
    report = (tmp_path / "out" / "report.md").read_text()
    assert "0 ran, 0 reused, 0 failed, 4 missing" in report
