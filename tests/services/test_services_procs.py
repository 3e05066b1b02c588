"""The services as real processes over real Zenoh on loopback: a whole run through
run_local.py, Ctrl-C, a learner killed and restarted, a late target, garbage on every key."""

from __future__ import annotations

import contextlib
import os
import signal
import time
from dataclasses import replace
from pathlib import Path

import msgpack
import numpy as np
import pytest

from common.bus import Bus, ZenohSettings, wire
from common.embedding.store import EMBEDDING_FILE, load_embedding
from common.run.inproc import run_inproc
from common.run.results import load_results
from common.run.views.animation import GIF_FILE, POLICIES_FILE, final_outputs_hook
from common.run.views.files import TRACKING_FILE
from common.trajopt.io import load_policies
from services.embedding_learner.core import LearnerCore
from services.launcher import run_config_argv
from services.messages import placeholder_header
from tests.services.conftest import service_args
from tests.transport._procs import Child

pytestmark = pytest.mark.slow
START_S = 60.0  # a cold interpreter importing torch and MuJoCo on 2 busy cores
RUN_S = 120.0


class Service(Child):
    """A child whose log lines can be awaited by a substring anywhere in the line."""

    def expect_text(self, text: str, timeout: float = RUN_S) -> str:
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                line = self._lines.get(timeout=left)
            except Exception:
                break
            if line is None:
                raise AssertionError(f"child exited before {text!r}:\n{self.transcript()}")
            if text in line:
                return line
        raise AssertionError(f"no {text!r} within {timeout} s:\n{self.transcript()}")


def _service(module: str, cfg, router: str, run_id: str, *extra: str) -> Service:
    return Service(["-m", module, *service_args(cfg, router, run_id), *extra])


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_run_local_completes_like_inproc(run_cfg) -> None:
    with Service(["run_local.py", *run_config_argv(run_cfg)]) as child:
        child.expect("done:", timeout=RUN_S)
        assert child.wait(30) == 0, child.transcript()
        for role in ("source-agent", "embedding-learner", "target-agent"):
            assert f"[up] {role}" in child.transcript()
        assert "[progress] arm4/button ifs iteration 2/2" in child.transcript()
    got = load_results(run_cfg.out / "results.json")
    assert got.extra["mode"] == "distributed" and (run_cfg.out / "curve.png").is_file()
    assert (run_cfg.out / GIF_FILE).stat().st_size > 0
    assert (run_cfg.out / TRACKING_FILE).stat().st_size > 0
    ref_cfg = replace(run_cfg, out=run_cfg.out.parent / "inproc")
    ref = run_inproc(ref_cfg, say=lambda _m: None, command="",
                     on_iteration=final_outputs_hook(ref_cfg, gif=False))
    assert got.success_rate == ref.success_rate
    assert got.extra["cost"] == ref.extra["cost"]  # same seed, same weights: the same run
    mine, theirs = (load_policies(c.out / POLICIES_FILE) for c in (run_cfg, ref_cfg))
    assert sorted(mine) == sorted(theirs)
    assert all(np.array_equal(mine[m].K, theirs[m].K) for m in mine)
    f_g = [load_embedding(c.out / EMBEDDING_FILE).to_params() for c in (run_cfg, ref_cfg)]
    assert all(np.array_equal(f_g[0][part][name], a)
               for part, arrays in f_g[1].items() for name, a in arrays.items())


def test_run_local_push_image_completes_like_inproc(tiny_cfg, tmp_path: Path) -> None:
    """The image experiment distributed (frames with the demos, the target on the observed
    env) gives the in-process run's curve, costs and policies for the seed."""
    cfg = replace(tiny_cfg, experiment="push-image", image_size=12,
                  cache=tmp_path / "cache", out=tmp_path / "out")
    with Service(["run_local.py", *run_config_argv(cfg)]) as child:
        child.expect("done:", timeout=RUN_S)
        assert child.wait(30) == 0, child.transcript()
        assert "[progress] arm4/blockpush ifs iteration 2/2" in child.transcript()
    got = load_results(cfg.out / "results.json")
    assert got.extra["mode"] == "distributed"
    ref_cfg = replace(cfg, out=tmp_path / "inproc")
    ref = run_inproc(ref_cfg, say=lambda _m: None, command="",
                     on_iteration=final_outputs_hook(ref_cfg, gif=False))
    assert got.success_rate == ref.success_rate
    assert got.extra["cost"] == ref.extra["cost"]
    mine, theirs = (load_policies(c.out / POLICIES_FILE) for c in (cfg, ref_cfg))
    assert sorted(mine) == sorted(theirs)
    assert all(np.array_equal(mine[m].K, theirs[m].K) for m in mine)


