"""Real faults, no human step: ``run_local.py`` restarts what is SIGKILLed (the source, the
router, the learner and the target, each at a stated point) and the run ends as the undisturbed
one does; a target restarted after its last iteration writes its results with nobody else up;
a service started before its router waits for it."""

from __future__ import annotations

import os
import signal
import time
from dataclasses import replace
from pathlib import Path

import pytest

from common.bus import Retry, ZenohSettings, open_session
from common.run.inproc import run_inproc
from common.run.pipeline import TargetCosts
from common.run.results import load_results
from services.launcher import run_config_argv
from services.target_agent.main import TargetCheckpoint
from tests.services.conftest import service_args
from tests.transport._procs import Child, loopback_endpoint

pytestmark = pytest.mark.slow
RUN_S = 180.0


class Launcher(Child):
    """``run_local.py`` as a child: its lines awaited by substring, its children's pids."""

    def wait_for(self, text: str, timeout: float = RUN_S) -> str:
        """The first line so far, or to come within ``timeout``, that holds ``text``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.output):
                if text in line:
                    return line
            if self.proc.poll() is not None and not any(text in ln for ln in self.output):
                raise AssertionError(f"run_local exited before {text!r}:\n{self.transcript()}")
            time.sleep(0.05)
        raise AssertionError(f"no {text!r} within {timeout} s:\n{self.transcript()}")

    def wait_count(self, text: str, n: int, timeout: float = RUN_S) -> None:
        """Wait until ``n`` lines so far hold ``text`` (a second restart, a second "up")."""
        deadline = time.monotonic() + timeout
        while sum(text in line for line in list(self.output)) < n:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"not {n} lines with {text!r}:\n{self.transcript()}")
            time.sleep(0.05)

    def pid_of(self, name: str) -> int:
        """The pid of ``name``'s latest process ("started/restarted <name> pid N" lines)."""
        lines = [ln for ln in self.output if f"started {name} pid " in ln]
        return int(lines[-1].split(" pid ")[1].split()[0])

    def kill_child(self, name: str) -> None:
        os.kill(self.pid_of(name), signal.SIGKILL)


def _log_text(folder: Path, pattern: str) -> str:
    return "".join(p.read_text(errors="replace") for p in sorted(folder.glob(pattern)))


