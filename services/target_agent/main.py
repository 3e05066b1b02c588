"""target-agent: learns the test skill with the live transfer cost from the newest weights.

    python -m services.target_agent --connect tcp/127.0.0.1:7447 --run-id run1 \\
        [--robot arm4] [--out DIR] [run options]

Learns (or loads) its proxy skills and streams their demos to the embedding learner; collects
the source's test demos (ifs/<run>/test/<source>/<task>) and the weights of its pair (a query of
ifs/<run>/latest/weights/<source>/<robot> at start, then ifs/<run>/weights/<source>/<robot>;
only newer versions are applied; an image run keeps the version it started with:
TargetCore._current). Once it holds its first weights and every test demo it runs the iLQG
iterations (on the test task's env, or in an image run its ObservedEnv: TargetCore.make_env),
publishing Progress on ifs/<run>/progress/<robot> after each, then writes results.json,
curve.png, the embedding it used last (embedding.npz, common.embedding.store), policies.npz,
episodes.gif and tracking.png (common.run.views.animation) into --out, sends Results on
ifs/<run>/results/<robot> and exits.
"""

from __future__ import annotations

import argparse
import json
import logging
import shlex
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from common.bus import wire
from common.embedding import Embedding
from common.embedding.store import EMBEDDING_FILE, load_embedding, save_embedding
from common.envs.env import Env
from common.envs.observed import ObservedEnv
from common.files import UNREADABLE
from common.run.experiment import RunConfig, parse_run_args, run_config_from_args
from common.run.images import observed_env
from common.run.pipeline import proxy_skills, run_results
from common.run.results import RunResults, save_results
from common.run.views.animation import save_final_outputs
from common.trajopt.algorithm import ILQG, ILQGConfig, IterationLog
from common.trajopt.io import resume, save_checkpoint
from services.messages import placeholder_header, proxy_messages
from services.runtime import Service, Streamer, configure_logging, run_service, service_parser
from services.target_agent.core import TargetCore