def test_sigint_to_run_local_leaves_no_child(run_cfg) -> None:
    cfg = replace(run_cfg, iterations=500)
    with Service(["run_local.py", *run_config_argv(cfg)]) as child:
        pids = [int(child.expect(f"started {name} pid").split()[-1])
                for name in ("router", "source-agent", "embedding-learner", "target-agent")]
        child.expect("[progress]", timeout=RUN_S)
        child.signal(signal.SIGINT)
        assert child.wait(30) == 130, child.transcript()
    assert [p for p in pids if _alive(p)] == []


def test_learner_killed_and_restarted_then_a_late_target(run_cfg, router, run_id,
                                                         tmp_path: Path) -> None:
    data = ("--data-dir", str(tmp_path / "learner"))
    with contextlib.ExitStack() as stack:
        def start(module: str, *extra: str) -> Service:
            return stack.enter_context(_service(module, run_cfg, router, run_id, *extra))

        learner = start("services.embedding_learner", *data)
        learner.expect("embedding-learner up", START_S)
        source = start("services.source_agent")
        target = start("services.target_agent")
        learner.expect_text("holds 1/24")  # the target's proxies arrive
        # The source must have seen the learner before it can see it go: its liveliness
        # history once missed the token (CI, 2026-12-17), which the next query then finds.
        source.expect_text("peer joined embedding-learner")
        learner.kill()
        learner.wait()
        source.expect_text("peer left embedding-learner")
        learner = start("services.embedding_learner", *data)
        target.expect("target-agent done", RUN_S)
        assert target.wait() == 0
        assert LearnerCore(run_cfg, tmp_path / "learner", placeholder_header(
            run_id, "embedding-learner", "x")).store.count() == 48
        assert len(list((tmp_path / "learner" / "proxy").glob("*.msgpack"))) == 48
        version = target.transcript().split("target-agent weights v")[1].split()[0]

        late = start("services.target_agent")
        late.expect("target-agent up", START_S)
        t0 = time.monotonic()
        line = late.expect("target-agent weights v", 10)
        assert time.monotonic() - t0 < 2.0
        assert line.endswith(f"v{version}")
        for child in (late, learner, source):
            child.signal(signal.SIGTERM)
        for child in (late, learner, source):
            assert child.wait(20) == 0, child.transcript()


def _tampered(msg: wire.Message, **changes) -> bytes:
    obj = msgpack.unpackb(wire.encode(msg), raw=False)
    obj.update(changes)
    return msgpack.packb(obj, use_bin_type=True)


def _nan_states(msg: wire.Message) -> bytes:
    obj = msgpack.unpackb(wire.encode(msg), raw=False)
    obj["states"]["data"] = np.full(obj["states"]["shape"], np.nan).tobytes()
    return msgpack.packb(obj, use_bin_type=True)


def _bad_payloads(run_id: str) -> dict[str, list[bytes]]:
    """For each key the services listen on, payloads that must all be refused."""
    h = placeholder_header(run_id, "tool", "arm3")
    ack = wire.Ack(h, "proxy_trajectory", (0,), ())
    proxy = wire.ProxyTrajectory(h, "reach", 0, 0, "arm3/reach/c0/s0", np.zeros((20, 7)))
    test = wire.TestTrajectory(h, "button", 4, "arm3/button/c4/s0", np.zeros((20, 7)))
    weights = wire.EmbeddingWeights(h, "arm3", "arm4", "ifs", 2**62, {"x.W": np.ones((2, 2))},
                                    {"y.W": np.ones((2, 2))}, {"method": "ifs"}, 0)
    results = wire.Results(h, "button", "ifs", "time", 0, (0.0,), 1, 1.0)
    generic = [b"\xc1garbage", b"", wire.encode(ack)[:-3], _tampered(ack, schema_version=99),
               _tampered(ack, schema_version=1), wire.encode(replace(ack, header=replace(
                   h, run_id="another-run")))]
    return {
        "proxy/arm3/reach": generic + [wire.encode(proxy), _nan_states(proxy)],
        "proxy/arm4/reach": generic + [wire.encode(replace(proxy, trajectory_id="x"))],
        "test/arm3/button": generic + [wire.encode(test), _nan_states(test)],
        "weights/arm3/arm4": generic + [wire.encode(weights)],
        "results/arm4": generic + [wire.encode(ack)],
        "ack/source-agent/arm3": generic + [wire.encode(results)],
        "ack/target-agent/arm4": generic,
        "pairing/arm3/arm4": generic,
        "progress/arm4": generic,
    }


