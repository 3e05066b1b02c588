"""Compare pull's ``ifs`` target with one, three and five embedding members on tuning seeds,
from runs made by ``run_local.py`` (run from the repo root)::

    for k in 1 3 5; do for s in 100 101 102 103 105 106 107 108 109 110 111 112 113 114 115 \\
            116 117 118 119; do
        python run_local.py --inproc --experiment pull --seed $s --iterations 20 \\
            --embedding-members $k --out runs/members/k$k/seed$s --cache runs/cache_members
    done; done
    python docs/results/pull-target-variants/members.py runs/members \\
        --out docs/results/pull-target-variants/members.json

Prints, per K, the mean success at iterations 10 and 15 and the AUC with 95% bootstrap
intervals over the seeds, and the AUC difference to K = 1 paired by seed; writes every run's
curve to ``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from common.evaluation.stats import Interval, bootstrap_ci, paired_auc_difference, summarize
from common.run.results import load_results


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, help="folder holding k<K>/seed<s>/results.json")
    p.add_argument("--out", type=Path, required=True, help="JSON of every run's curve")
    a = p.parse_args()
    curves: dict[str, dict[str, list[float]]] = {}
    summaries = {}
    for kdir in sorted(d for d in a.runs.glob("k*") if d.is_dir()):
        runs = [load_results(f) for f in sorted(kdir.glob("seed*/results.json"))]
        curves[kdir.name] = {str(r.seed): r.success_rate for r in runs}
        summaries[kdir.name] = summarize(kdir.name, runs)
    base = summaries["k1"]
    for name, s in summaries.items():
        at = {i: Interval(*map(float, bootstrap_ci(np.array([c[i - 1]
                                                             for c in curves[name].values()]))))
              for i in (10, 15)}
        diff = paired_auc_difference(base, s) if name != "k1" else None
        print(f"{name}: {len(s.seeds)} seeds, @10 {at[10].text()}, @15 {at[15].text()}, "
              f"AUC {s.auc.text()}"
              + (f", AUC minus k1 paired {diff.text('+')}" if diff else ""))
        print("   per seed @15: " + " ".join(f"{k}:{v[14]:.2f}" for k, v in curves[name].items()))
    a.out.write_text(json.dumps(curves, indent=1) + "\n")


if __name__ == "__main__":
    main()
