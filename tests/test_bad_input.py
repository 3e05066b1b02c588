"""Bad input is refused at the door, bad files are recovered: each bad option is argparse's
one-line ``error:`` naming it and exit 2 before any work (run_local.py, the services, the
sweep), a RunConfig made in code refuses the same values (ValueError), and every kind of
file read back that is truncated, garbage, pickled or of another version is reported by its
path and recovered (relearned, started over, skipped), never a traceback."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from common.bus import wire
from common.files import UnreadableFileError
from common.run.experiment import RunConfig
from common.run.skills import SKILL_FORMAT, SkillSpec, learn_skill
from common.trajopt.algorithm import ILQG
from common.trajopt.io import FORMAT_VERSION, load_policies
from services.embedding_learner.core import TrajectoryStore
from services.messages import placeholder_header
from services.target_agent.main import TargetCheckpoint

ROOT = Path(__file__).resolve().parent.parent
NOT_A_DIR = "/etc/hostname/sub"   # under a file: no folder can be made there, even by root

BAD_OPTIONS = [   # (the option, a bad value, the RunConfig field)
    ("--seed", "-1", "seed"), ("--iterations", "0", "iterations"),
    ("--skill-iterations", "0", "skill_iterations"), ("--samples", "1", "samples"),
    ("--T", "0", "T"), ("--T", "1", "T"), ("--alpha", "-3", "alpha"), ("--alpha", "0", "alpha"),
    ("--alpha", "nan", "alpha"), ("--alpha", "inf", "alpha"),
    ("--late-alpha", "-1", "late_alpha"), ("--decay-from", "-1", "decay_from"),
    ("--dtw-rounds", "-1", "dtw_rounds"), ("--dtw-band", "-1", "dtw_band"),
    ("--dtw-min-gain", "1", "dtw_min_gain"), ("--dtw-min-gain", "-0.1", "dtw_min_gain"),
    ("--embedding-holdout", "1", "embedding_holdout"),
    ("--embedding-holdout", "-0.5", "embedding_holdout"),
    ("--embedding-epochs", "0", "embedding_epochs"),
    ("--embedding-members", "0", "embedding_members"),
    ("--velocity-weight", "0", "velocity_weight"), ("--velocity-weight", "1.5", "velocity_weight"),
    ("--cca-dim", "0", "cca_dim"), ("--keep-solved-from", "0", "keep_solved_from"),
    ("--out", NOT_A_DIR, "out"), ("--cache", "/etc/hostname", "cache"),
]


def _refusal(parse, argv: list[str], capsys) -> str:
    """The one ``error:`` line with which ``parse(argv)`` exits 2."""
    with pytest.raises(SystemExit) as exit_:
        parse(argv)
    assert exit_.value.code == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert len(errors) == 1, errors
    return errors[0]


@pytest.mark.parametrize("flag, value, field", BAD_OPTIONS)
def test_a_bad_option_is_one_error_line_and_exit_2(flag, value, field, capsys) -> None:
    import run_local

    line = _refusal(run_local.parse_args, [flag, value], capsys)
    assert f"argument {flag}:" in line


@pytest.mark.parametrize("flag, value, field", BAD_OPTIONS)
def test_run_config_refuses_the_same_values(flag, value, field) -> None:
    text = {"nan": "nan", "inf": "inf"}.get(value, value)
    typed = {"out": Path, "cache": Path, "alpha": float, "late_alpha": float,
             "dtw_min_gain": float, "velocity_weight": float,
             "embedding_holdout": float}.get(field, int)(text)
    with pytest.raises(ValueError, match=field):
        RunConfig(**{field: typed})


def test_run_config_refuses_a_non_integer_count() -> None:
    with pytest.raises(ValueError, match="seed must be an integer"):
        RunConfig(seed=1.5)
    with pytest.raises(ValueError, match="iterations must be an integer"):
        RunConfig(iterations="3")
    with pytest.raises(ValueError, match="alpha must be a number"):
        RunConfig(alpha="1")


def test_good_values_pass(tmp_path: Path) -> None:
    cfg = RunConfig(seed=0, iterations=1, samples=2, T=2, alpha=0.1, late_alpha=0.0,
                    decay_from=0, dtw_rounds=0, dtw_band=0, dtw_min_gain=0.0,
                    velocity_weight=1.0, out=tmp_path / "new" / "deeper", cache=tmp_path)
    assert cfg.T == 2 and not (tmp_path / "new").exists()   # checked, nothing made


def test_options_that_together_make_no_run_are_refused_too(capsys) -> None:
    import run_local

    line = _refusal(run_local.parse_args, ["--experiment", "pull", "--proxies", "push"], capsys)
    assert "unknown proxy 'push'" in line


@pytest.mark.parametrize("argv, flag", [(["--seeds", "1", "-2"], "--seeds"),
                                        (["--jobs", "0"], "--jobs"),
                                        (["--out", NOT_A_DIR], "--out"),
                                        (["--T", "1"], "--T")])
def test_the_sweep_refuses_its_own_bad_options(argv, flag, capsys) -> None:
    from common.evaluation.cli import parse_args

    line = _refusal(parse_args, ["--experiment", "pull", *argv], capsys)
    assert f"argument {flag}:" in line


def test_a_service_refuses_the_run_options(capsys) -> None:
    from services.target_agent.main import parse_args

    assert "argument --alpha:" in _refusal(parse_args, ["--alpha", "-3"], capsys)


@pytest.mark.slow
@pytest.mark.parametrize("command", [
    [str(ROOT / "run_local.py"), "--seed", "-1"], [str(ROOT / "run_local.py"), "--out", NOT_A_DIR],
    ["-m", "common.evaluation", "--experiment", "pull", "--jobs", "0"],
    ["-m", "services.target_agent", "--iterations", "0"]])
def test_the_commands_exit_2_before_any_work(command, tmp_path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *command], cwd=tmp_path, env=env, text=True,
                          capture_output=True, timeout=60)
    print(f"{' '.join(command[-3:])}: exit {done.returncode} in {time.perf_counter() - t0:.2f} s")
    assert done.returncode == 2
    errors = [line for line in done.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and command[-2] in errors[0], done.stderr
    assert "Traceback" not in done.stderr and list(tmp_path.iterdir()) == []


# -- files read back ------------------------------------------------------------------------

def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _garbage(path: Path) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(512))


def _pickled(path: Path) -> None:
    np.savez(path, format=np.array([{"a": 1}], dtype=object))   # an object array: pickle


def _rewrite(path: Path, **changes) -> None:
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    np.savez(path, **{**arrays, **changes})


def _other_version(path: Path) -> None:
    if path.suffix == ".json":
        path.write_text(json.dumps({**json.loads(path.read_text()), "format": 99}))
    elif path.name == "demos.npz":
        _rewrite(path, format=np.array(SKILL_FORMAT + 1))
    else:
        _rewrite(path, format_version=np.array(FORMAT_VERSION + 1))


DAMAGE = {"truncated": _truncate, "garbage": _garbage, "pickled": _pickled,
          "other version": _other_version}
SPEC = SkillSpec("arm3", "reach", (0,), iterations=1, demos=2, T=10)


@pytest.mark.parametrize("damage", DAMAGE)
@pytest.mark.parametrize("name", ["demos.npz", "policies.npz", "skill.json"])
def test_a_bad_skill_cache_entry_is_said_and_relearned(tmp_path, name, damage) -> None:
    first = learn_skill(SPEC, tmp_path)
    bad = tmp_path / SPEC.entry_name() / name
    if name == "skill.json" and damage == "pickled":
        bad.write_text('{"format": 3, "success_curve": ')   # cut JSON
    else:
        DAMAGE[damage](bad)
    said: list[str] = []
    again = learn_skill(SPEC, tmp_path, progress=said.append)
    assert any("unreadable" in s and str(bad.parent) in s for s in said), said
    np.testing.assert_array_equal(again.X[0], first.X[0])      # the same skill, learned again
    assert sorted(p.name for p in tmp_path.iterdir()) == [SPEC.entry_name()]
    np.testing.assert_array_equal(learn_skill(SPEC, tmp_path).X[0], first.X[0])   # cached


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_bad_policies_file_is_one_error_naming_it(tmp_path, damage) -> None:
    learn_skill(SPEC, tmp_path)
    path = tmp_path / SPEC.entry_name() / "policies.npz"
    DAMAGE[damage](path)
    with pytest.raises(UnreadableFileError, match=str(path)):
        load_policies(path)


def _checkpoint(tmp_path: Path, iteration: int = 3):
    """A real target checkpoint (its optimiser at ``iteration``, no logs) in ``tmp_path``."""
    cfg = RunConfig(T=10)
    env = cfg.make_env("arm4", "button")
    opt = ILQG(env, env.test_conditions, cfg.ilqg(env))
    opt.iteration = iteration
    ck = TargetCheckpoint(tmp_path, "r")
    ck.save(opt, [])
    return ck, env, cfg.ilqg(env)


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_bad_target_checkpoint_starts_over_from_iteration_0(tmp_path, damage, caplog) -> None:
    ck, env, config = _checkpoint(tmp_path)
    DAMAGE[damage](ck.policies)
    with caplog.at_level(logging.WARNING, logger="services.target_agent"):
        opt, logs, used = ck.load(env, config)
    assert opt.iteration == 0 and logs == [] and used == (-1, None)
    assert "starting over from iteration 0" in caplog.text and str(ck.policies) in caplog.text


def test_bad_target_checkpoint_logs_start_over_too(tmp_path, caplog) -> None:
    ck, env, config = _checkpoint(tmp_path)
    ck.logs.write_text('{"logs": [[1, 2]], "weights_version": -1}')   # JSON of another shape
    with caplog.at_level(logging.WARNING, logger="services.target_agent"):
        assert ck.load(env, config)[0].iteration == 0
    assert str(ck.policies) in caplog.text


@pytest.mark.parametrize("damage", ["truncated", "garbage", "pickled"])
def test_a_bad_checkpoint_embedding_is_lost_not_the_run(tmp_path, damage, caplog) -> None:
    ck, env, config = _checkpoint(tmp_path, iteration=0)
    ck.logs.write_text(json.dumps({"logs": [], "weights_version": 5}))   # it used v5
    np.savez(ck.embedding, x=np.zeros(300))
    DAMAGE[damage](ck.embedding)
    with caplog.at_level(logging.WARNING, logger="services.target_agent"):
        opt, logs, used = ck.load(env, config)
    assert used == (-1, None) and logs == [] and opt.iteration == 0   # the optimiser is kept
    assert "embedding is lost" in caplog.text and str(ck.embedding) in caplog.text


def test_the_learner_skips_unreadable_stored_trajectories(tmp_path, caplog) -> None:
    store = TrajectoryStore(tmp_path)
    header = placeholder_header("t", "target-agent", "arm3")
    store.add(wire.ProxyTrajectory(header, "reach", 0, 0, "arm3-reach-0-0", np.zeros((4, 6))))
    good = next(tmp_path.glob("*.msgpack"))
    (tmp_path / "truncated.msgpack").write_bytes(good.read_bytes()[:40])
    _garbage(tmp_path / "garbage.msgpack")
    (tmp_path / "folder.msgpack").mkdir()                          # unreadable: OSError
    with caplog.at_level(logging.WARNING):
        assert TrajectoryStore(tmp_path).count() == 1
    for name in ("truncated", "garbage", "folder"):
        assert str(tmp_path / f"{name}.msgpack") in caplog.text


def test_the_learner_skips_stored_trajectories_of_another_schema_version(tmp_path,
                                                                         caplog) -> None:
    """A --data-dir kept by a build of schema 2 (before frames) is said and skipped by name,
    both versions named; a schema-3 trajectory with frames is kept with them and reloads."""
    import msgpack

    store = TrajectoryStore(tmp_path)
    header = placeholder_header("t", "target-agent", "arm3")
    frames = np.random.default_rng(0).integers(0, 256, (4, 8, 8, 3), dtype=np.uint8)
    store.add(wire.ProxyTrajectory(header, "reach", 0, 0, "arm3-reach-0-0", np.zeros((4, 6)),
                                   frames=frames))
    good = next(tmp_path.glob("*.msgpack"))
    old = msgpack.unpackb(good.read_bytes(), raw=False)
    old.pop("frames")
    old.update(schema_version=2, trajectory_id="arm3-reach-0-1")
    (tmp_path / "version2.msgpack").write_bytes(msgpack.packb(old, use_bin_type=True))
    with caplog.at_level(logging.WARNING):
        again = TrajectoryStore(tmp_path)
    assert again.count() == 1
    assert str(tmp_path / "version2.msgpack") in caplog.text
    assert "schema version 2 received, this build speaks version 3" in caplog.text
    assert wire.decode(good.read_bytes()).frames.tobytes() == frames.tobytes()   # as kept
