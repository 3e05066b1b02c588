"""Pairing errors and embedding checks of ``run.py``'s runs, per setting (run from the repo
root)::

    python docs/results/dtw-rate/summary.py docs/results/dtw-rate/button \\
        docs/results/dtw-rate/button-spread

For every ``ROOT/<setting>/seed<k>/results.json``: the mean over seeds of the time pairing's and
the run's pairing error against the true re-timing (steps), and of the embedding checks on
held-out proxy episodes (not re-timed, so time pairs are their true pairs): the paired/unpaired
feature distance ratio, the features' total variance, and the hand position read off f's
features (source) and through g (target), in cm.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from common.evaluation.variants import load_settings


def _row(name: str, runs: list[dict]) -> str:
    def mean(key: str, within: str | None = None) -> float:
        return float(np.mean([(r[within] if within else r)[key] for r in runs]))
    return (f"| {name} | {len(runs)} | {mean('time_pairing_error_steps'):.2f} | "
            f"{mean('alignment_error_steps'):.2f} | "
            f"{mean('alignment_ratio', 'embedding_quality'):.3f} | "
            f"{mean('feature_variance', 'embedding_quality'):.3f} | "
            f"{100 * mean('ee_rmse_source', 'embedding_quality'):.1f} | "
            f"{100 * mean('ee_rmse_target_through_g', 'embedding_quality'):.1f} |")


def summary_rows(root: Path) -> list[str]:
    """One Markdown row per setting folder of ``root``."""
    return [_row(f"{root.name}/{name}", [r.extra for _, r in sorted(runs.items())])
            for name, runs in load_settings([root]).items()]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("roots", type=Path, nargs="+")
    args = p.parse_args()
    print("| setting | seeds | time pairing's error (steps) | the run's pairing error (steps) | "
          "held-out paired/unpaired | feature variance | hand from f (cm) | hand through g (cm) "
          "|\n" + "|---" * 8 + "|")
    for root in args.roots:
        print("\n".join(summary_rows(root)))


if __name__ == "__main__":
    main()
