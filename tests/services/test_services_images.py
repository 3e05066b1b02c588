"""The services' cores in an image run (push-image, tiny frames): frames cross the wire with
the demos and are checked, the learner fits what in-process fits, the target's f̄ and env are
in-process's, and an image target keeps the weights version it started with."""

from __future__ import annotations

import argparse
import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from common.bus import wire
from common.embedding import ProxyData
from common.envs.observed import ObservedEnv
from common.run.embedding_cache import data_digest
from common.run.experiment import RunConfig
from common.run.images import flat
from common.run.pipeline import (
    all_feature_targets,
    learn_embedding,
    proxy_data,
    proxy_skills,
    source_test_skill,
)
from common.run.results import load_results
from common.run.views.animation import POLICIES_FILE
from common.trajopt.io import load_policies
from services.embedding_learner.core import LearnerCore, Published
from services.messages import (
    embedding_from_message,
    placeholder_header,
    proxy_messages,
    reference_messages,
)
from services.target_agent.core import TargetCore
from services.target_agent.main import TargetCheckpoint, finish_from_checkpoint
from tests.services.conftest import TINY
from tests.services.test_services_core import _weights

SIZE = 12
SRC = placeholder_header("t", "source-agent", "arm3")
TGT = placeholder_header("t", "target-agent", "arm4")
LEARNER = placeholder_header("t", "embedding-learner", "arm3-arm4")


@pytest.fixture(scope="module")
def image_cfg(tmp_path_factory: pytest.TempPathFactory) -> RunConfig:
    """push-image at toy size with 12×12 frames, its skills in its own cache."""
    root = tmp_path_factory.mktemp("image")
    return RunConfig(**TINY, experiment="push-image", image_size=SIZE, cache=root / "cache",
                     out=root / "out")


@pytest.fixture(scope="module")
def image_skills(image_cfg: RunConfig) -> dict:
    spec = image_cfg.spec
    return {"source": proxy_skills(image_cfg, spec.source_robot),
            "target": proxy_skills(image_cfg, spec.target_robot),
            "test": source_test_skill(image_cfg)}


@pytest.fixture(scope="module")
def image_fit(image_cfg: RunConfig, image_skills: dict,
              tmp_path_factory: pytest.TempPathFactory) -> tuple[LearnerCore, Published]:
    core = LearnerCore(image_cfg, tmp_path_factory.mktemp("learner"), LEARNER)
    size = image_cfg.frame_size
    for msg in (proxy_messages(SRC, image_skills["source"], size)
                + proxy_messages(TGT, image_skills["target"], size)):
        assert core.receive(wire.decode(wire.encode(msg)))
    assert core.due() == [("arm3", "arm4")]
    return core, core.fit(("arm3", "arm4"))


def _target(cfg: RunConfig, skills: dict, msg: wire.EmbeddingWeights) -> TargetCore:
    core = TargetCore(cfg, "arm4")
    for d in reference_messages(SRC, skills["test"], cfg.frame_size):
        assert core.add_demo(wire.decode(wire.encode(d)))
    assert core.offer_weights(msg) and core.ready()
    return core


def test_image_demos_carry_frames_and_are_checked(image_cfg, image_skills, tiny_cfg,
                                                  tiny_skills, tmp_path: Path) -> None:
    msgs = proxy_messages(SRC, image_skills["source"], image_cfg.frame_size)
    good = msgs[0]
    assert good.frames.dtype == np.uint8 and good.frames.shape == (20, SIZE, SIZE, 3)
    assert good.frames.any()
    tests = reference_messages(SRC, image_skills["test"], image_cfg.frame_size)
    assert all(t.frames.shape == (20, SIZE, SIZE, 3) for t in tests)
    core = LearnerCore(image_cfg, tmp_path / "image", LEARNER)
    with pytest.raises(ValueError, match="no frames in an image run"):
        core.receive(replace(good, frames=None))
    with pytest.raises(ValueError, match=r"frames \(20, 8, 12, 3\), expected"):
        core.receive(replace(good, frames=good.frames[:, :8]))
    target = TargetCore(image_cfg, "arm4")
    with pytest.raises(ValueError, match="no frames"):
        target.add_demo(replace(tests[0], frames=None))
    state = LearnerCore(tiny_cfg, tmp_path / "state", LEARNER)
    plain = proxy_messages(SRC, tiny_skills["source"])[0]
    assert plain.frames is None
    with pytest.raises(ValueError, match="in a state run"):
        state.receive(replace(plain, frames=np.zeros((20, 4, 4, 3), np.uint8)))
    assert core.store.count() == 0 and state.store.count() == 0


