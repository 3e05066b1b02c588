"""Does a rerun reproduce a report? Compare two report folders run by run and curve by curve.

    python -m common.evaluation.compare docs/results/pull /tmp/rerun/pull

For every curve (``runs/<curve>/seed<k>/results.json``, or the rows ``runs/<curve>/seed<k>`` of
the ``runs.jsonl`` that holds the folder: :mod:`common.evaluation.table`) present in both folders
it prints how
many seeds' success curves are identical, the largest difference of one iteration's success,
and whether the two agree within noise at the report's iterations (5, 10, last): the 95%
bootstrap interval of the rerun's success minus the reference's, paired by seed, holds 0. (A
paired difference, not the reference's own interval: where every reference seed is at 1.00 that
interval has width 0, and a single missed episode elsewhere would leave it.) Exit status 0 when
every common curve agrees, 1 when one does not, 2 when the folders share no curve. When the two
folders record different CPUs (``report.md``'s ``machine cpu`` lines, or a run's
``config.json`` or table row's ``machine``: model name, family and model, vector extensions;
compared on what both record) it says so: runs repeat bit for bit only on the same kind of CPU,
so across CPUs they can agree only within noise.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.evaluation.environment import parse_machine_lines
from common.evaluation.stats import AT_ITERATIONS, bootstrap_ci
from common.evaluation.table import rows_under, runs_matching
from common.run.results import RunResults, load_results


@dataclass(frozen=True)
class CurveComparison:
    """One curve of two reports: ``seeds`` in common, how many are ``identical``, the largest
    per-iteration difference ``max_diff``, and the iterations (1-based; -1 the last) where the
    paired difference's interval leaves 0 (``outside``)."""

    name: str
    seeds: tuple[int, ...]
    identical: int
    max_diff: float
    outside: tuple[int, ...]

    @property
    def reproduced(self) -> bool:
        return not self.outside


def load_runs(report: Path) -> dict[str, dict[int, RunResults]]:
    """``{curve: {seed: results}}`` of every finished run under ``report/runs``: from the table
    that holds ``report`` (its ``runs.jsonl`` or a study's above it) when there is one, else
    from the run folders."""
    out: dict[str, dict[int, RunResults]] = {}
    tabled = runs_matching(report, depth=3, first="runs")
    if tabled is not None:
        for run, res in tabled:
            out.setdefault(run.parts[1], {})[res.seed] = res
        return out
    for path in sorted(Path(report).glob("runs/*/seed*/results.json")):
        res = load_results(path)
        out.setdefault(path.parent.parent.name, {})[res.seed] = res
    return out


def _outside(ref: np.ndarray, new: np.ndarray) -> tuple[int, ...]:
    """The report's iterations (``AT_ITERATIONS`` and -1, the last) at which the 95% interval of
    ``new - ref`` (``[seeds, iterations]``, paired by seed) does not hold 0."""
    n = ref.shape[1]
    at = [k for k in AT_ITERATIONS if k <= n] + [-1]
    cols = [n - 1 if k == -1 else k - 1 for k in at]
    _, lo, hi = bootstrap_ci(new[:, cols] - ref[:, cols])
    return tuple(k for k, a, b in zip(at, lo, hi, strict=True) if not a - 1e-9 <= 0.0 <= b + 1e-9)


def compare_curve(name: str, ref: dict[int, RunResults],
                  new: dict[int, RunResults]) -> CurveComparison:
    """Compare one curve over the seeds both reports ran."""
    seeds = tuple(sorted(set(ref) & set(new)))
    a = np.array([ref[s].success_rate for s in seeds], dtype=float)
    b = np.array([new[s].success_rate for s in seeds], dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"{name}: the reports ran different numbers of iterations")
    identical = int(sum(np.array_equal(x, y) for x, y in zip(a, b, strict=True)))
    return CurveComparison(name, seeds, identical, float(np.abs(a - b).max()), _outside(a, b))


def compare_reports(reference: Path, rerun: Path) -> list[CurveComparison]:
    """Every curve that both report folders hold, with at least one seed in common."""
    ref, new = load_runs(reference), load_runs(rerun)
    names = [n for n in ref if n in new and set(ref[n]) & set(new[n])]
    return [compare_curve(n, ref[n], new[n]) for n in names]


_CPU_KEYS = ("cpu", "cpu id", "cpu simd")


def recorded_cpu(report: Path) -> dict[str, str]:
    """What a report folder says of the CPU it was made on (model name, and since 2026-12-22
    family/model and vector extensions): its ``report.md``'s ``- machine cpu…`` lines (as
    :mod:`common.evaluation.report` writes them), else its first run's ``config.json`` or, where
    a table holds the runs, its first such row's ``machine`` (runs record the machine since
    2026-12-20); empty if neither says."""
    try:
        lines = parse_machine_lines((Path(report) / "report.md").read_text())
    except OSError:
        lines = {}
    if "cpu" in lines:
        return {k: lines[k] for k in _CPU_KEYS if k in lines}
    rows = rows_under(report)
    if rows is not None:
        machines = [r["machine"] for r in rows if r["machine"] is not None
                    and r["run"].startswith("runs/")]
        return {k: str(machines[0][k]) for k in _CPU_KEYS if k in machines[0]} if machines else {}
    for path in sorted(Path(report).glob("runs/*/seed*/config.json")):
        try:
            info = json.loads(path.read_text())["machine"]
            return {k: str(info[k]) for k in _CPU_KEYS if k in info}
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return {}


def cpu_difference(a: dict[str, str], b: dict[str, str]) -> str | None:
    """How two recorded CPUs differ, on the entries both record (None: they do not, or one
    records nothing)."""
    keys = [k for k in _CPU_KEYS if k in a and k in b and a[k] != b[k]]
    return "; ".join(f"{k}: {a[k]} against {b[k]}" for k in keys) or None


def format_comparison(rows: list[CurveComparison]) -> str:
    """A Markdown table of the comparisons."""
    lines = ["| curve | seeds | identical curves | max Δ success | paired Δ holds 0 |",
             "|---|---|---|---|---|"]
    for r in rows:
        where = "yes" if r.reproduced else "no (at " + ", ".join(
            "last" if k == -1 else str(k) for k in r.outside) + ")"
        lines.append(f"| {r.name} | {len(r.seeds)} | {r.identical} / {len(r.seeds)} | "
                     f"{r.max_diff:.2f} | {where} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m common.evaluation.compare",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("reference", type=Path, help="the report folder to reproduce")
    p.add_argument("rerun", type=Path, help="the report folder of the rerun")
    ns = p.parse_args(argv)
    rows = compare_reports(ns.reference, ns.rerun)
    if not rows:
        print(f"{ns.reference} and {ns.rerun} share no curve with a common seed")
        return 2
    print(format_comparison(rows))
    differ = cpu_difference(recorded_cpu(ns.reference), recorded_cpu(ns.rerun))
    if differ is not None:
        print(f"\nMade on different CPUs ({differ}): identical curves are not "
              "expected, only agreement within noise.")
    return 0 if all(r.reproduced for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
