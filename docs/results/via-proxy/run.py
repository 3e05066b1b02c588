"""``run_local.py --inproc`` for pull with a second proxy task, ``reachvia`` (run from the repo
root)::

    python docs/results/via-proxy/run.py --experiment pull --seed 100 --iterations 20 \\
        --out runs/via/seed100 --cache runs/cache_via

``reachvia``: reach the target after passing a via point beside and beyond it (the first 40% of
the episode pull the end effector to the via point, the rest to the target; success: within
5 cm of the target at the end), the task anchor placed at reach's training placements pulled in
to radius ≤ 0.52 m so that the via point stays within the arms' 0.75 m. Its XML lies beside this
script (``reachvia.xml``). The script registers the task for arm3 and tendon3 and makes pull's
proxies reach and reachvia, in this process only; every option of ``run_local.py`` is taken as
is. The via point sits where pull's sits relative to its block, so this proxy is built to
resemble pull's approach: it asks whether proxy data with motions of that kind would fix the
learned space along pull's paths (``../pull-cond7-diagnosis/``), not what a fair proxy is. The
product has no such task.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import sys  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

from common.envs import register_task, tasks  # noqa: E402
from common.run import experiment  # noqa: E402
from common.run.scripts import run_patched  # noqa: E402

REACHVIA = tasks.TaskSpec(
    "reachvia", str(Path(__file__).resolve().parent / "reachvia.xml"), None, (), ("ee",),
    tasks._placements((-40, 0.46), (-10, 0.52), (20, 0.45), (45, 0.50),
                      (-25, 0.48), (5, 0.47), (35, 0.50), (-50, 0.46)),
    (tasks.PointTerm("ee", "via", 1.0, (0.0, 0.4)),
     tasks.PointTerm("ee", "target", 1.0, (0.4, 1.0))),
    None, tasks.PointSuccess("ee", "target", 0.05),
)


def register() -> None:
    """Add ``reachvia`` for arm3 and tendon3 and make it pull's second proxy."""
    register_task(REACHVIA, robots=("arm3", "tendon3"))
    pull = experiment.EXPERIMENTS["pull"]
    experiment.EXPERIMENTS["pull"] = replace(pull, proxies=("reach", "reachvia"))


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], lambda _options: register())


if __name__ == "__main__":
    sys.exit(main())
