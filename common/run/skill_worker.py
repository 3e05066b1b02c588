"""Learn one robot's proxy skills into a run's skill cache, in a process of its own.

    python -m common.run.skill_worker ROBOT [run_local.py's options]

An in-process run starts it for the target robot while it learns the source's skills itself
(:func:`common.run.inproc.skills_aside`), so that a cold run uses both cores; a skill is the
same whichever process learns it (one BLAS thread each, as the services learn theirs).
"""

from __future__ import annotations

import argparse

from common.run.threads import limit_threads


def main(argv: list[str] | None = None) -> int:
    """Learn ``ROBOT``'s proxy skills of the run the options describe; 0 when done."""
    limit_threads()   # before numpy and torch load (they load below, with the run layer)
    from common.run.experiment import add_run_args, parse_run_args, run_config_from_args
    from common.run.pipeline import proxy_skills

    p = argparse.ArgumentParser(prog="python -m common.run.skill_worker",
                                description=__doc__.splitlines()[0])
    p.add_argument("robot", help="the robot whose proxy skills to learn")
    add_run_args(p)
    ns = parse_run_args(p, argv)
    proxy_skills(run_config_from_args(ns), ns.robot, say=lambda m: print(m, flush=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
