"""Every method's DTW row against its time row, with and without the minimum gain::

    python docs/results/dtw-min-gain/sweeps/methods.py --experiment button \\
        --sweep docs/results/button/runs --gain docs/results/dtw-min-gain/sweeps/button/runs

``--sweep`` holds a committed sweep's runs (``<method>-time``, ``<method>-dtw``: the paper's EM,
gain 0), ``--gain`` the DTW runs made with ``--dtw-min-gain 0.1`` on the same seeds and skills
(either may be given more than once: a sweep's seeds 0–4 and 5–14). Per method: AUC (mean
success over all target iterations) of each row with its 95% bootstrap interval over seeds, each
DTW row's AUC minus time pairing's paired by seed, and how many of the gain's runs kept the time
pairs (their pairing's version is 0: no DTW round changed a pair). ``--quality METHOD`` prints
instead, per seed, that method's re-pairings taken, its DTW run's AUC minus its time run's, and
both runs' embedding checks (alignment ratio, hand-position error through g).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "pull-target-variants"))

from table import ci_cell, load_runs  # noqa: E402

from common.evaluation.table import folder_files, tabled_run  # noqa: E402

METHODS = ("ifs", "random", "cca", "kcca-linear", "kcca-quad", "kcca-rbf", "uma", "direct")


def merged(roots: list[Path]) -> dict[str, dict[int, list[float]]]:
    """The success curves by seed of every row in ``roots``, a name's seeds merged."""
    out: dict[str, dict[int, list[float]]] = {}
    for root in roots:
        for name, curves in load_runs(root).items():
            out.setdefault(name, {}).update(curves)
    return out


def _run(roots: list[Path], name: str, seed: int) -> dict:
    for r in roots:
        if (p := r / name / f"seed{seed}" / "results.json").exists():
            return json.loads(p.read_text())
        row = tabled_run(r / name / f"seed{seed}")   # committed as the study's runs.jsonl
        if row is not None:
            return folder_files(row)["results.json"]
    raise FileNotFoundError(f"no run {name}/seed{seed} under {roots}")


def quality(method: str, sweep_roots: list[Path], gain_roots: list[Path]) -> str:
    """Per seed: the gain run's re-pairings, its AUC minus time's, both runs' embedding checks."""
    keys = ("alignment_ratio", "ee_rmse_target_through_g")
    lines = ["| seed | re-pairings | AUC minus time | time: " + ", ".join(keys)
             + " | DTW, gain 0.1: the same |", "|---" * 5 + "|"]
    seeds = sorted(merged(gain_roots)[f"{method}-dtw"])
    for seed in seeds:
        t, g = _run(sweep_roots, f"{method}-time", seed), _run(gain_roots, f"{method}-dtw", seed)
        checks = [", ".join(f"{r['extra']['embedding_quality'][k]:.4f}" for k in keys)
                  for r in (t, g)]
        diff = np.mean(g["success_rate"]) - np.mean(t["success_rate"])
        lines.append(f"| {seed} | {g['extra']['pairing']['version']} | {diff:+.2f} | "
                     f"{checks[0]} | {checks[1]} |")
    return "\n".join(lines)


def kept_time_pairs(roots: list[Path], name: str, seeds: list[int]) -> int:
    """How many of the runs ``name``/seed<k> ended on the time pairs (pairing version 0)."""
    return sum(_run(roots, name, seed)["extra"]["pairing"]["version"] == 0 for seed in seeds)


def row(method: str, sweep: dict, gain: dict, gain_roots: list[Path]) -> str:
    """One method's cells: time, the paper's EM, the gain's DTW (AUCs and paired differences)."""
    curves = (sweep[f"{method}-time"], sweep[f"{method}-dtw"], gain[f"{method}-dtw"])
    seeds = sorted(set.intersection(*(set(c) for c in curves)))
    time, em, gained = (np.array([c[s] for s in seeds]).mean(axis=1) for c in curves)
    kept = kept_time_pairs(gain_roots, f"{method}-dtw", seeds)
    cells = [method, str(len(seeds)), ci_cell(time), ci_cell(em), ci_cell(em - time, True),
             ci_cell(gained), ci_cell(gained - time, True), f"{kept} of {len(seeds)}"]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--experiment", required=True, help="only names the table")
    p.add_argument("--sweep", type=Path, action="append", required=True)
    p.add_argument("--gain", type=Path, action="append", required=True)
    p.add_argument("--methods", nargs="+", default=list(METHODS))
    p.add_argument("--quality", metavar="METHOD", help="per-seed checks of one method instead")
    a = p.parse_args()
    if a.quality:
        print(quality(a.quality, a.sweep, a.gain))
        return
    sweep, gain = merged(a.sweep), merged(a.gain)
    print(f"**{a.experiment}**\n\n| method | seeds | time AUC | DTW (gain 0) AUC | minus time | "
          "DTW, gain 0.1 AUC | minus time | gain's runs on the time pairs |\n" + "|---" * 8 + "|")
    for method in a.methods:
        print(row(method, sweep, gain, a.gain))


if __name__ == "__main__":
    main()