ROLE = "target-agent"
RESULTS_ACK_S = 3.0
ASK_AGAIN_S = 10.0
"""A target still waiting for its inputs after this long (and every as long again) queries
``latest/weights`` again and re-declares its liveliness token, so the learner puts its latest
weights and the source re-sends its test demos (issue 37: a put lost while the router was down
otherwise left the target waiting for ever)."""
log = logging.getLogger("services.target_agent")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The target's flags: Zenoh, the run's options, which robot it is."""
    parser = service_parser("python -m services.target_agent", __doc__)
    parser.add_argument("--robot", default=None,
                        help="the target robot (default: the experiment's target)")
    parser.add_argument("--started", type=float, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--command", default=None, help=argparse.SUPPRESS)
    return parse_run_args(parser, argv)


class TargetCheckpoint:
    """The optimiser (``common.trajopt.io`` npz, no pickle), the iteration logs and the weights
    version last used (JSON), and that version's embedding (``common.embedding.store`` npz) of
    one run's target, written after every iteration, each file replaced atomically; so a target
    restarted even after its last iteration still writes the embedding it used."""

    def __init__(self, out: Path, run_id: str) -> None:
        self.policies = Path(out) / f"target-checkpoint-{run_id}.npz"
        self.logs = Path(out) / f"target-checkpoint-{run_id}.json"
        self.embedding = Path(out) / f"target-checkpoint-{run_id}-embedding.npz"
        self._saved_version: int | None = None

    def save(self, opt: ILQG, logs: list[IterationLog],
             used: tuple[int, Embedding | None] = (-1, None), started: float | None = None
             ) -> None:
        """Write the optimiser and ``logs``, and ``used`` (version, embedding) when its
        version is not the one written last; ``started``: the run's first start (Unix time),
        so a resumed target's ``wall_s`` spans every process of the run."""
        self.policies.parent.mkdir(parents=True, exist_ok=True)
        version, emb = used
        if emb is not None and version != self._saved_version:
            tmp = self.embedding.with_suffix(".tmp.npz")
            save_embedding(emb, tmp)
            tmp.replace(self.embedding)
            self._saved_version = version
        tmp = self.policies.with_suffix(".tmp.npz")
        save_checkpoint(tmp, opt)
        tmp.replace(self.policies)
        tmp = self.logs.with_suffix(".tmp")
        tmp.write_text(json.dumps({"logs": [asdict(lg) for lg in logs],
                                   "weights_version": version if emb is not None else -1,
                                   "started": started}))
        tmp.replace(self.logs)

    def started(self) -> float | None:
        """The first start (Unix time) recorded by ``save``; None if none is readable."""
        try:
            value = json.loads(self.logs.read_text()).get("started")
        except (OSError, ValueError, AttributeError):
            return None
        return float(value) if isinstance(value, (int, float)) and value > 0 else None

    def remove(self) -> None:
        """Drop the checkpoint once the run's results are written."""
        for path in (self.policies, self.logs, self.embedding):
            path.unlink(missing_ok=True)

    def load(self, env: Env, config: ILQGConfig, fresh: Callable[[], ILQG] | None = None
             ) -> tuple[ILQG, list[IterationLog], tuple[int, Embedding | None]]:
        """The saved optimiser, logs and (version, embedding) used last, or a fresh optimiser
        (``fresh()``, default PD-initialised; iteration 0, said in the log) if there is no
        usable pair (missing, truncated, garbage, another format); (-1, None) for the
        embedding if it was none or is lost."""
        if fresh is None:
            def fresh() -> ILQG:
                return ILQG(env, env.test_conditions, config)
        try:
            raw = json.loads(self.logs.read_text())
            logs = [IterationLog(**{k: tuple(v) if isinstance(v, list) else v
                                    for k, v in entry.items()}) for entry in raw["logs"]]
            version = int(raw["weights_version"])
            opt = resume(env, config, self.policies)
        except UNREADABLE as e:
            if self.logs.exists() or self.policies.exists():
                log.warning("ignoring the unreadable checkpoint %s: starting over from "
                            "iteration 0 (%s)", self.policies, e)
            return fresh(), [], (-1, None)
        if opt.iteration != len(logs) or opt.conditions != tuple(env.test_conditions):
            log.warning("ignoring a checkpoint that does not match this run")
            return fresh(), [], (-1, None)
        return opt, logs, self._load_used(version)

    def used(self) -> tuple[int, Embedding | None]:
        """The (version, embedding) the checkpoint's last iteration used, read before the
        optimiser (an image run's environment is made of that embedding's g); (-1, None) if
        there is none or it is unreadable."""
        try:
            version = int(json.loads(self.logs.read_text())["weights_version"])
        except UNREADABLE:
            return -1, None
        return self._load_used(version)

    def _load_used(self, version: int) -> tuple[int, Embedding | None]:
        if version < 0:
            return -1, None
        try:
            emb = load_embedding(self.embedding)
        except (OSError, ValueError) as e:
            log.warning("the checkpoint's embedding is lost (%s): no %s at the end",
                        e, EMBEDDING_FILE)
            return -1, None
        self._saved_version = version
        return version, emb


