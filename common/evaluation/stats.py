"""Statistics over seeds: means with percentile-bootstrap intervals, iterations to a success
level, and the area under the success curve.

The bootstrap resamples seeds (whole curves) with replacement, from a fixed generator seed so
that the same runs always give the same intervals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from common.run.results import RunResults

BOOTSTRAP_SEED = 20170424   # fixed: the report's intervals are reproducible
BOOTSTRAP_DRAWS = 10_000
LEVELS = (0.6, 0.9)
AT_ITERATIONS = (5, 10)


@dataclass(frozen=True)
class Interval:
    """A mean and its 95% bootstrap interval."""

    mean: float
    lo: float
    hi: float

    def text(self, sign: str = "", digits: int = 2) -> str:
        """``0.50 [0.40, 0.60]`` (``sign="+"``: signed, for differences; ``digits`` places)."""
        f = f"{sign}.{digits}f"
        return f"{self.mean:{f}} [{self.lo:{f}}, {self.hi:{f}}]"


def bootstrap_ci(samples: np.ndarray, level: float = 0.95, draws: int = BOOTSTRAP_DRAWS,
                 seed: int = BOOTSTRAP_SEED) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over axis 0 of ``samples`` ``[n, ...]`` and its percentile-bootstrap interval."""
    samples = np.asarray(samples, dtype=float)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(samples), size=(draws, len(samples)))
    means = samples[idx].mean(axis=1)
    tail = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [tail, 1.0 - tail], axis=0)
    return samples.mean(axis=0), lo, hi


def iterations_to(curve: Sequence[float], level: float) -> int | None:
    """The first target iteration (1-based) whose success reaches ``level``; None if none."""
    hits = np.flatnonzero(np.asarray(curve) >= level - 1e-12)
    return int(hits[0]) + 1 if hits.size else None


def area_under_curve(curve: Sequence[float]) -> float:
    """Area under the success curve per iteration (each iteration counts once): 1 means
    success from the first iteration, 0 never."""
    return float(np.mean(curve))


@dataclass(frozen=True)
class Summary:
    """One curve of the report (one method, alignment and proxies over its seeds).

    ``at`` maps an iteration (1-based; the last under key ``-1``) to the success there;
    ``to_level`` maps a level to the first iteration the *mean* curve reaches it;
    ``seed_auc`` maps each seed to its own AUC (for paired comparisons).
    """

    name: str
    seeds: tuple[int, ...]
    curve_mean: tuple[float, ...]
    curve_lo: tuple[float, ...]
    curve_hi: tuple[float, ...]
    at: dict[int, Interval]
    to_level: dict[float, int | None]
    episodes_per_iteration: int
    auc: Interval
    wall_s: float
    seed_auc: dict[int, float]

    def episodes_to(self, level: float) -> int | None:
        """Target episodes spent up to and including the iteration that reaches ``level``."""
        it = self.to_level[level]
        return None if it is None else it * self.episodes_per_iteration


def summarize(name: str, runs: Sequence[RunResults]) -> Summary:
    """The statistics of one curve over its seeds' runs (all of one length)."""
    curves = np.array([r.success_rate for r in runs], dtype=float)
    mean, lo, hi = bootstrap_ci(curves)
    n = curves.shape[1]
    pick = lambda i: Interval(float(mean[i]), float(lo[i]), float(hi[i]))  # noqa: E731
    at = {k: pick(k - 1) for k in AT_ITERATIONS if k <= n}
    at[-1] = pick(n - 1)
    aucs = [area_under_curve(c) for c in curves]
    auc = bootstrap_ci(np.array(aucs))
    return Summary(name, tuple(r.seed for r in runs), tuple(mean), tuple(lo), tuple(hi),
                   at, {lv: iterations_to(mean, lv) for lv in LEVELS},
                   runs[0].episodes_per_iteration, Interval(*map(float, auc)),
                   float(np.mean([r.wall_s for r in runs])),
                   {r.seed: a for r, a in zip(runs, aucs, strict=True)})


def paired_auc_difference(a: Summary, b: Summary) -> Interval | None:
    """AUC of ``b`` minus AUC of ``a`` over the seeds both ran (paired by seed: the seed's
    skills and proxy data are shared, so the pairing removes their variance), with its 95%
    bootstrap interval; None without a common seed."""
    seeds = sorted(set(a.seed_auc) & set(b.seed_auc))
    if not seeds:
        return None
    diffs = np.array([b.seed_auc[s] - a.seed_auc[s] for s in seeds])
    return Interval(*map(float, bootstrap_ci(diffs)))
