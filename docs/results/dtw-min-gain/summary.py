"""What the re-pairing did in each run with ``--dtw-min-gain`` (run from the repo root)::

    python docs/results/dtw-min-gain/summary.py docs/results/dtw-min-gain/button \\
        docs/results/dtw-min-gain/button-spread

For every ``ROOT/<setting>/seed<k>/results.json`` (from the record ``run_local.py --inproc``
writes, ``extra.pairing``): the runs, how many kept the time pairs (no trajectory pair took
DTW's alignment, so no DTW round ran), the mean number of DTW rounds run and the mean
|source step − target step| of the final pairs; for ``../dtw-rate/run.py``'s re-timed runs also
the time pairing's and the run's mean error against the true re-timing (steps).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from common.evaluation.variants import load_settings


def _row(name: str, extras: list[dict]) -> str:
    rounds = np.array([e["pairing"]["version"] for e in extras])
    offset = np.mean([e["pairing"]["mean_step_offset"] for e in extras])
    errors = "— | —"
    if all("alignment_error_steps" in e for e in extras):
        errors = (f"{np.mean([e['time_pairing_error_steps'] for e in extras]):.2f} | "
                  f"{np.mean([e['alignment_error_steps'] for e in extras]):.2f}")
    return (f"| {name} | {len(extras)} | {int((rounds == 0).sum())} | {rounds.mean():.1f} | "
            f"{offset:.2f} | {errors} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("roots", type=Path, nargs="+")
    args = p.parse_args()
    print("| setting | runs | kept the time pairs | DTW rounds run | mean step offset | "
          "time pairing's error (steps) | the run's pairing error (steps) |\n" + "|---" * 7 + "|")
    for root in args.roots:
        for name, runs in load_settings([root]).items():
            print(_row(f"{root.name}/{name}", [r.extra for _, r in sorted(runs.items())]))


if __name__ == "__main__":
    main()
