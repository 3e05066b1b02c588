"""embedding-learner: collects both robots' proxy trajectories, fits f and g, publishes them.

    python -m services.embedding_learner --connect tcp/127.0.0.1:7447 --run-id run1 \\
        [--method ifs] [--alignment time|dtw] [--data-dir DIR] [run options]

Subscribes to ifs/<run>/proxy/*/*, persists and acknowledges each trajectory; once it holds the
full set of a (source robot, target robot) pair it fits the run's method and publishes
EmbeddingWeights on ifs/<run>/weights/<source>/<target> and a Pairing on
ifs/<run>/pairing/<source>/<target>, and serves both on ifs/<run>/latest/... for late joiners.
New data refits. Runs until SIGINT or SIGTERM.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import threading
from pathlib import Path

from common.bus import AliveEvent, wire
from common.run.experiment import parse_run_args, run_config_from_args
from services.embedding_learner.core import LearnerCore, Pair, Published, expected_count
from services.messages import placeholder_header
from services.runtime import Service, run_service, service_parser

ROLE = "embedding-learner"
log = logging.getLogger("services.embedding_learner")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The learner's flags: Zenoh, the run's options, and where to persist what it receives."""
    parser = service_parser("python -m services.embedding_learner", __doc__)
    parser.add_argument("--data-dir", type=Path, default=None,
                        help="folder for received trajectories and fits "
                             "(default runs/learner/<run-id>)")
    return parse_run_args(parser, argv)


class Learner:
    """The service around a LearnerCore: receive on a worker thread, fit on the main one."""

    def __init__(self, service: Service, core: LearnerCore) -> None:
        self.service, self.core = service, core
        self.changed = threading.Event()
        self._served: set[Pair] = set()

    def on_proxy(self, msg: wire.ProxyTrajectory) -> None:
        """Persist, then ack (a duplicate is acked again: its sender missed the first ack)."""
        try:
            new = self.core.receive(msg)
        except ValueError as exc:
            self.service.refuse(f"proxy trajectory {msg.trajectory_id!r}", exc)
            return
        self.service.bus.acknowledge(msg, role=ROLE, robot=self.service.robot)
        if new:
            robot = msg.header.robot
            held, expected = self.core.store.count(robot), expected_count(self.core.cfg, robot)
            log.log(logging.INFO if held in (1, expected) else logging.DEBUG,
                    "stored %s: %s holds %d/%d, %d in all", msg.trajectory_id, robot, held,
                    expected, self.core.store.count())
            self.changed.set()

    def _stamped(self, msg: wire.Message) -> wire.Message:
        return dataclasses.replace(msg, header=self.service.header())

    def latest(self, pair: Pair, part: str) -> wire.Message | None:
        """The pair's current "weights" or "pairing", stamped now (for the queryables)."""
        fit = self.core.latest.get(pair)  # replaced whole by each fit: no lock needed
        return None if fit is None else self._stamped(getattr(fit, part))

    def publish(self, fit: Published) -> None:
        """Put the fit on the weights and pairing keys; serve it from then on."""
        keys, pair = self.service.bus.keys, fit.pair
        if pair not in self._served:
            self._served.add(pair)
            self.service.bus.serve_latest(keys.latest_weights(*pair),
                                          lambda: self.latest(pair, "weights"))
            self.service.bus.serve_latest(keys.latest_pairing(*pair),
                                          lambda: self.latest(pair, "pairing"))
        self.service.bus.publish(keys.weights(*pair), self._stamped(fit.weights))
        self.service.bus.publish(keys.pairing(*pair), self._stamped(fit.pairing))
        log.info("published weights %s→%s v%d (%s, pairing of %d pairs)", *pair,
                 fit.weights.version, fit.weights.method, len(fit.pairing.pairs))

    def republish(self, event: AliveEvent) -> None:
        """Put the latest fit of the joining target's pair again: a put made while the router
        was down (or the target away) is lost, and a target that missed it would otherwise
        wait for weights until the next fit (issue 37)."""
        if not event.joined or event.role != "target-agent":
            return
        for fit in list(self.core.latest.values()):
            if fit.pair[1] == event.robot:
                keys = self.service.bus.keys
                self.service.bus.publish(keys.weights(*fit.pair), self._stamped(fit.weights))
                self.service.bus.publish(keys.pairing(*fit.pair), self._stamped(fit.pairing))
                log.info("target %s joined: put weights %s→%s v%d again", event.robot,
                         *fit.pair, fit.weights.version)

    def run(self) -> int:
        """Re-publish reloaded fits, then receive and fit until stopped; put the latest fit
        again whenever a target joins."""
        for fit in list(self.core.latest.values()):
            log.info("reloaded fit %s→%s v%d", *fit.pair, fit.weights.version)
            self.publish(fit)
        self.service.on_peer(self.republish)
        self.service.subscribe(self.service.bus.keys.proxy("*", "*"), wire.ProxyTrajectory,
                               self.on_proxy)
        self.service.announce()
        while not self.service.stop.is_set():
            self.changed.clear()
            for pair in self.core.due():
                with self.service.interruptible():  # a long fit must not delay a stop
                    fit = self.core.fit(pair)
                self.publish(fit)
            self.changed.wait(0.5)
        return 0


def main(argv: list[str] | None = None) -> int:
    """Run the learner until SIGINT/SIGTERM."""
    ns = parse_args(argv)
    cfg = run_config_from_args(ns)
    robot = f"{cfg.spec.source_robot}-{cfg.spec.target_robot}"
    data_dir = ns.data_dir or Path("runs/learner") / ns.run_id

    def body(service: Service) -> int:
        core = LearnerCore(cfg, data_dir, placeholder_header(ns.run_id, ROLE, robot))
        log.info("data in %s: reloaded %d trajectories", data_dir, core.store.count())
        return Learner(service, core).run()

    return run_service(ROLE, robot, ns, body)
