"""The figures of docs/results/push-image/README.md, read off the committed tables: the tuning
candidates' AUC per seed, and on the test seeds each curve's success at its last iteration and
AUC with 95% bootstrap intervals, the paired AUC differences the issue asks about, and the
image embedding's checks (probe R², paired/unpaired feature distance) per seed.

    python docs/results/push-image/summary.py
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from common.evaluation.stats import bootstrap_ci

HERE = Path(__file__).resolve().parent


def rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def curves(table: list[dict]) -> dict[str, dict[int, dict]]:
    """Rows per curve name (the run's folder, less its seed) and seed."""
    out: dict[str, dict[int, dict]] = defaultdict(dict)
    for r in table:
        out[r["run"].rsplit("/", 1)[0]][r["seed"]] = r
    return out


def interval(values: list[float], sign: str = "") -> str:
    mean, lo, hi = bootstrap_ci(np.asarray(values))
    return f"{mean:{sign}.2f} [{lo:{sign}.2f}, {hi:{sign}.2f}]"


def tuning() -> None:
    path = HERE / "tuning" / "runs.jsonl"
    if not path.is_file():
        return
    print("## tuning seeds: AUC per seed (success at the last iteration)")
    for name, by_seed in sorted(curves(rows(path)).items()):
        aucs = [float(np.mean(r["success_rate"])) for _, r in sorted(by_seed.items())]
        cells = ", ".join(f"{s}: {np.mean(r['success_rate']):.3f} ({r['success_rate'][-1]:.2f})"
                          for s, r in sorted(by_seed.items()))
        print(f"{name}: mean AUC {np.mean(aucs):.3f} over {len(aucs)} seeds; {cells}")


def test() -> None:
    tables = [HERE / "runs.jsonl", HERE / "state-reference" / "runs.jsonl",
              HERE / "dtw" / "runs.jsonl"]
    by_curve = {}
    for path in tables:
        if path.is_file():
            by_curve.update({f"{path.parent.name}/{k}": v for k, v in curves(rows(path)).items()})
    if not by_curve:
        return
    print("## test seeds")
    for name, by_seed in by_curve.items():
        runs = [r for _, r in sorted(by_seed.items())]
        last = [r["success_rate"][-1] for r in runs]
        aucs = [float(np.mean(r["success_rate"])) for r in runs]
        best = max(max(r["success_rate"]) for r in runs)
        print(f"{name}: seeds {sorted(by_seed)}, success at the last iteration "
              f"{interval(last)}, AUC {interval(aucs)}, highest success of any seed at any "
              f"iteration {best:.2f}")
    ifs = next((v for k, v in by_curve.items() if k.endswith("/ifs-time")
                and not k.startswith("state-reference")), None)
    for name, other in by_curve.items():
        if ifs is None or other is ifs:
            continue
        seeds = sorted(set(ifs) & set(other))
        diff = [np.mean(ifs[s]["success_rate"]) - np.mean(other[s]["success_rate"]) for s in seeds]
        print(f"AUC of image ifs-time minus {name}, paired by seed: {interval(diff, '+')}")
    if ifs is not None:
        for s, r in sorted(ifs.items()):
            q = r["extra"]["embedding_quality"]
            print(f"seed {s}: probe R² source {q['ee_r2_source']:.3f}, through g "
                  f"{q['ee_r2_target_through_g']:.3f}; paired/unpaired feature distance "
                  f"{q['alignment_ratio']:.4f}")


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    tuning()
    test()
