"""The services' cores in-process: the learner's store and fits, the target's version handling
and feature targets, the expected counts, and the wire conversions."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from common.bus import AliveEvent, wire
from common.embedding import TrajKey
from common.run.experiment import RunConfig, add_run_args, run_config_from_args
from common.run.fingerprint import RUN_CODE, code_fingerprint
from common.run.pipeline import all_feature_targets, learn_embedding, proxy_data
from common.trajopt.algorithm import ILQG
from services.embedding_learner.core import (
    LearnerCore,
    TrajectoryStore,
    expected_count,
    fit_tag,
    next_version,
)
from services.launcher import Monitor, run_config_argv
from services.messages import (
    embedding_from_message,
    placeholder_header,
    proxy_messages,
    reference_messages,
    trajectory_id,
    weights_message,
)
from services.target_agent.core import MAX_VERSION_AHEAD_MS, TargetCore, WeightsSlot
from services.target_agent.main import TargetCheckpoint

SRC = placeholder_header("t", "source-agent", "arm3")
TGT = placeholder_header("t", "target-agent", "arm4")
LEARNER = placeholder_header("t", "embedding-learner", "arm3-arm4")


def _proxy(robot: str, task: str, m: int, n: int, states: np.ndarray) -> wire.ProxyTrajectory:
    header = placeholder_header("t", "target-agent", robot)
    return wire.ProxyTrajectory(header, task, m, n, trajectory_id(robot, TrajKey(task, m, n)),
                                states)


def _all_proxies(skills) -> list[wire.ProxyTrajectory]:
    return proxy_messages(SRC, skills["source"]) + proxy_messages(TGT, skills["target"])


def test_expected_counts_follow_the_run() -> None:
    cfg = RunConfig(T=20, samples=2)
    assert expected_count(cfg, "arm3") == 3 * 4 * 2
    assert expected_count(replace(cfg, proxies=("reach",)), "arm4") == 4 * 2
    assert expected_count(RunConfig(experiment="pull", samples=3), "tendon3") == 4 * 3
    with pytest.raises(ValueError):
        expected_count(cfg, "tendon3")  # tendon3 cannot push


def test_trajectory_ids_are_unique_and_stable(tiny_skills) -> None:
    first = [m.trajectory_id for m in _all_proxies(tiny_skills)]
    assert len(set(first)) == len(first) == 48
    assert first == [m.trajectory_id for m in _all_proxies(tiny_skills)]
    assert "arm3/reach/c0/s1" in first
    tests = reference_messages(SRC, tiny_skills["test"])
    assert [(m.condition, m.sample) for m in tests][:2] == [(4, 0), (4, 1)]


def test_store_deduplicates_and_persists(tmp_path: Path) -> None:
    store = TrajectoryStore(tmp_path)
    msg = _proxy("arm4", "reach", 0, 0, np.ones((20, 8)))
    assert store.add(msg) is True
    assert store.add(msg) is False
    assert store.add(_proxy("arm4", "reach", 0, 1, np.ones((20, 8)))) is True
    again = TrajectoryStore(tmp_path)
    assert again.count() == 2 and again.count("arm4") == 2
    assert again.add(msg) is False
    assert again.add(_proxy("arm4", "reach", 0, 0, np.zeros((20, 8)))) is True  # replaced
    assert TrajectoryStore(tmp_path).count() == 2
    assert not list(tmp_path.glob("*.pkl")) and len(list(tmp_path.glob("*.msgpack"))) == 2


def test_store_skips_unreadable_and_refused_files(tmp_path: Path) -> None:
    store = TrajectoryStore(tmp_path)
    store.add(_proxy("arm4", "reach", 0, 0, np.ones((20, 8))))
    (tmp_path / "broken.msgpack").write_bytes(b"\x00garbage")

    def refuse(_msg: wire.ProxyTrajectory) -> None:
        raise ValueError("other run")

    assert TrajectoryStore(tmp_path).count() == 1
    assert TrajectoryStore(tmp_path, refuse).count() == 0


@pytest.mark.parametrize("change, reason", [
    (dict(states=np.ones((20, 7))), "states"),
    (dict(states=np.ones((19, 8))), "states"),
    (dict(condition=5), "condition"),
    (dict(sample=2), "sample"),
    (dict(trajectory_id="arm4/reach/c0/s9"), "trajectory id"),
    (dict(task="button"), "not a proxy"),
])
def test_learner_refuses_what_does_not_fit(tmp_path: Path, tiny_cfg: RunConfig, change: dict,
                                           reason: str) -> None:
    core = LearnerCore(tiny_cfg, tmp_path, LEARNER)
    good = _proxy("arm4", "reach", 0, 0, np.ones((20, 8)))
    assert core.receive(good)
    with pytest.raises(ValueError, match=reason):
        core.receive(replace(good, **change))
    assert core.store.count() == 1


def test_learner_fits_once_complete_and_restart_keeps_the_fit(tmp_path: Path, tiny_cfg,
                                                              tiny_skills) -> None:
    core = LearnerCore(tiny_cfg, tmp_path, LEARNER)
    msgs = _all_proxies(tiny_skills)
    for msg in msgs[:-1]:
        assert core.receive(msg)
    assert core.due() == []
    assert core.receive(msgs[-1]) and not core.receive(msgs[-1])
    assert core.due() == [("arm3", "arm4")]
    fit = core.fit(("arm3", "arm4"))
    assert core.due() == []
    restarted = LearnerCore(tiny_cfg, tmp_path, LEARNER)
    assert restarted.store.count() == 48 and restarted.due() == []
    assert restarted.latest[("arm3", "arm4")].weights.version == fit.weights.version
    # the same fit as in-process
    inproc = learn_embedding(tiny_cfg, proxy_data(tiny_cfg, tiny_skills["source"],
                                                  tiny_skills["target"])).embedding
    served = embedding_from_message(wire.decode(wire.encode(fit.weights)))
    x = np.random.default_rng(0).normal(size=(5, 8))
    np.testing.assert_array_equal(served.g(x), inproc.g(x))


@pytest.mark.parametrize("stale", [
    lambda info: {**info, "code": "0" * 16},                    # other run code
    lambda info: {**info, "versions": {**info["versions"], "torch": "0.0"}},
    lambda info: {"digest": info["digest"]},                    # stored before provenance
])
def test_restart_refits_what_other_code_made(tmp_path: Path, tiny_cfg, tiny_skills,
                                             stale) -> None:
    core = LearnerCore(tiny_cfg, tmp_path, LEARNER)
    for msg in _all_proxies(tiny_skills):
        core.receive(msg)
    fit = core.fit(("arm3", "arm4"))
    (info,) = (tmp_path / "fits" / fit_tag(tiny_cfg)).glob("*.json")
    stored = json.loads(info.read_text())
    assert stored["code"] == code_fingerprint(RUN_CODE)
    info.write_text(json.dumps(stale(stored)))
    restarted = LearnerCore(tiny_cfg, tmp_path, LEARNER)
    assert restarted.latest == {} and restarted.due() == [("arm3", "arm4")]
    again = restarted.fit(("arm3", "arm4"))
    assert again.weights.version > fit.weights.version
    assert LearnerCore(tiny_cfg, tmp_path, LEARNER).due() == []


def test_an_ensemble_crosses_the_wire(tiny_cfg, tiny_skills) -> None:
    cfg = replace(tiny_cfg, embedding_members=2)
    emb = learn_embedding(cfg, proxy_data(cfg, tiny_skills["source"],
                                          tiny_skills["target"])).embedding
    msg = wire.decode(wire.encode(weights_message(LEARNER, "arm3", "arm4", emb, 1)))
    served = embedding_from_message(msg)
    assert served.feature_dim == emb.feature_dim == 2 * learn_embedding(
        tiny_cfg, proxy_data(tiny_cfg, tiny_skills["source"], tiny_skills["target"])
    ).embedding.feature_dim
    x = np.random.default_rng(0).normal(size=(5, 8))
    np.testing.assert_array_equal(served.g(x), emb.g(x))
    assert fit_tag(cfg) != fit_tag(tiny_cfg)


def test_learner_keys_fits_by_target_robot(tmp_path: Path) -> None:
    cfg = RunConfig(T=20, samples=2, proxies=("reach",), embedding_epochs=2)
    core = LearnerCore(cfg, tmp_path, LEARNER)
    rng = np.random.default_rng(1)
    for robot, dim in (("arm3", 6), ("arm4", 8), ("tendon3", 6)):
        for m in range(4):
            for n in range(2):
                core.receive(_proxy(robot, "reach", m, n, rng.normal(size=(20, dim))))
    assert core.due() == [("arm3", "arm4"), ("arm3", "tendon3")]
    fits = [core.fit(p) for p in core.due()]
    assert [f.weights.target_robot for f in fits] == ["arm4", "tendon3"]
    assert fits[0].weights.version < fits[1].weights.version
    core.receive(_proxy("tendon3", "reach", 0, 0, rng.normal(size=(20, 6))))  # new data
    assert core.due() == [("arm3", "tendon3")]


def test_versions_only_grow() -> None:
    assert next_version(None, now_ms=10) == 10
    assert next_version(10, now_ms=10) == 11
    assert next_version(50, now_ms=10) == 51


def _weights(tiny_cfg, tiny_skills, version: int) -> wire.EmbeddingWeights:
    emb = learn_embedding(tiny_cfg, proxy_data(tiny_cfg, tiny_skills["source"],
                                               tiny_skills["target"])).embedding
    return wire.decode(wire.encode(weights_message(LEARNER, "arm3", "arm4", emb, version)))


def test_target_applies_only_newer_weights(tiny_cfg, tiny_skills) -> None:
    msg = _weights(tiny_cfg, tiny_skills, 5)
    slot = WeightsSlot("arm3", "arm4", 6, 8)
    assert slot.offer(msg) and slot.version == 5
    assert not slot.offer(msg)
    assert not slot.offer(replace(msg, version=3))
    assert slot.offer(replace(msg, version=7)) and slot.version == 7
    with pytest.raises(ValueError, match="expected arm3→arm4"):
        slot.offer(replace(msg, target_robot="tendon3", version=9))
    with pytest.raises(ValueError, match="agent states"):
        WeightsSlot("arm3", "arm4", 6, 5).offer(msg)
    with pytest.raises(ValueError, match="lack the parts"):
        slot.offer(replace(msg, g_params={}, version=9))
    assert slot.version == 7


def test_target_refuses_versions_far_ahead_of_its_clock(tiny_cfg, tiny_skills) -> None:
    """A forged version of 2**63-1 would shut out every genuine one: it is refused (and the
    service counts it), while a version a little ahead (another host's clock) is taken."""
    now_ms = 1_800_000_000_000
    msg = _weights(tiny_cfg, tiny_skills, now_ms)
    slot = WeightsSlot("arm3", "arm4", 6, 8, clock=lambda: now_ms / 1000)
    assert slot.offer(msg)
    for forged in (2**63 - 1, now_ms + MAX_VERSION_AHEAD_MS + 1):
        with pytest.raises(ValueError, match="ahead of this clock"):
            slot.offer(replace(msg, version=forged))
    assert slot.version == now_ms
    assert slot.offer(replace(msg, version=now_ms + MAX_VERSION_AHEAD_MS))


def test_target_feature_targets_match_inproc(tiny_cfg, tiny_skills) -> None:
    msg = _weights(tiny_cfg, tiny_skills, 1)
    core = TargetCore(tiny_cfg, "arm4")
    demos = reference_messages(SRC, tiny_skills["test"])
    for d in reversed(demos):
        assert not core.ready()
        assert core.add_demo(wire.decode(wire.encode(d)))
    assert not core.add_demo(demos[0])
    assert core.missing() == "weights"
    core.offer_weights(msg)
    assert core.ready()
    env = tiny_cfg.make_env("arm4", "button")
    core.costs(env, 0)
    emb = embedding_from_message(msg)
    expected = all_feature_targets(emb, tiny_skills["test"])
    got = core.demos.feature_targets(emb)
    for m, fbar in expected.items():
        np.testing.assert_array_equal(got[m], fbar)
    with pytest.raises(ValueError, match="expected arm3/button"):
        core.add_demo(replace(demos[0], task="pull"))


def test_target_checkpoint_keeps_the_embedding_used(tmp_path: Path, tiny_cfg, tiny_skills
                                                     ) -> None:
    """A target restarted after its last iteration computes no costs: the checkpoint gives it
    the weights it used (version and arrays); a lost embedding file loses only that."""
    msg = _weights(tiny_cfg, tiny_skills, 4)
    emb = embedding_from_message(msg)
    env = tiny_cfg.make_env("arm4", "button")
    opt = ILQG(env, env.test_conditions, tiny_cfg.ilqg(env))
    TargetCheckpoint(tmp_path, "r").save(opt, [], (4, emb))
    _, logs, (version, got) = TargetCheckpoint(tmp_path, "r").load(env, tiny_cfg.ilqg(env))
    assert logs == [] and version == 4
    mine, theirs = got.to_params(), emb.to_params()
    assert all(np.array_equal(mine[part][name], a)
               for part, arrays in theirs.items() for name, a in arrays.items())
    core = TargetCore(tiny_cfg, "arm4")
    for d in reference_messages(SRC, tiny_skills["test"]):
        core.add_demo(d)
    core.restore_used(version, got)
    core.offer_weights(msg)
    assert core.used_embedding is got and core.used_version == 4
    core.costs(env, 0)  # the same version held: its feature targets are made all the same
    assert core._fbars is not None
    TargetCheckpoint(tmp_path, "r").embedding.unlink()
    opt2, _, used = TargetCheckpoint(tmp_path, "r").load(env, tiny_cfg.ilqg(env))
    assert used == (-1, None) and opt2.iteration == opt.iteration
    TargetCheckpoint(tmp_path, "r").remove()
    assert list(tmp_path.iterdir()) == []


def test_run_config_argv_round_trips(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    add_run_args(parser)
    for band, late, decay, k, dim, keep in ((None, None, None, None, None, None),
                                            (0, 0.25, None, 1, 2, 1), (7, 0.25, 3, 4, 5, 8)):
        cfg = RunConfig(experiment="pull", alignment="dtw", proxies=("reach",), seed=3,
                        alpha=0.5, late_alpha=late, decay_from=decay, dtw_band=band,
                        embedding_members=k, cca_dim=dim, keep_solved_from=keep,
                        out=tmp_path / "o", cache=tmp_path / "c")
        assert run_config_from_args(parser.parse_args(run_config_argv(cfg))) == cfg


def test_monitor_says_how_many_processes_of_a_member_are_up():
    said: list[str] = []
    monitor = Monitor.__new__(Monitor)  # only its printing: no bus needed
    monitor.say = said.append
    for joined, instance, count in ((True, "a", 1), (True, "b", 2), (False, "a", 1),
                                    (False, "b", 0)):
        monitor._on_alive(AliveEvent("target-agent", "arm4", joined, instance, count))
    assert said == ["[up] target-agent arm4", "[up] target-agent arm4 (2 processes up)",
                    "[down] target-agent arm4 (1 process up)", "[down] target-agent arm4"]
