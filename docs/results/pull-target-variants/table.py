"""The table of ``variants.py``'s outputs in a folder (run from the repo root)::

    python docs/results/pull-target-variants/table.py docs/results/button-target-variants \\
        --baseline default --at 7 10 15

One row per ``NAME.json``: mean success at the iterations asked for (1-based), AUC (the mean
success over all iterations) with its 95% bootstrap interval over seeds, and, paired by seed
against the baseline, the differences of AUC and of success at the first iteration asked for.
Only the seeds every file holds are used. ``--runs ROOT ...`` adds a row per folder
``ROOT/NAME/`` of runs (``NAME/seed<k>/results.json``, as ``run_local.py --inproc --out`` writes);
``LABEL=ROOT`` names those rows ``LABEL NAME`` (to tell two roots' ``time`` apart); a name
that two roots share is one row of both roots' seeds (a sweep's seeds 0–4 and 5–14). Only the
seeds every row holds are used, so ``--rows NAME ...`` keeps the rows asked for.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from common.evaluation.stats import bootstrap_ci
from common.evaluation.variants import load_settings


def load(folder: Path) -> dict[str, dict[int, list[float]]]:
    """Every variant's success curves by seed."""
    out = {}
    for path in sorted(folder.glob("*.json")):
        data = json.loads(path.read_text())
        if "success_rate" in data:
            out[path.stem] = {int(k): v for k, v in data["success_rate"].items()}
    return out


def load_runs(root: Path) -> dict[str, dict[int, list[float]]]:
    """The success curves by seed of every ``root/NAME/seed<k>/results.json``, by NAME."""
    return {name: {seed: r.success_rate for seed, r in runs.items()}
            for name, runs in load_settings([root]).items()}


def ci_cell(x: np.ndarray, signed: bool = False) -> str:
    """A mean with its 95% bootstrap interval over seeds, as a table cell."""
    mean, lo, hi = bootstrap_ci(x)
    f = "{:+.2f}" if signed else "{:.2f}"
    return f"{f.format(mean)} [{f.format(lo)}, {f.format(hi)}]"


def table(curves: dict[str, dict[int, list[float]]], baseline: str, at: list[int]) -> str:
    """A markdown table of the variants against ``baseline``."""
    seeds = sorted(set.intersection(*(set(c) for c in curves.values())))
    arrays = {name: np.array([c[s] for s in seeds]) for name, c in curves.items()}
    base = arrays[baseline]
    head = ["setting", "seeds", *(f"success @{i}" for i in at), "AUC",
            "AUC minus baseline, paired", f"@{at[0]} minus baseline, paired"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, s in sorted(arrays.items(), key=lambda kv: kv[0] != baseline):
        paired = name != baseline
        cells = [f"`{name}`", str(len(seeds)), *(f"{s[:, i - 1].mean():.2f}" for i in at),
                 ci_cell(s.mean(axis=1)),
                 ci_cell(s.mean(axis=1) - base.mean(axis=1), True) if paired else "—",
                 ci_cell(s[:, at[0] - 1] - base[:, at[0] - 1], True) if paired else "—"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folder", type=Path)
    p.add_argument("--baseline", default="default")
    p.add_argument("--at", type=int, nargs="+", default=[7, 10, 15])
    p.add_argument("--runs", nargs="+", default=[],
                   help="roots (ROOT or LABEL=ROOT) whose NAME/seed<k>/results.json runs add a "
                        "row NAME (or LABEL NAME) each")
    p.add_argument("--rows", nargs="+", default=None,
                   help="only these rows (names as printed), the baseline among them")
    a = p.parse_args()
    curves = load(a.folder)
    for spec in a.runs:
        label, _, root = spec.rpartition("=")
        prefix = f"{label} " if label else ""
        for name, c in load_runs(Path(root)).items():
            curves.setdefault(prefix + name, {}).update(c)   # one name in two roots: seeds merged
    if a.rows:
        curves = {name: curves[name] for name in a.rows}
    print(table(curves, a.baseline, a.at))


if __name__ == "__main__":
    main()