class Target:
    """The service around a TargetCore: inputs arrive on worker threads, iLQG runs on main."""

    def __init__(self, service: Service, cfg: RunConfig, core: TargetCore) -> None:
        self.service, self.cfg, self.core = service, cfg, core
        self.changed = threading.Event()
        self.source = cfg.spec.source_robot

    def on_demo(self, msg: wire.TestTrajectory) -> None:
        """Keep and ack a test demo (duplicates are acked again), refuse one that misfits."""
        try:
            new = self.core.add_demo(msg)
        except ValueError as exc:
            self.service.refuse(f"test demo {msg.trajectory_id!r}", exc)
            return
        self.service.bus.acknowledge(msg, role=ROLE, robot=self.service.robot)
        if new:
            self.changed.set()

    def on_weights(self, msg: wire.EmbeddingWeights) -> None:
        """Apply newer weights (from the subscription or the start-up query)."""
        try:
            applied = self.core.offer_weights(msg)
        except ValueError as exc:
            self.service.refuse(f"weights v{msg.version}", exc)
            return
        if applied:
            log.info("weights v%d (%s) received", msg.version, msg.method)
            print(f"{ROLE} weights v{msg.version}", flush=True)
            self.changed.set()
        elif msg.version < self.core.weights.version:
            self.service.refuse(f"weights v{msg.version}", ValueError(
                f"older than v{self.core.weights.version}, held"))
        else:  # the held version again (put again on a join, or a query's answer)
            log.debug("weights v%d again: already held", msg.version)

    def _fetch_latest(self) -> None:
        keys = self.service.bus.keys
        msg = self.service.bus.query_latest(keys.latest_weights(self.source, self.service.robot),
                                            wire.EmbeddingWeights, timeout=2.0)
        if msg is not None:
            self.on_weights(msg)

    def start_inputs(self) -> None:
        """Subscribe to test demos and weights, and ask for the current weights."""
        keys, robot = self.service.bus.keys, self.service.robot
        self.service.subscribe(keys.test(self.source, self.cfg.spec.test_task),
                               wire.TestTrajectory, self.on_demo)
        self.service.subscribe(keys.weights(self.source, robot), wire.EmbeddingWeights,
                               self.on_weights)
        threading.Thread(target=self._fetch_latest, name="latest", daemon=True).start()

    def ask_again(self) -> None:
        """Query the latest weights again (if none held) and re-declare the liveliness token
        (if demos are missing): the learner and the source send a joining target its inputs."""
        log.info("still waiting for %s after %.0f s: asking again", self.core.missing(),
                 ASK_AGAIN_S)
        if self.core.weights.version < 0:
            threading.Thread(target=self._fetch_latest, name="latest", daemon=True).start()
        if not self.core.demos.complete():
            self.service.reannounce()

    def stream_proxies(self) -> None:
        """Learn (or load) the proxy skills and stream their demos to the learner."""
        robot = self.service.robot
        with self.service.interruptible():
            skills = proxy_skills(self.cfg, robot, log.info)
        header = placeholder_header(self.service.bus.keys.run_id, ROLE, robot)
        keys = self.service.bus.keys
        messages = proxy_messages(header, skills, self.cfg.frame_size)
        Streamer(self.service).offer("embedding-learner",
                                     [(keys.proxy(robot, m.task), m) for m in messages])

    def wait_ready(self) -> bool:
        """Wait for the first weights and every test demo, asking again every ASK_AGAIN_S;
        False if stopped first."""
        said = asked = time.monotonic()
        while not self.core.ready():
            if time.monotonic() - said > 10:
                log.info("waiting for %s", self.core.missing())
                said = time.monotonic()
            if time.monotonic() - asked > ASK_AGAIN_S:
                self.ask_again()
                asked = time.monotonic()
            if self.service.stop.is_set():
                return False
            self.changed.wait(0.5)
            self.changed.clear()
        return True

    def iterate(self, started: float) -> tuple[ILQG, list[IterationLog]]:
        """The target's iterations on the test task, Progress published after each; a
        checkpoint after each lets a restarted target of the same run go on where it was.
        Returns the optimiser (its final policies) and every iteration's log."""
        checkpoint = TargetCheckpoint(self.cfg.out, self.service.bus.keys.run_id)
        images = self.cfg.frame_size is not None
        if images:   # the environment's features are the checkpoint's net's (if any)
            self.core.restore_used(*checkpoint.used())
        env = self.core.make_env()

        def fresh() -> ILQG:
            if images:   # no usable checkpoint: start from the newest weights held
                self.core.restore_used(-1, None)
            return self.fresh(env)

        opt, logs, used = checkpoint.load(env, self.cfg.ilqg(env), fresh)
        if logs or not images:
            self.core.restore_used(*used)
        if logs:
            log.info("resumed from %s after iteration %d", checkpoint.policies, len(logs))
            # (a checkpoint of every iteration was finished before: finish_from_checkpoint)
            print(f"{ROLE} resumed at iteration {len(logs) + 1}", flush=True)
        for i in range(len(logs), self.cfg.iterations):
            with self.service.interruptible():
                logs.append(opt.iterate(self.core.costs(env, i)))
            checkpoint.save(opt, logs, (self.core.used_version, self.core.used_embedding),
                            started)
            self.publish_progress(logs[-1], env)
        return opt, logs

    def fresh(self, env: Env) -> ILQG:
        """The optimiser of the run's first iteration, as in-process (with the robot's proxy
        skills, learned or loaded, for a dynamics prior from them)."""
        proxies = (proxy_skills(self.cfg, self.service.robot, log.info)
                   if self.cfg.target_prior == "proxies" else None)
        return self.core.start_optimizer(env, proxies)

    def publish_progress(self, lg: IterationLog, env: Env) -> None:
        """One Progress message (best effort: for monitors) and one line on stdout."""
        msg = wire.Progress(self.service.header(), self.service.robot, env.task,
                            self.cfg.method, lg.iteration, lg.success_rate, lg.cost,
                            self.core.used_version, self.cfg.samples * len(env.test_conditions))
        self.service.bus.publish(self.service.bus.keys.progress(self.service.robot), msg)
        print(f"{ROLE} iteration {lg.iteration + 1}/{self.cfg.iterations}: success "
              f"{lg.success_rate:.2f}, cost {lg.cost:.3g}, weights v{self.core.used_version}",
              flush=True)

    def finish(self, opt: ILQG, logs: list[IterationLog], started: float, command: str
               ) -> None:
        """Write results.json and curve.png, then the final policies, episodes.gif
        (:mod:`common.run.views.animation`) and the embedding used last; send Results (re-sent a
        while until acked); drop the checkpoint last, so that a target killed before then and
        started again finishes from it instead of running again."""
        run_id = self.service.bus.keys.run_id
        results, path = write_outputs(self.cfg, self.service.robot, opt, logs,
                                      self.core.used_embedding, started, command)
        self.send_results(results)
        TargetCheckpoint(self.cfg.out, run_id).remove()
        print(f"{ROLE} done: wrote {path}", flush=True)

    def send_results(self, results: RunResults) -> None:
        """Send Results on the results key, re-sent for RESULTS_ACK_S until acked."""
        msg = wire.Results(self.service.header(), results.experiment, results.method,
                           results.alignment, results.seed, tuple(results.success_rate),
                           results.episodes_per_iteration, results.wall_s)
        sender = self.service.sender()
        sender.send(self.service.bus.keys.results(self.service.robot), msg)
        sender.wait_all_acked(RESULTS_ACK_S)


