"""runs.jsonl: a folder's runs as one table. Every committed table reads back and holds what a
run is; a table holds its run folders' files exactly; malformed rows are refused by name; the
readers of run folders read the table once the folders are gone."""

import json
from pathlib import Path

import pytest

from common.evaluation import table
from common.evaluation.compare import load_runs, recorded_cpu
from common.evaluation.execute import config_record, finished_results
from common.evaluation.variants import load_settings
from common.run.experiment import RunConfig
from common.run.results import RunResults, load_results, save_results

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted((ROOT / "docs/results").rglob(table.TABLE_FILE))
MACHINE = {"cpu": "Test CPU", "cpu id": "family 1 model 2", "cores": 2}


def test_docs_results_keeps_its_runs_as_tables_not_run_folders():
    assert len(COMMITTED) >= 40
    assert not list((ROOT / "docs/results").rglob(table.RESULTS_FILE))


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: p.parent.name)
def test_every_committed_table_reads_back_with_the_schema(path):
    rows = table.read_table(path)
    assert rows, f"{path} holds no runs"
    runs = [r["run"] for r in rows]
    assert len(set(runs)) == len(runs) and runs == sorted(runs)
    for r in rows:
        assert list(r)[:2] == ["table_version", "run"] and r["table_version"] == 1
        assert set(table.ROW_KEYS) <= set(r) <= {*table.ROW_KEYS, "config_command"}
        assert isinstance(r["experiment"], str) and isinstance(r["method"], str)
        assert r["alignment"] in ("time", "dtw")
        assert isinstance(r["seed"], int) and isinstance(r["episodes_per_iteration"], int)
        assert isinstance(r["wall_s"], int | float) and r["wall_s"] >= 0
        rates = r["success_rate"]
        assert rates and all(isinstance(s, int | float) and 0.0 <= s <= 1.0 for s in rates)
        assert r["results_version"] == 1 and isinstance(r["extra"], dict)
        assert isinstance(r["files"], dict)
        if r["config"] is not None:
            cfg = r["config"]
            assert len(rates) == cfg["iterations"], r["run"]
            assert (cfg["experiment"], cfg["method"], cfg["alignment"], cfg["seed"]) \
                == (r["experiment"], r["method"], r["alignment"], r["seed"]), r["run"]
            assert isinstance(cfg.get("code", ""), str)   # the first sweeps' records lack it
        else:
            assert r["machine"] is None


def _run_folder(folder: Path, method: str, seed: int, curve: list[float], *,
                config: bool = True, machine: bool = True, extra_file: bool = False) -> Path:
    """A run folder as a sweep writes it: results.json and curve.png, then config.json."""
    res = RunResults("button", method, "time", seed, curve, 20, 12.5 + seed, command="cmd",
                     extra={"cost": [1.0, 0.5], "nested": {"a": [1, 2]}})
    save_results(res, folder)
    if config:
        record = {"config": {"experiment": "button", "method": method, "alignment": "time",
                             "seed": seed, "iterations": len(curve), "code": "abc",
                             "versions": {"mujoco": "4.0.1"}},
                  "command": "cmd", **({"machine": MACHINE} if machine else {})}
        (folder / table.CONFIG_FILE).write_text(json.dumps(record, indent=2))
    if extra_file:
        (folder / "per_condition.json").write_text(json.dumps([{"0": 1.0, "1": 0.5}]))
    return folder


def _sweep(root: Path) -> Path:
    _run_folder(root / "runs/ifs-time/seed0", "ifs", 0, [0.0, 0.5, 1.0], extra_file=True)
    _run_folder(root / "runs/ifs-time/seed1", "ifs", 1, [0.1, 0.6, 0.9], machine=False)
    _run_folder(root / "runs/none/seed0", "none", 0, [0.0, 0.0, 0.05], config=False)
    return root


def _json_files(root: Path) -> dict[str, object]:
    return {p.relative_to(root).as_posix(): json.loads(p.read_text())
            for p in sorted(root.rglob("*.json"))}


def test_collect_write_read_gives_back_every_file_but_the_curves(tmp_path):
    root = _sweep(tmp_path / "sweep")
    source = _json_files(root)
    path = table.write_table(root, table.collect(root))
    rows = table.read_table(path)
    assert [r["run"] for r in rows] == ["runs/ifs-time/seed0", "runs/ifs-time/seed1",
                                        "runs/none/seed0"]
    rebuilt = {f"{r['run']}/{name}": content
               for r in rows for name, content in table.folder_files(r).items()}
    assert rebuilt == source
    assert rows[0]["files"] == {"per_condition.json": [{"0": 1.0, "1": 0.5}]}
    assert rows[1]["machine"] is None and rows[2]["config"] is None
    for r in rows:
        assert table.row_results(r) == load_results(root / r["run"] / table.RESULTS_FILE)
    assert len(path.read_text().splitlines()) == 3


def _good_row(tmp_path: Path) -> dict:
    folder = _run_folder(tmp_path / "one/runs/ifs-time/seed0", "ifs", 0, [0.0, 0.5, 1.0])
    return table.row_from_folder(folder, tmp_path / "one")


