"""results.json: the fields the sweeps rely on, and refusal of bad files."""

import json

import pytest

from common.run.results import RunResults, load_results, save_results


def _results(**kw):
    base = dict(experiment="button", method="ifs", alignment="time", seed=3,
                success_rate=[0.0, 0.25, 1.0], episodes_per_iteration=20, wall_s=12.5,
                command="python run_local.py --inproc")
    base.update(kw)
    return RunResults(**base)


def test_round_trip_and_fields(tmp_path):
    path = save_results(_results(), tmp_path)
    data = json.loads(path.read_text())
    for key in ("experiment", "method", "alignment", "seed", "success_rate",
                "episodes_per_iteration", "wall_s"):
        assert key in data
    assert load_results(path) == _results()
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_bad_values_and_versions(tmp_path):
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        _results(success_rate=[1.5])
    path = save_results(_results(), tmp_path)
    data = json.loads(path.read_text())
    data["version"] = 99
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="version 99"):
        load_results(path)
