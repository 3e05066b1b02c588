"""Draw curves.png: mean success per target iteration of some α schedules (run from the repo root:
``python docs/results/pull-alpha-tuning/plot_curves.py``)."""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common.evaluation.variants import load_settings  # noqa: E402

ROOT = Path(__file__).parent
CURVES = [
    ("ifs-time-base", "α 1, then 0.1 from it. 9 (old default)"),
    ("ifs-time-a3c", "α 3 constant"),
    ("ifs-time-a10", "α 10, then 1 from it. 9"),
    ("ifs-time-a10c", "α 10 constant"),
    ("ifs-time-a10l5d12", "α 10, then 5 from it. 13"),
    ("ifs-time-a10l5d12-reject", "α 10, then 5 from it. 13, rejecting (new default)"),
    ("shaped-time-base", "shaped cost (upper bound)"),
]


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for name, label in CURVES:
        runs = load_settings([ROOT])[name]   # the run folders, or the folder's runs.jsonl
        c = np.array([runs[s].success_rate for s in sorted(runs)])
        style = "--" if name.startswith("shaped") else "-"
        ax.plot(np.arange(1, c.shape[1] + 1), c.mean(0), marker="o", ms=3, ls=style, label=label)
    ax.set_xlabel("target iteration (20 episodes each)")
    ax.set_ylabel("success rate, mean of 5 tuning seeds")
    ax.set_title("pull, arm3 → tendon3, ifs (time pairing): α schedules on seeds 100–103, 105")
    ax.set_xticks(range(0, 21, 2))
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(ROOT / "curves.png", dpi=110)


if __name__ == "__main__":
    main()
