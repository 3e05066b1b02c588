"""source-agent: the source robot's demos, streamed to whoever needs them.

    python -m services.source_agent --connect tcp/127.0.0.1:7447 --run-id run1 [run options]

Learns (or loads from --cache) its proxy skills and its test skill, then sends every proxy demo
as a ProxyTrajectory on ifs/<run>/proxy/<robot>/<task> to the embedding learner and every test
demo as a TestTrajectory on ifs/<run>/test/<robot>/<task> to the target, re-sending until acked
and again whenever a learner or target (re)joins. Runs until SIGINT or SIGTERM.
"""

from __future__ import annotations

import logging

from common.bus import wire
from common.run.experiment import parse_run_args, run_config_from_args
from services.messages import placeholder_header
from services.runtime import Service, Streamer, run_service, service_parser
from services.source_agent.core import learn_source

ROLE = "source-agent"
log = logging.getLogger("services.source_agent")


def main(argv: list[str] | None = None) -> int:
    """Run the source agent until SIGINT/SIGTERM."""
    ns = parse_run_args(service_parser("python -m services.source_agent", __doc__), argv)
    cfg = run_config_from_args(ns)
    robot = cfg.spec.source_robot

    def body(service: Service) -> int:
        keys = service.bus.keys
        streamer = Streamer(service)

        def on_results(msg: wire.Results) -> None:
            service.bus.acknowledge(msg, role=ROLE, robot=robot)
            log.info("target %s finished: success %s", msg.header.robot,
                     [round(s, 2) for s in msg.success_rate])

        service.subscribe(keys.results("*"), wire.Results, on_results)
        service.announce()
        with service.interruptible():
            demos = learn_source(cfg, placeholder_header(ns.run_id, ROLE, robot), log.info)
        streamer.offer("embedding-learner", [(keys.proxy(robot, m.task), m) for m in demos.proxies])
        streamer.offer("target-agent", [(keys.test(robot, m.task), m) for m in demos.tests])
        log.info("ready: %d proxy demos, %d test demos", len(demos.proxies), len(demos.tests))
        print(f"{ROLE} ready", flush=True)
        service.stop.wait()
        return 0

    return run_service(ROLE, robot, ns, body)