def test_image_learner_fits_on_the_inproc_data(image_cfg, image_skills, image_fit,
                                               tmp_path: Path) -> None:
    core, fit = image_fit
    expected = proxy_data(image_cfg, image_skills["source"], image_skills["target"])
    got = ProxyData(core.store.trajectories("arm3", True), core.store.trajectories("arm4", True),
                    "arm3", "arm4")
    assert data_digest(got) == data_digest(expected)
    inproc = learn_embedding(image_cfg, expected).embedding
    served = embedding_from_message(wire.decode(wire.encode(fit.weights)))
    x = flat(np.random.default_rng(0).integers(0, 256, (3, SIZE, SIZE, 3), dtype=np.uint8))
    np.testing.assert_array_equal(served.g(x), inproc.g(x))
    np.testing.assert_array_equal(served.f(x), inproc.f(x))
    # a duplicate matches states and frames; other frames replace it and change the digest
    msg = proxy_messages(TGT, image_skills["target"], image_cfg.frame_size)[0]
    before = core.store.digest(("arm3", "arm4"))
    assert not core.receive(msg)
    assert core.receive(replace(msg, frames=255 - msg.frames))
    assert core.store.digest(("arm3", "arm4")) != before
    assert core.receive(msg) and core.store.digest(("arm3", "arm4")) == before


def test_image_target_matches_inproc(image_cfg, image_skills, image_fit) -> None:
    _core, fit = image_fit
    core = _target(image_cfg, image_skills, fit.weights)
    emb = embedding_from_message(fit.weights)
    expected = all_feature_targets(emb, image_skills["test"], image_cfg.frame_size)
    got = core.demos.feature_targets(emb)
    assert sorted(got) == sorted(expected)
    for m, fbar in expected.items():
        np.testing.assert_array_equal(got[m], fbar)
    env = core.make_env()
    assert isinstance(env, ObservedEnv) and env.feature_dim == emb.feature_dim
    assert env.dX == env.env.dX + emb.feature_dim and env.size == (SIZE, SIZE)


def test_image_target_keeps_the_version_it_started_with(image_cfg, image_skills, image_fit,
                                                        tiny_cfg, tiny_skills, caplog,
                                                        tmp_path: Path) -> None:
    """A new net's feature points mean nothing to an optimiser made of the old one's: an
    image target applies weights only before it starts, and says once that it keeps them; a
    restarted one resumes on its checkpoint's version, even with a newer one held."""
    _core, fit = image_fit
    v1 = fit.weights
    v2 = replace(v1, version=v1.version + 1)
    core = _target(image_cfg, image_skills, v1)
    env = core.make_env()
    opt = core.start_optimizer(env)
    first = core.used_embedding
    assert core.used_version == v1.version and first is not None
    costs = core.costs(env, 0)
    assert core.offer_weights(v2) and core.weights.version == v2.version
    with caplog.at_level(logging.WARNING, logger="services.target_agent.core"):
        assert core.costs(env, 1) is costs and core.costs(env, 2) is costs
    assert core.used_version == v1.version and core.used_embedding is first
    assert sum("not applied" in r.getMessage() for r in caplog.records) == 1
    # restarted with v2 held: the checkpoint's v1, its env and its K of dX + k columns
    TargetCheckpoint(tmp_path, "r").save(opt, [], (v1.version, first))
    again = _target(image_cfg, image_skills, v2)
    again.restore_used(*TargetCheckpoint(tmp_path, "r").used())
    env2 = again.make_env()
    resumed, _logs, used = TargetCheckpoint(tmp_path, "r").load(env2, image_cfg.ilqg(env2))
    assert used[0] == v1.version and resumed.policies[env2.test_conditions[0]].K.shape[-1] \
        == env2.dX
    again.costs(env2, 0)
    assert again.used_version == v1.version
    np.testing.assert_array_equal(env2.x0(env2.test_conditions[0]),
                                  env.x0(env.test_conditions[0]))
    # a state run applies each new version
    w = _weights(tiny_cfg, tiny_skills, 5)
    state = TargetCore(tiny_cfg, "arm4")
    for d in reference_messages(SRC, tiny_skills["test"]):
        state.add_demo(d)
    state.offer_weights(w)
    plain = tiny_cfg.make_env("arm4", "button")
    assert not isinstance(state.make_env(), ObservedEnv)
    state.costs(plain, 0)
    state.offer_weights(replace(w, version=6))
    state.costs(plain, 1)
    assert state.used_version == 6


def test_image_target_finishes_from_its_checkpoint(image_cfg, image_skills, image_fit,
                                                   tmp_path: Path) -> None:
    """A target restarted after its last iteration writes the results from the checkpoint
    alone: its optimiser is rebuilt on the observed env of the checkpoint's embedding."""
    _core, fit = image_fit
    cfg = replace(image_cfg, out=tmp_path / "out")
    core = _target(cfg, image_skills, fit.weights)
    env = core.make_env()
    opt = core.start_optimizer(env)
    logs = [opt.iterate(core.costs(env, i)) for i in range(cfg.iterations)]
    TargetCheckpoint(cfg.out, "r").save(opt, logs, (core.used_version, core.used_embedding))
    ns = argparse.Namespace(run_id="r", started=None)
    assert finish_from_checkpoint(ns, cfg, "arm4", "")
    got = load_results(cfg.out / "results.json")
    assert got.success_rate == [lg.success_rate for lg in logs]
    assert not list(cfg.out.glob("target-checkpoint-*"))
    K = load_policies(cfg.out / POLICIES_FILE)[env.test_conditions[0]].K
    assert K.shape[-1] == env.dX