def _wait_in_file(folder: Path, pattern: str, text: str, timeout: float = 90.0,
                  after: int = 0) -> None:
    """Wait until the files ``folder.glob(pattern)`` finds hold ``text`` past their first
    ``after`` characters (polling: another process's log, appended to across restarts)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in _log_text(folder, pattern)[after:]:
            return
        time.sleep(0.02)
    raise AssertionError(f"no {text!r} in {folder}/{pattern} within {timeout} s")


def test_run_local_heals_each_kill_and_ends_as_undisturbed(run_cfg) -> None:
    """Each of the four processes SIGKILLed twice, with no human step, under run_local's
    supervision: the source as soon as it is up and again once its restart is up; the router
    once the learner holds all 48 proxy demos (it fits and puts its weights while the router is
    down: issue 37's lost put) and again while the target is down; the learner while the target
    is down and again as soon as its restart is up; the target at its first iteration and again
    at the first iteration its restart makes. Kill points follow the processes' own logs (the
    tiny run's iterations take a few hundredths of a second, and run_local's progress lines lag
    them). The run ends as the undisturbed one does."""
    # enough iterations that the restart is still mid-run when its first one is seen: the tiny
    # run's iterations take a few hundredths of a second
    n = 40
    cfg = replace(run_cfg, iterations=n)
    logs = cfg.out / "logs"
    target_log, learner_log = "*/target-agent.log", "*/embedding-learner.log"
    with Launcher(["run_local.py", *run_config_argv(cfg)]) as run:
        def kill(name: str, times: int) -> None:
            run.kill_child(name)
            run.wait_count(f"restarted {name} pid", times)

        def next_line(pattern: str, text: str) -> int:
            """Wait for ``text`` in a log past what it holds now; the log's length before."""
            mark = len(_log_text(logs, pattern))
            _wait_in_file(logs, pattern, text, after=mark)
            return mark

        run.wait_for("[up] source-agent")
        kill("source-agent", 1)
        run.wait_count("[up] source-agent", 2)
        kill("source-agent", 2)
        _wait_in_file(logs, learner_log, "48 in all")
        kill("router", 1)
        _wait_in_file(logs, target_log, f"target-agent iteration 1/{n}")
        mark = len(_log_text(logs, target_log))
        run.kill_child("target-agent")
        kill("router", 2)
        kill("embedding-learner", 1)
        next_line(learner_log, "embedding-learner up")
        kill("embedding-learner", 2)
        run.wait_count("restarted target-agent pid", 1)
        _wait_in_file(logs, target_log, "target-agent resumed at iteration", after=mark)
        # the restart's first iteration: read from the "resumed" line on, not from now (its
        # iterations are fast enough to be written before a mark taken now)
        resumed = _log_text(logs, target_log).index("target-agent resumed at iteration", mark)
        _wait_in_file(logs, target_log, "target-agent iteration ", after=resumed)
        kill("target-agent", 2)
        run.wait_for("done:")
        assert run.wait(30) == 0, run.transcript()
        text = run.transcript()
    for name in ("source-agent", "router", "embedding-learner", "target-agent"):
        assert text.count(f"restarted {name} pid") == 2, text
        assert text.count(f"{name} exited with -9") == 2, text
    # each restart resumed from the checkpoint: the first mid-run; the second mid-run too, or
    # (on a fast machine the kill can land after the last iteration) from a complete checkpoint
    resumed = _log_text(logs, "*/target-agent.log")
    assert resumed.count("target-agent resumed at iteration") >= 1
    assert (resumed.count("target-agent resumed at iteration")
            + resumed.count("target-agent resumed after its last iteration")) == 2
    got = load_results(cfg.out / "results.json")
    assert len(got.success_rate) == n and len(got.extra["cost"]) == n
    [data] = list((cfg.out / "learner").iterdir())
    stored = sorted(p.name for p in (data / "proxy").glob("*.msgpack"))
    assert len(stored) == 48 == len(set(stored))  # each trajectory once
    ref_cfg = replace(cfg, out=cfg.out.parent / "inproc")
    ref = run_inproc(ref_cfg, say=lambda _m: None, command="")
    assert got.success_rate == ref.success_rate
    assert got.extra["cost"] == ref.extra["cost"]


def test_a_target_done_in_its_checkpoint_writes_results_alone(run_cfg) -> None:
    """Its checkpoint holds every iteration: it writes results.json with no router, source
    or learner up (before: it waited for test demos for ever)."""
    cfg = replace(run_cfg, iterations=1)
    run_id = "done-alone"
    env = cfg.make_env(cfg.spec.target_robot, cfg.spec.test_task)
    from common.trajopt.algorithm import ILQG

    opt = ILQG(env, env.test_conditions, cfg.ilqg(env))
    logs = [opt.iterate(TargetCosts(cfg, env)(None, None, 0))]
    started = time.time() - 100.0
    TargetCheckpoint(cfg.out, run_id).save(opt, logs, started=started)
    nobody = loopback_endpoint()  # no router listens there
    with Child(["-m", "services.target_agent", *service_args(cfg, nobody, run_id),
                "--open-retry-s", "0"]) as target:
        target.expect("target-agent resumed after its last iteration", 60)
        target.expect("target-agent done", 60)
        assert target.wait(30) == 0, target.transcript()
    got = load_results(cfg.out / "results.json")
    assert len(got.success_rate) == 1 and got.wall_s >= 100.0  # from the first start
    assert not list(cfg.out.glob("target-checkpoint-*"))


def test_a_session_opened_before_its_router_waits_for_it() -> None:
    """open_session retries (0.2 s doubling) until the router listens, logging each try."""
    endpoint = loopback_endpoint()
    settings = ZenohSettings(mode="client", connect=(endpoint,))
    with pytest.raises(RuntimeError, match="after 1 tries"):
        open_session(settings)
    with Child.module("services.router", "--listen", endpoint) as router:
        # the router is still importing: the first tries fail, a later one opens
        session = open_session(settings, Retry(total_s=30.0))
        try:
            assert router.expect("router up", 30)
        finally:
            session.close()
