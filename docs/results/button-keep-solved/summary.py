"""Button as it is against ``keep``, paired by seed (run from the repo root)::

    python docs/results/button-keep-solved/summary.py \\
        --baseline docs/results/button-keep-solved/default.json \\
        --keep docs/results/button-keep-solved/tuning-keep

Each side is a ``variants.py``-style JSON (``success_rate`` by seed) or a folder of
``seed<k>/results.json``. Prints, over the seeds both hold, the mean success at iterations 7,
10 and 15, the late mean (iterations 10–15, where the rule of ``rule.md`` reads) and AUC, and
the paired differences with 95% bootstrap intervals, then the seeds whose curves differ.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from common.evaluation.stats import bootstrap_ci
from common.evaluation.table import runs_matching
from common.run.results import load_results


def curves(path: Path) -> dict[int, list[float]]:
    """Success curves by seed of a JSON file or a folder of seed runs."""
    if path.is_dir():
        return {int(p.parent.name.removeprefix("seed")): load_results(p).success_rate
                for p in sorted(path.glob("seed*/results.json"))}
    if not path.suffix:   # a folder of runs committed as the study's runs.jsonl
        return {r.seed: r.success_rate for _, r in runs_matching(path, depth=1) or []}
    return {int(k): v for k, v in json.loads(path.read_text())["success_rate"].items()}


FIGURES = {"@7": lambda c: c[:, 6], "@10": lambda c: c[:, 9], "@15": lambda c: c[:, 14],
           "late 10-15": lambda c: c[:, 9:15].mean(axis=1), "AUC": lambda c: c.mean(axis=1)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--baseline", type=Path, required=True)
    p.add_argument("--keep", type=Path, required=True)
    a = p.parse_args()
    base, keep = curves(a.baseline), curves(a.keep)
    seeds = sorted(set(base) & set(keep))
    b = np.array([base[s] for s in seeds])
    k = np.array([keep[s] for s in seeds])
    print(f"{len(seeds)} seeds: {' '.join(map(str, seeds))}")
    print("| figure | baseline | keep | keep minus baseline, paired |\n|---|---|---|---|")
    for name, fig in FIGURES.items():
        mean, lo, hi = bootstrap_ci(fig(k) - fig(b))
        print(f"| {name} | {fig(b).mean():.3f} | {fig(k).mean():.3f} | "
              f"{mean:+.3f} [{lo:+.3f}, {hi:+.3f}] |")
    changed = [s for s in seeds if base[s] != keep[s]]
    print(f"curves that differ: {len(changed)} of {len(seeds)}")
    for s in changed:
        print(f"  seed {s}: baseline {' '.join(f'{x:.2f}' for x in base[s])}")
        print(f"  {' ' * len(str(s))}       keep {' '.join(f'{x:.2f}' for x in keep[s])}")


if __name__ == "__main__":
    main()
