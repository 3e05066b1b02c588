"""Dynamic time warping (Müller 2007) with the standard step pattern.

Steps (1, 1), (1, 0), (0, 1), each adding the cost of the cell it enters; the path runs from
(0, 0) to (n − 1, m − 1). The accumulated cost is computed one row at a time: within a row the
horizontal recurrence D[i, j] = c[i, j] + min(a_j, D[i, j − 1]), with a_j = min(D[i−1, j−1],
D[i−1, j]), unrolls to D[i, j] = C_j + min_{k ≤ j}(a_k − C_{k−1}) with C the row's cumulative
cost, which is one cumulative minimum in numpy.

An optional Sakoe–Chiba band of half-width ``band`` keeps the path within ``band`` steps of the
diagonal (scaled to the two lengths): cells outside it cost +inf. ``band = 0`` on equal lengths
leaves only the diagonal (time pairing); ``None`` is unconstrained.
"""

from __future__ import annotations

import numpy as np


def band_limits(n: int, m: int, band: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Per row i of an [n, m] cost matrix, the first and one-past-last column inside the band:
    from ``band`` before the scaled diagonal j = i·(m − 1)/(n − 1) (rounded down) to ``band``
    after it (rounded up), so that no row is empty."""
    if band is None:
        return np.zeros(n, dtype=np.int64), np.full(n, m, dtype=np.int64)
    if band < 0:
        raise ValueError(f"DTW band must be >= 0 or None, got {band}")
    centre = np.arange(n) * ((m - 1) / (n - 1) if n > 1 else 0.0)
    lo = np.clip(np.floor(centre + 1e-9) - band, 0, m - 1).astype(np.int64)
    hi = np.clip(np.ceil(centre - 1e-9) + band, 0, m - 1).astype(np.int64) + 1
    return lo, hi


def accumulated_cost(cost: np.ndarray, band: int | None = None) -> np.ndarray:
    """Accumulated DTW cost D [n, m] (+inf outside the band); D[-1, -1] is the cost of the
    best alignment."""
    c = np.asarray(cost, dtype=np.float64)
    if c.ndim != 2 or 0 in c.shape:
        raise ValueError(f"cost matrix must be a non-empty [n, m] array, got {c.shape}")
    lo, hi = band_limits(*c.shape, band)
    D = np.full_like(c, np.inf)
    D[0, : hi[0]] = np.cumsum(c[0, : hi[0]])
    for i in range(1, c.shape[0]):
        a0, a1 = lo[i], hi[i]
        above = D[i - 1, a0:a1]
        diag = D[i - 1, a0 - 1:a1 - 1] if a0 > 0 else np.concatenate(([np.inf], D[i - 1, :a1 - 1]))
        a = np.minimum(above, diag)
        row_cum = np.cumsum(c[i, a0:a1])
        row_before = np.concatenate(([0.0], row_cum[:-1]))
        D[i, a0:a1] = row_cum + np.minimum.accumulate(a - row_before)
    if not np.isfinite(D[-1, -1]):
        raise ValueError(f"no DTW path within a band of {band} for lengths {c.shape}")
    return D


def _backtrack(D: np.ndarray) -> np.ndarray:
    i, j = D.shape[0] - 1, D.shape[1] - 1
    path = [(i, j)]
    while i > 0 or j > 0:
        if i == 0:
            j -= 1
        elif j == 0:
            i -= 1
        else:
            moves = ((i - 1, j - 1), (i - 1, j), (i, j - 1))  # diagonal first wins ties
            i, j = min(moves, key=lambda ij: D[ij])
        path.append((i, j))
    return np.asarray(path[::-1], dtype=np.int64)


def dtw(cost: np.ndarray, band: int | None = None) -> np.ndarray:
    """Optimal monotone alignment of a cost matrix [n, m] (within ``band`` of the diagonal) as
    index pairs [K, 2]."""
    return _backtrack(accumulated_cost(cost, band))


def path_cost(cost: np.ndarray, path: np.ndarray) -> float:
    """Total cost of an alignment path: the sum of the cells it visits."""
    return float(np.asarray(cost)[path[:, 0], path[:, 1]].sum())


def path_gain(cost: np.ndarray, path: np.ndarray, current: np.ndarray) -> float:
    """1 − cost(path) / cost(current): the share of the current alignment's summed cost that
    ``path`` saves (0 when the current costs nothing). ``--dtw-min-gain`` compares it."""
    before = path_cost(cost, current)
    return 0.0 if before == 0.0 else 1.0 - path_cost(cost, path) / before


def pairwise_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances between the rows of a [n, k] and b [m, k]."""
    sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    return np.sqrt(np.maximum(sq, 0.0))


def feature_costs(features_S: np.ndarray, features_T: np.ndarray) -> np.ndarray:
    """DTW's cost matrix [T_S, T_T] of two feature sequences: Euclidean distances in float64."""
    return pairwise_distances(np.asarray(features_S, np.float64),
                              np.asarray(features_T, np.float64))


def dtw_pairing(features_S: np.ndarray, features_T: np.ndarray,
                band: int | None = None) -> np.ndarray:
    """Align two feature sequences [T_S, k] and [T_T, k] by Euclidean-distance DTW (within
    ``band`` steps of the diagonal) -> [K, 2]."""
    return dtw(feature_costs(features_S, features_T), band)