def write_outputs(cfg: RunConfig, robot: str, opt: ILQG,
                  logs: list[IterationLog], used: Embedding | None, started: float,
                  command: str) -> tuple[RunResults, Path]:
    """Write results.json, curve.png, the embedding used last, the final policies,
    episodes.gif and tracking.png; no bus needed (the caller drops the checkpoint once it is
    done). Returns the results and the path of results.json."""
    env = cfg.make_env(robot, cfg.spec.test_task)
    results = run_results(cfg, env, logs, time.time() - started, command, "distributed")
    path = save_results(results, cfg.out)
    written = []
    if used is not None:   # first: tracking.png reads it
        written.append(save_embedding(used, cfg.out / EMBEDDING_FILE))
    written += save_final_outputs(cfg, opt.policies, say=log.warning, robot=robot)
    for file in written:
        print(f"{ROLE} wrote {file}", flush=True)
    return results, path


def finish_from_checkpoint(ns: argparse.Namespace, cfg: RunConfig, robot: str,
                           command: str) -> bool:
    """If this run's checkpoint holds every iteration, write the results from it alone (no
    router, source or learner needed: issue 37) and return True; False otherwise."""
    checkpoint = TargetCheckpoint(cfg.out, ns.run_id)
    if not checkpoint.logs.exists():
        return False
    env: Env | ObservedEnv = cfg.make_env(robot, cfg.spec.test_task)
    if cfg.frame_size is not None and cfg.uses_embedding:   # K is [dU, dX + k]: the features'
        _version, emb = checkpoint.used()
        if emb is None:
            return False
        env = observed_env(env, emb, cfg.frame_size)
    opt, logs, (_version, used) = checkpoint.load(env, cfg.ilqg(env))
    if len(logs) < cfg.iterations:
        return False
    started = checkpoint.started() or ns.started or time.time()
    print(f"{ROLE} resumed after its last iteration ({len(logs)}): writing the results from "
          f"{checkpoint.policies}", flush=True)
    _results, path = write_outputs(cfg, robot, opt, logs, used, started, command)
    checkpoint.remove()
    print(f"{ROLE} done: wrote {path}", flush=True)
    return True


def main(argv: list[str] | None = None) -> int:
    """Run the target agent until its iterations are done (0) or it is stopped (0)."""
    ns = parse_args(argv)
    cfg = run_config_from_args(ns)
    robot = ns.robot or cfg.spec.target_robot
    args = sys.argv[1:] if argv is None else argv
    command = ns.command or shlex.join(["python", "-m", "services.target_agent", *args])
    configure_logging(ns.log_level, ROLE)
    if finish_from_checkpoint(ns, cfg, robot, command):
        return 0
    started = TargetCheckpoint(cfg.out, ns.run_id).started() or ns.started or time.time()

    def body(service: Service) -> int:
        target = Target(service, cfg, TargetCore(cfg, robot))
        if cfg.uses_embedding:
            target.start_inputs()
        service.announce()
        if cfg.uses_embedding:
            target.stream_proxies()
        if not target.wait_ready():
            return 0
        target.finish(*target.iterate(started), started, command)
        return 0

    return run_service(ROLE, robot, ns, body)
