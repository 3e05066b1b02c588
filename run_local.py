"""Start a transfer run on this machine.

    python run_local.py [options]            # router + source, learner, target as processes
    python run_local.py --secure [DIR] [...] # the same over TLS, a user per role, router ACL
    python run_local.py --inproc [options]   # the whole experiment in one process
    python run_local.py --demo               # a scripted episode of every robot × task

Options are those of :class:`common.run.experiment.RunConfig` (see ``--help``).
"""

from __future__ import annotations

import argparse
import logging
import shlex
import sys
from pathlib import Path

from common.run.threads import limit_threads


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from common.run.checks import at_least, checked_type
    from common.run.experiment import add_run_args, parse_run_args

    parser = argparse.ArgumentParser(
        description="Transfer a skill between robots through a learned invariant feature space "
                    "(Gupta et al., ICLR 2017).")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--inproc", action="store_true",
                      help="run source, learner and target in this one process")
    mode.add_argument("--demo", action="store_true",
                      help="run a scripted episode of every robot × task and save image strips")
    supervise = parser.add_argument_group("supervision (distributed runs)")
    supervise.add_argument("--no-restart", action="store_true",
                           help="fail the run as soon as a child dies (default: restart it)")
    supervise.add_argument("--max-restarts", type=checked_type(int, at_least(0), "max_restarts"),
                           default=3, metavar="N",
                           help="restarts per child before the run fails (default 3; waits "
                                "0.5 s doubling to 8 s)")
    parser.add_argument("--secure", nargs="?", const="", default=None, metavar="DIR",
                        help="secured mode: TLS, a user and certificate per role and the "
                             "router's access control, with files made in DIR (default "
                             "<out>/secure/<run-id>), or the user's own if DIR holds them "
                             "(docs/services.md)")
    add_run_args(parser)
    ns = parse_run_args(parser, argv)
    if ns.secure is not None and (ns.inproc or ns.demo):
        parser.error("--secure is for the distributed run (no --inproc, no --demo)")
    return ns


def _say(msg: str) -> None:
    print(msg, flush=True)


def run_demos(out: Path) -> int:
    """A scripted episode of every robot × task, saved as PNG strips under ``out``."""
    from common.envs import PAIRS
    from common.envs.controllers import SCRIPTS
    from common.envs.demo import DemoArgs, run_demo

    for robot, task in PAIRS:
        if task not in SCRIPTS:   # a plugin's task: nobody scripted it
            print(f"{robot:8s} {task:7s} no scripted controller: skipped", flush=True)
            continue
        path, ok = run_demo(DemoArgs(robot, task, str(out)))
        print(f"{robot:8s} {task:7s} {'success' if ok else 'no success':10s} {path}", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    limit_threads()   # before numpy/torch load; the services inherit it
    ns = parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    if ns.demo:
        return run_demos(Path(ns.out) / "demo")
    from common.run.experiment import run_config_from_args
    from common.run.inproc import run_inproc
    from common.run.views.files import FEATURES_FILE, GIF_FILE, POLICIES_FILE, TRACKING_FILE

    cfg = run_config_from_args(ns)
    command = shlex.join(["python", "run_local.py", *(sys.argv[1:] if argv is None else argv)])
    if not ns.inproc:
        from services.launcher import run_distributed
        from services.supervisor import NO_RESTART, RestartPolicy

        policy = NO_RESTART if ns.no_restart else RestartPolicy(max_restarts=ns.max_restarts)
        secure = None if ns.secure is None else Path(ns.secure or cfg.out / "secure")
        return run_distributed(cfg, command, say=_say, restart=policy, secure=secure)
    from common.run.views.animation import final_outputs_hook

    run_inproc(cfg, say=_say, command=command, on_iteration=final_outputs_hook(cfg, say=_say))
    views = (POLICIES_FILE, GIF_FILE, TRACKING_FILE, FEATURES_FILE)
    _say("wrote " + ", ".join(str(cfg.out / f) for f in views if (cfg.out / f).is_file()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
