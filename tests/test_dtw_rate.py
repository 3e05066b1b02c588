"""The re-timing of ``docs/results/dtw-rate/run.py``: what its experiment's figures rest on."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from common.embedding.data import ProxyData, TrajKey
from common.embedding.pairing import Pairing, time_pairing

_PATH = Path(__file__).resolve().parents[1] / "docs/results/dtw-rate/run.py"
_spec = importlib.util.spec_from_file_location("dtw_rate_run", _PATH)
rate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rate)

T = 100


def _sine(T: int = T) -> np.ndarray:
    """Positions sin(t/20), cos(t/25) and their derivatives per step."""
    t = np.arange(T, dtype=float)
    return np.stack([np.sin(t / 20), np.cos(t / 25), np.cos(t / 20) / 20,
                     -np.sin(t / 25) / 25], axis=1)


def test_gamma_one_leaves_a_trajectory_as_it_is():
    X = _sine()
    np.testing.assert_allclose(rate.retime(X, 1.0), X)


@pytest.mark.parametrize("gamma", [1.5, 0.6])
def test_retimed_velocities_stay_the_derivative_of_the_retimed_positions(gamma):
    Y = rate.retime(_sine(), gamma)
    np.testing.assert_allclose(np.gradient(Y[:, :2], axis=0)[2:-2], Y[2:-2, 2:], atol=2e-3)
    assert np.abs(Y[:, :2] - _sine()[:, :2]).max() > 0.1      # it did move the states


@pytest.mark.parametrize("gamma", [1.5, 0.6])
def test_the_true_partner_inverts_the_warp(gamma):
    w, _ = rate.warp_times(T, gamma)
    i = np.arange(T)
    np.testing.assert_allclose(np.interp(rate.true_partner(T, gamma)(i), i, w), i, atol=0.05)
    assert (w[1:] > w[:-1]).all() and w[0] == 0 and w[-1] == pytest.approx(T - 1)


def test_each_demo_gets_its_own_exponent_within_the_spread_from_the_seed():
    keys = [TrajKey("reach", m, n) for m in range(3) for n in range(5)]
    g = rate.demo_gammas(keys, 1.0, 1.5, seed=4)
    values = np.array(list(g.values()))
    assert set(g) == set(keys) and (values >= 1 / 1.5).all() and (values <= 1.5).all()
    assert len(set(values)) == len(keys)
    assert g == rate.demo_gammas(keys, 1.0, 1.5, seed=4) != rate.demo_gammas(keys, 1.0, 1.5, 5)
    assert set(rate.demo_gammas(keys, 1.3, 1.0, seed=4).values()) == {1.3}


def test_the_pairing_error_is_zero_for_the_true_pairs_and_the_warps_offset_for_time_pairs():
    key = TrajKey("reach", 0, 0)
    data = ProxyData({key: _sine()}, {key: rate.retime(_sine(), 1.5)})
    gammas = {key: 1.5}
    partner = rate.true_partner(T, 1.5)(np.arange(T))
    true_pairs = Pairing({(key, key): np.stack([np.arange(T), np.round(partner)], axis=1)})
    assert rate.pairing_error(true_pairs, data, gammas) < 0.5
    time_error = rate.pairing_error(time_pairing(data), data, gammas)
    assert time_error == pytest.approx(np.abs(partner - np.arange(T)).mean())
    assert time_error > 5