BAD = {
    "success above one": (lambda r: r.update(success_rate=[0.0, 1.5, 1.0]), "success_rate"),
    "success not a number": (lambda r: r.update(success_rate=[0.0, "x", 1.0]), "success_rate"),
    "fewer rates than iterations": (lambda r: r.update(success_rate=[0.0, 1.0]), "iterations"),
    "missing key": (lambda r: r.pop("wall_s"), "missing keys \\['wall_s'\\]"),
    "unknown key": (lambda r: r.update(curve_png="x"), "unknown keys"),
    "other version": (lambda r: r.update(table_version=2), "table_version 2"),
    "seed as text": (lambda r: r.update(seed="0"), "seed must be int"),
    "seed as bool": (lambda r: r.update(seed=True), "seed must be int"),
    "run leaving the folder": (lambda r: r.update(run="../elsewhere/seed0"), "relative path"),
    "absolute run": (lambda r: r.update(run="/tmp/seed0"), "relative path"),
    "config not an object": (lambda r: r.update(config=[1]), "config must be"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_a_malformed_row_is_refused_naming_file_line_and_key(tmp_path, name):
    row = _good_row(tmp_path)
    spoil, message = BAD[name]
    spoil(row)
    path = tmp_path / table.TABLE_FILE
    path.write_text(json.dumps(_good_row(tmp_path) | {"run": "a"}) + "\n" + json.dumps(row) + "\n")
    with pytest.raises(ValueError, match=message) as e:
        table.read_table(path)
    assert f"{path}:2" in str(e.value)
    with pytest.raises(ValueError, match=message):
        table.write_table(tmp_path / "out", [row])


def test_a_line_that_is_not_json_or_a_run_given_twice_is_refused(tmp_path):
    row = json.dumps(_good_row(tmp_path))
    path = tmp_path / table.TABLE_FILE
    path.write_text(row + "\n{not json\n")
    with pytest.raises(ValueError, match=":2: not JSON"):
        table.read_table(path)
    path.write_text(f"{row}\n{row}\n")
    with pytest.raises(ValueError, match="twice"):
        table.read_table(path)
    path.write_text("[1, 2]\n")
    with pytest.raises(ValueError, match="JSON object"):
        table.read_table(path)


def test_the_command_tables_a_sweep_removes_its_folders_and_redraws_the_curves(tmp_path, capsys):
    root = _sweep(tmp_path / "sweep")
    (root / "runs/ifs-time/seed0/policies.npz").write_bytes(b"kept")
    before = load_runs(root)
    assert table.main([str(root), "--remove-runs"]) == 0
    assert sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()) \
        == ["runs.jsonl", "runs/ifs-time/seed0/policies.npz"]
    assert load_runs(root) == before                      # compare reads the table now
    assert recorded_cpu(root) == {"cpu": "Test CPU", "cpu id": "family 1 model 2"}
    assert load_settings([root / "runs"]) == before      # and so does variants
    # a new run beside the table is added to it; the tabled runs stay
    _run_folder(root / "runs/cca-time/seed0", "cca", 0, [0.2, 0.4, 0.8])
    assert table.main([str(root)]) == 0
    assert len(table.read_table(root / table.TABLE_FILE)) == 4
    out = tmp_path / "curves"
    assert table.main([str(root), "--curves", str(out)]) == 0
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.png")) == [
        "runs/cca-time/seed0/curve.png", "runs/ifs-time/seed0/curve.png",
        "runs/ifs-time/seed1/curve.png", "runs/none/seed0/curve.png"]
    assert table.main([str(tmp_path / "nothing")]) == 2
    assert "no results.json" in capsys.readouterr().err


def test_a_study_table_holds_its_sub_folders_runs(tmp_path):
    study = tmp_path / "study"
    _sweep(study / "amd/pull")
    table.write_table(study, table.collect(study))
    table.remove_run_files(study, table.read_table(study / table.TABLE_FILE))
    assert [r["run"] for r in table.rows_under(study / "amd/pull")][0] == "runs/ifs-time/seed0"
    assert set(load_runs(study / "amd/pull")) == {"ifs-time", "none"}
    assert table.rows_under(tmp_path / "elsewhere") is None


def test_report_only_finds_a_tabled_run_of_the_same_configuration(tmp_path):
    cfg = RunConfig(experiment="button", method="ifs", seed=3, iterations=3,
                    out=tmp_path / "r/runs/ifs-time/seed3")
    save_results(RunResults("button", "ifs", "time", 3, [0.0, 0.5, 1.0], 20, 1.0), cfg.out)
    (cfg.out / table.CONFIG_FILE).write_text(json.dumps({"config": config_record(cfg),
                                                          "command": ""}))
    assert table.main([str(tmp_path / "r"), "--remove-runs"]) == 0
    assert not cfg.out.exists()
    assert finished_results(cfg).success_rate == [0.0, 0.5, 1.0]
    other = RunConfig(experiment="button", method="ifs", seed=3, iterations=4, out=cfg.out)
    assert finished_results(other) is None
