"""The report comparison: an identical rerun reproduces, a shifted one is caught, and the
command's exit status says which."""

import json
from pathlib import Path

import numpy as np
import pytest

from common.evaluation.compare import compare_reports, cpu_difference, main, recorded_cpu
from common.evaluation.environment import machine, machine_lines, parse_machine_lines
from common.run.results import RunResults, save_results

CURVES = {0: [0.0, 0.2, 0.5, 0.7, 0.9, 0.9, 1.0, 1.0, 0.95, 1.0],
          1: [0.0, 0.0, 0.3, 0.6, 0.8, 1.0, 0.9, 1.0, 1.0, 1.0],
          2: [0.0, 0.1, 0.4, 0.6, 0.85, 0.95, 1.0, 0.9, 1.0, 0.95]}


def _report(root: Path, shift: float = 0.0, seeds: tuple[int, ...] = (0, 1, 2)) -> Path:
    for s in seeds:
        curve = list(np.clip(np.array(CURVES[s]) - shift, 0.0, 1.0))
        save_results(RunResults("button", "ifs", "time", s, curve, 20, 1.0),
                     root / "runs" / "ifs-time" / f"seed{s}")
    return root


def test_an_identical_rerun_is_reproduced(tmp_path):
    ref, new = _report(tmp_path / "a"), _report(tmp_path / "b")
    [row] = compare_reports(ref, new)
    assert row.identical == 3 and row.max_diff == 0.0 and row.reproduced
    assert main([str(ref), str(new)]) == 0


def test_a_rerun_shifted_on_every_seed_is_caught(tmp_path):
    ref, new = _report(tmp_path / "a"), _report(tmp_path / "b", shift=0.3)
    [row] = compare_reports(ref, new)
    assert row.identical == 0 and abs(row.max_diff - 0.3) < 1e-9
    assert 5 in row.outside and 10 in row.outside and not row.reproduced
    assert main([str(ref), str(new)]) == 1


@pytest.mark.slow
def test_one_miss_against_a_reference_all_at_one_agrees_within_noise(tmp_path):
    """Every reference seed at 1.00 gives an interval of width 0; one rerun seed a little
    lower is noise, not a failure to reproduce. Every seed lower is not."""
    full = [0.0, 0.5, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    ref, one, every = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for s in range(5):
        save_results(RunResults("button", "ifs", "time", s, full, 20, 1.0),
                     ref / "runs" / "ifs-time" / f"seed{s}")
        miss = [*full[:9], 0.75] if s == 2 else full
        save_results(RunResults("button", "ifs", "time", s, miss, 20, 1.0),
                     one / "runs" / "ifs-time" / f"seed{s}")
        save_results(RunResults("button", "ifs", "time", s, [*full[:9], 0.9], 20, 1.0),
                     every / "runs" / "ifs-time" / f"seed{s}")
    [row] = compare_reports(ref, one)
    assert row.identical == 4 and row.reproduced
    [row] = compare_reports(ref, every)
    assert row.outside == (10, -1) and not row.reproduced


def test_only_common_seeds_count_and_disjoint_reports_say_so(tmp_path, capsys):
    ref, new = _report(tmp_path / "a"), _report(tmp_path / "b", seeds=(1,))
    [row] = compare_reports(ref, new)
    assert row.seeds == (1,) and row.identical == 1
    assert main([str(ref), str(tmp_path / "empty")]) == 2
    assert "share no curve" in capsys.readouterr().out


def _say_cpu(report: Path, cpu: str) -> None:
    lines = machine_lines({"cpu": cpu, "cores": "2"})
    (report / "report.md").write_text("# Evaluation\n\n- seeds: 0 1\n" + "\n".join(lines) + "\n")


def test_machine_lines_read_back_as_written():
    info = {"cpu": "AMD EPYC 9R14: 96-Core", "cores": "2", "os": "Linux-6.1"}
    assert parse_machine_lines("# Report\n- seeds: 0\n" + "\n".join(machine_lines(info))) == info
    here = parse_machine_lines("\n".join(machine_lines()))
    assert {"cpu", "cores", "memory", "os"} <= set(here) and here == machine()


def test_reports_from_different_cpus_are_named(tmp_path, capsys):
    ref, new = _report(tmp_path / "a"), _report(tmp_path / "b")
    _say_cpu(ref, "Intel Xeon")
    assert main([str(ref), str(new)]) == 0
    assert "different CPUs" not in capsys.readouterr().out  # the rerun names none
    _say_cpu(new, "Intel Xeon")
    main([str(ref), str(new)])
    assert "different CPUs" not in capsys.readouterr().out
    _say_cpu(new, "AMD EPYC")
    main([str(ref), str(new)])
    assert "different CPUs (cpu: Intel Xeon against AMD EPYC)" in capsys.readouterr().out


def test_cpus_differ_only_on_what_both_record():
    old = {"cpu": "AMD EPYC"}
    zen3 = {"cpu": "AMD EPYC", "cpu id": "family 25 model 1 stepping 1", "cpu simd": "avx2 fma"}
    zen4 = {"cpu": "AMD EPYC", "cpu id": "family 25 model 17 stepping 1",
            "cpu simd": "avx2 fma avx512f"}
    assert cpu_difference(old, zen3) is None and cpu_difference(zen3, {}) is None
    assert cpu_difference(zen3, dict(zen3)) is None
    assert cpu_difference(zen3, zen4) == ("cpu id: family 25 model 1 stepping 1 against family 25 "
                                          "model 17 stepping 1; cpu simd: avx2 fma against "
                                          "avx2 fma avx512f")


def test_a_run_config_names_the_cpu_when_no_report_does(tmp_path):
    new = _report(tmp_path / "b")
    (new / "runs" / "ifs-time" / "seed0" / "config.json").write_text(
        json.dumps({"config": {}, "command": "c", "machine": {"cpu": "AMD EPYC"}}))
    assert recorded_cpu(new) == {"cpu": "AMD EPYC"}
    assert recorded_cpu(tmp_path / "nothing") == {}