def test_garbage_on_every_key_leaves_every_service_running(run_cfg, router, run_id,
                                                           tmp_path: Path) -> None:
    with contextlib.ExitStack() as stack:
        def start(module: str, *extra: str) -> Service:
            child = stack.enter_context(_service(module, run_cfg, router, run_id, *extra))
            child.expect(f"{module.split('.')[1].replace('_', '-')} up", START_S)
            return child

        learner = start("services.embedding_learner", "--data-dir", str(tmp_path / "l"))
        source = start("services.source_agent")
        target = start("services.target_agent")
        with Bus.open(ZenohSettings(mode="client", connect=(router,)), run_id) as bus:
            for key, payloads in _bad_payloads(run_id).items():
                for raw in payloads:
                    bus.publish_bytes(f"{bus.keys.root}/{key}", raw)
        target.expect("target-agent done", RUN_S)
        assert target.wait() == 0
        assert learner.proc.poll() is None and source.proc.poll() is None
        for child in (learner, source, target):
            assert "rejected message" in child.transcript()
        assert "refused proxy trajectory" in learner.transcript()
        assert "refused test demo" in target.transcript()
        assert "refused weights" in target.transcript()
        assert len(list((tmp_path / "l" / "proxy").glob("*.msgpack"))) == 48
        for child in (learner, source):
            child.signal(signal.SIGTERM)
            assert child.wait(20) == 0


@pytest.mark.parametrize("image", [None, 12], ids=["state", "push-image"])
def test_target_killed_and_restarted_resumes(run_cfg, router, run_id, image) -> None:
    """A SIGKILLed target started again goes on from its last finished iteration; in
    push-image on its checkpoint's observed env (K of dX + k columns) and weights version."""
    cfg = replace(run_cfg, iterations=3)
    if image is not None:
        cfg = replace(cfg, experiment="push-image", image_size=image)
    with contextlib.ExitStack() as stack:
        def start(module: str, *extra: str) -> Service:
            return stack.enter_context(_service(module, cfg, router, run_id, *extra))

        learner = start("services.embedding_learner", "--data-dir", str(cfg.out / "learner"))
        source = start("services.source_agent")
        target = start("services.target_agent")
        line = target.expect_text("target-agent iteration 1/3", RUN_S)
        target.kill()
        target.wait()
        assert list(cfg.out.glob("target-checkpoint-*.npz"))
        again = start("services.target_agent")
        again.expect("target-agent resumed at iteration", RUN_S)
        last = again.expect_text("target-agent iteration 3/3", RUN_S)
        again.expect("target-agent done", RUN_S)
        assert again.wait() == 0
        assert "target-agent iteration 1/3" not in again.transcript()
        assert line.rsplit("weights ", 1)[1] == last.rsplit("weights ", 1)[1]
        assert len(load_results(cfg.out / "results.json").success_rate) == 3
        assert not list(cfg.out.glob("target-checkpoint-*"))
        for child in (learner, source):
            child.signal(signal.SIGTERM)
        for child in (learner, source):
            assert child.wait(20) == 0, child.transcript()


def test_a_second_target_of_the_same_robot_joins_while_the_first_runs(run_cfg, router,
                                                                      run_id) -> None:
    """Each process has its own liveliness token: the source sees the second arm4 target join
    while the first is still up, streams the test demos to it too, and it finishes."""
    long_cfg = replace(run_cfg, iterations=500)
    second_cfg = replace(run_cfg, out=run_cfg.out.parent / "second")
    with contextlib.ExitStack() as stack:
        def start(module: str, cfg=run_cfg, *extra: str) -> Service:
            return stack.enter_context(_service(module, cfg, router, run_id, *extra))

        learner = start("services.embedding_learner", run_cfg, "--data-dir",
                        str(run_cfg.out / "learner"))
        source = start("services.source_agent")
        first = start("services.target_agent", long_cfg)
        first.expect("target-agent iteration 1/500", RUN_S)
        second = start("services.target_agent", second_cfg)
        source.expect_text("peer joined target-agent/arm4 (2 up)", START_S)
        second.expect("target-agent done", RUN_S)
        assert second.wait() == 0, second.transcript()
        assert load_results(second_cfg.out / "results.json").success_rate
        assert first.proc.poll() is None  # still running its 500 iterations
        for child in (first, learner, source):
            child.signal(signal.SIGTERM)
        for child in (first, learner, source):
            assert child.wait(20) == 0, child.transcript()
