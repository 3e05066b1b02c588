"""Pairings P: which source state corresponds to which target state (paper §3.2).

A pairing is data: for each (source trajectory, target trajectory) it holds index pairs [K, 2]
(row k pairs source step P[k, 0] with target step P[k, 1]), plus a version number that grows each
time the pairing is re-estimated, so weights can name the pairing they were trained on.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from common.embedding.data import ALL_TASKS, ProxyData, TrajKey, resolve_tasks
from common.embedding.dtw import dtw, feature_costs, path_gain

PairKey = tuple[TrajKey, TrajKey]
FeatureFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class Pairing:
    """Index pairs per (source key, target key), and the pairing's version."""

    pairs: Mapping[PairKey, np.ndarray]
    version: int = 0

    def __post_init__(self) -> None:
        checked = {}
        for key, idx in self.pairs.items():
            arr = np.asarray(idx, dtype=np.int64)
            if arr.ndim != 2 or arr.shape[1] != 2:
                raise ValueError(f"pairing {key}: expected an int array [K, 2], got {arr.shape}")
            checked[key] = arr
        object.__setattr__(self, "pairs", dict(sorted(checked.items())))

    @property
    def n_pairs(self) -> int:
        return int(sum(len(v) for v in self.pairs.values()))


def _matched_keys(data: ProxyData, tasks: tuple[str, ...]) -> list[PairKey]:
    """Source/target keys of the same task, condition and sample index."""
    return [(k, k) for k in data.source if k.task in tasks and k in data.target]


def time_pairing(data: ProxyData, tasks: str | Iterable[str] = ALL_TASKS) -> Pairing:
    """Pair equal time steps of the same task, condition and sample index (paper §3.2.1).

    Sample i of the source is paired with sample i of the target (not every sample pair), so
    each source state has one partner; samples that only one robot has stay unpaired. Steps
    beyond the shorter trajectory are unpaired. `tasks` pools several proxy tasks: "all", one
    name such as "reach", or a list of names.
    """
    chosen = resolve_tasks(data, tasks)
    pairs = {}
    for ks, kt in _matched_keys(data, chosen):
        steps = np.arange(min(len(data.source[ks]), len(data.target[kt])))
        pairs[(ks, kt)] = np.stack([steps, steps], axis=1)
    if not pairs:
        raise ValueError(f"no trajectories to pair for tasks {chosen}")
    return Pairing(pairs, version=0)


def paired_states(data: ProxyData, pairing: Pairing) -> tuple[np.ndarray, np.ndarray]:
    """Stack the paired states: source [N, d_S] and target [N, d_T], row i paired with row i."""
    xs, xt = [], []
    for (ks, kt), idx in pairing.pairs.items():
        xs.append(data.source[ks][idx[:, 0]])
        xt.append(data.target[kt][idx[:, 1]])
    return np.concatenate(xs, axis=0), np.concatenate(xt, axis=0)


def check_min_gain(value: float, name: str = "dtw_min_gain") -> None:
    """A DTW re-pairing's minimum gain is a fraction in [0, 1) (1 would refuse every one)."""
    if not 0.0 <= value < 1.0:
        raise ValueError(f"{name} must be in [0, 1), got {value}")


def dtw_repair(data: ProxyData, pairing: Pairing, f: FeatureFn, g: FeatureFn,
               band: int | None = None, min_gain: float = 0.0) -> Pairing:
    """Re-estimate each trajectory pair's alignment by DTW in the feature space (paper §3.2.2),
    within ``band`` steps of the diagonal (``None``: unconstrained).

    The trajectory pairs stay those of `pairing`; only the step alignment within each changes.
    With ``min_gain > 0`` a trajectory pair keeps its current alignment unless DTW's lowers the
    summed feature distance of its pairs by more than that fraction: a prior that the current
    (at first the time) pairing is right, which only a clear gain overturns.
    """
    check_min_gain(min_gain, "min_gain")
    pairs = {}
    for key, current in pairing.pairs.items():
        cost = feature_costs(f(data.source[key[0]]), g(data.target[key[1]]))
        path = dtw(cost, band)
        keep = min_gain > 0 and path_gain(cost, path, current) <= min_gain
        pairs[key] = current if keep else path
    return Pairing(pairs, version=pairing.version + 1)


def same_pairs(a: Pairing, b: Pairing) -> bool:
    """Whether two pairings hold the same index pairs for the same trajectory pairs (their
    versions aside): a re-pairing that changed nothing ends the EM."""
    return a.pairs.keys() == b.pairs.keys() and all(
        np.array_equal(idx, b.pairs[key]) for key, idx in a.pairs.items())


def mean_step_offset(pairing: Pairing) -> float:
    """Mean |source step − target step| over the pairs: 0 for time pairing, more after warping."""
    return float(np.mean(np.concatenate([np.abs(p[:, 0] - p[:, 1])
                                         for p in pairing.pairs.values()])))


def alignment_error(pairing: Pairing, truth: Mapping[PairKey, Callable[[np.ndarray], np.ndarray]]
                    ) -> float:
    """Mean |target index − true target index| over pairs, given each pair's true map s → t."""
    errs = [np.abs(idx[:, 1] - truth[k](idx[:, 0])) for k, idx in pairing.pairs.items()]
    return float(np.concatenate(errs).mean())
