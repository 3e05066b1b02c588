"""``run_local.py --inproc`` with a target that keeps a condition it has solved (run from the
repo root)::

    python docs/results/button-keep-solved/run.py [--keep-from 8] --experiment button \\
        --seed 100 --iterations 15 --out runs/bkeep-runs/keep/seed100 --cache runs/bkeep

Every option of ``run_local.py`` is taken as is. The target's optimiser is :class:`KeepSolved`:
when every sample of a condition succeeded in one iteration and not every sample of the next
did, the update made from the next's samples is discarded, the condition samples the solved
policy again, and its step multiplier is halved; with ``--keep-from K``, only where the next's
samples are those of iteration K or later (1-based). Until a condition is solved and lost the
run is the product's, step for step. It replaces ``common.inproc.ILQG`` (the target's
optimiser only: the known skills are learned by ``run_ilqg``, untouched) in this process; the
product has no such option.
"""

from __future__ import annotations

from common.threads import limit_threads

limit_threads()

import sys  # noqa: E402
from collections.abc import Mapping, Sequence  # noqa: E402

from common import inproc  # noqa: E402
from common.costs import Cost  # noqa: E402
from common.scripts import run_patched  # noqa: E402
from common.trajectory import Trajectory  # noqa: E402
from common.trajopt.algorithm import ILQG, IterationLog  # noqa: E402
from common.trajopt.policy import LinearGaussianPolicy  # noqa: E402


class KeepSolved(ILQG):
    """iLQG that goes back to a condition's solved policy when its next policy loses it."""

    keep_from = 1  # the first iteration (1-based) whose lost condition is reverted

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.solved: dict[int, LinearGaussianPolicy] = {}

    def update(self, samples: Mapping[int, Sequence[Trajectory]], costs: Mapping[int, Cost],
               sample_s: float = 0.0) -> IterationLog:
        sampled = {m: self.states[m].policy for m in self.conditions}
        all_ok = {m: all(self.env.success(tr) for tr in samples[m]) for m in self.conditions}
        log = super().update(samples, costs, sample_s)
        for m in self.conditions:
            solved = self.solved.pop(m, None)
            if all_ok[m]:
                self.solved[m] = sampled[m]
            elif solved is not None and self.iteration >= self.keep_from:
                self._revert(m, solved)
        return log

    def _revert(self, m: int, solved: LinearGaussianPolicy) -> None:
        """Sample ``solved`` again next iteration, with half the step and no step adaptation
        (the last update's prediction was made for the discarded policy)."""
        s = self.states[m]
        s.policy, s.previous = solved, None
        s.step_mult = max(self.config.min_step_mult, 0.5 * s.step_mult)
        print(f"keep-solved: iteration {self.iteration}, condition {m} lost; its solved policy "
              "is sampled again", flush=True)


def _add_args(p) -> None:
    p.add_argument("--keep-from", type=int, default=1,
                   help="revert only losses seen in this iteration (1-based) or later "
                        "(default 1: every loss)")


def _patch(options) -> None:
    KeepSolved.keep_from = options.keep_from
    inproc.ILQG = KeepSolved


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch, _add_args)


if __name__ == "__main__":
    sys.exit(main())
