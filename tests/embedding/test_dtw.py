"""DTW against a brute-force search over all monotone alignments, and on a known time warp."""

import numpy as np
import pytest

from common.embedding.dtw import (
    accumulated_cost,
    band_limits,
    dtw,
    dtw_pairing,
    path_cost,
    path_gain,
)


def all_paths(n: int, m: int):
    """Every monotone path from (0, 0) to (n−1, m−1) with steps (1,0), (0,1), (1,1)."""
    def extend(path):
        i, j = path[-1]
        if (i, j) == (n - 1, m - 1):
            yield path
            return
        for di, dj in ((1, 1), (1, 0), (0, 1)):
            if i + di < n and j + dj < m:
                yield from extend(path + [(i + di, j + dj)])
    yield from extend([(0, 0)])


@pytest.mark.parametrize("n,m", [(1, 1), (1, 4), (3, 5), (5, 3), (6, 6), (4, 6)])
def test_dtw_matches_brute_force(n, m):
    rng = np.random.default_rng(n * 10 + m)
    for _ in range(5):
        cost = rng.random((n, m))
        best = min(path_cost(cost, np.array(p)) for p in all_paths(n, m))
        path = dtw(cost)
        assert accumulated_cost(cost)[-1, -1] == pytest.approx(best, rel=1e-12)
        assert path_cost(cost, path) == pytest.approx(best, rel=1e-12)
        steps = np.diff(path, axis=0)
        assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (n - 1, m - 1)
        assert np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(1) >= 1)


def test_dtw_recovers_known_time_warp():
    t = np.linspace(0.0, 1.0, 80)
    warp = t ** 1.6                      # target reaches phase t**1.6 at step j
    signal = lambda s: np.sin(3 * np.pi * s) + s  # noqa: E731  (monotone-free, non-periodic)
    a = signal(t)[:, None]
    b = signal(warp)[:, None]
    path = dtw_pairing(a, b)
    # for each target step j, the source step at the same phase is (T−1)·warp[j]
    expected = (len(t) - 1) * warp[path[:, 1]]
    assert np.abs(path[:, 0] - expected).mean() < 1.0
    identity = np.abs(np.arange(len(t)) - (len(t) - 1) * warp).mean()
    assert identity > 5.0  # the time pairing would be far off


@pytest.mark.parametrize("n,m,band", [(6, 6, 1), (6, 6, 2), (5, 7, 1), (7, 5, 0), (4, 6, 1)])
def test_banded_dtw_matches_brute_force_within_the_band(n, m, band):
    lo, hi = band_limits(n, m, band)
    inside = lambda p: all(lo[i] <= j < hi[i] for i, j in p)  # noqa: E731
    rng = np.random.default_rng(100 * n + 10 * m + band)
    for _ in range(5):
        cost = rng.random((n, m))
        best = min(path_cost(cost, np.array(p)) for p in all_paths(n, m) if inside(p))
        path = dtw(cost, band=band)
        assert inside(path.tolist())
        assert path_cost(cost, path) == pytest.approx(best, rel=1e-12)
        free = min(path_cost(cost, np.array(p)) for p in all_paths(n, m))
        assert path_cost(cost, dtw(cost)) == pytest.approx(free, rel=1e-12)


def test_band_zero_on_equal_lengths_is_the_time_pairing():
    cost = np.random.default_rng(3).random((9, 9))
    cost[np.arange(9), np.arange(9)] += 10.0      # the diagonal is the worst path
    assert np.array_equal(dtw(cost, band=0), np.stack([np.arange(9)] * 2, axis=1))
    assert not np.array_equal(dtw(cost), np.stack([np.arange(9)] * 2, axis=1))


def test_a_band_too_narrow_for_the_lengths_is_refused():
    with pytest.raises(ValueError, match="no DTW path"):
        dtw(np.ones((2, 9)), band=0)
    with pytest.raises(ValueError, match="band"):
        dtw(np.ones((3, 3)), band=-1)


def test_dtw_rejects_empty():
    with pytest.raises(ValueError):
        dtw(np.zeros((0, 3)))


def test_path_gain_is_the_share_of_the_current_cost_a_path_saves():
    cost = np.array([[1.0, 3.0], [2.0, 1.0]])
    diagonal, detour = np.array([[0, 0], [1, 1]]), np.array([[0, 0], [1, 0], [1, 1]])
    assert path_gain(cost, diagonal, detour) == pytest.approx(1 - 2.0 / 4.0)
    assert path_gain(cost, detour, diagonal) == pytest.approx(1 - 4.0 / 2.0)
    assert path_gain(np.zeros((2, 2)), diagonal, detour) == 0.0
