"""Time pairing (which trajectories, which steps, which proxy tasks) and the DTW-EM alternation."""

import numpy as np
import pytest

from common.embedding import (
    EmbeddingConfig,
    Pairing,
    ProxyData,
    TrajKey,
    dtw_repair,
    fit_embedding_em,
    fit_embedding_logged,
    paired_states,
    same_pairs,
    time_pairing,
)
from common.embedding.ifs import IFSConfig
from common.embedding.pairing import alignment_error


def toy_data():
    src = {TrajKey(t, c, s): np.full((5, 2), 100 * c + s, float)
           for t in ("reach", "push") for c in (0, 1) for s in (0, 1, 2)}
    tgt = {TrajKey(t, c, s): np.full((4, 3), 100 * c + s, float)
           for t in ("reach", "push", "peg") for c in (0, 1) for s in (0, 1)}
    return ProxyData(src, tgt)


def test_time_pairing_pairs_equal_steps_of_matching_samples():
    data = toy_data()
    pairing = time_pairing(data)
    assert pairing.version == 0
    assert len(pairing.pairs) == 2 * 2 * 2          # tasks × conditions × shared samples
    for (ks, kt), idx in pairing.pairs.items():
        assert ks == kt
        np.testing.assert_array_equal(idx, np.stack([np.arange(4)] * 2, 1))  # shorter T = 4
    xs, xt = paired_states(data, pairing)
    np.testing.assert_array_equal(xs[:, 0], xt[:, 0])   # same condition and sample
    assert xs.shape == (32, 2) and xt.shape == (32, 3)


def test_time_pairing_chooses_proxy_tasks():
    data = toy_data()
    assert data.tasks() == ("push", "reach")          # peg: the source lacks it
    reach = time_pairing(data, "reach")
    assert {ks.task for ks, _ in reach.pairs} == {"reach"}
    both = time_pairing(data, ["reach", "push"])
    assert both.n_pairs == time_pairing(data, "all").n_pairs == 2 * reach.n_pairs
    with pytest.raises(ValueError, match="peg"):
        time_pairing(data, "peg")
    assert data.select("push").tasks() == ("push",)


def test_pairing_checks_shapes_and_data_checks_finiteness():
    with pytest.raises(ValueError):
        Pairing({(TrajKey("a", 0, 0), TrajKey("a", 0, 0)): np.zeros((3, 3), int)})
    with pytest.raises(ValueError):
        ProxyData({TrajKey("a", 0, 0): np.array([[np.nan]])}, {TrajKey("a", 0, 0): np.ones((1, 1))})


def _identity_view_data():
    """Source and target states in one 2-D space: conditions 0 and 1 run the target's path at
    τ^1.8 (DTW's alignment sums about 0.3 of the diagonal's distance), conditions 2 and 3 at the
    source's pace, where only the noise moves DTW off the diagonal (by 2–3% of the distance)."""
    from .synthetic import latent_path

    rng = np.random.default_rng(3)
    tau = np.linspace(0.0, 1.0, 40)
    src, tgt = {}, {}
    for c in range(4):
        key = TrajKey("reach", c, 0)
        src[key] = latent_path(0, c, tau)
        tgt[key] = latent_path(0, c, tau ** (1.8 if c < 2 else 1.0))
        tgt[key] = tgt[key] + 0.05 * rng.normal(size=tgt[key].shape)
    return ProxyData(src, tgt)


def test_dtw_min_gain_keeps_the_alignment_unless_dtw_gains_enough():
    data = _identity_view_data()
    start = time_pairing(data)
    same = lambda x: x  # noqa: E731
    free = dtw_repair(data, start, same, same)
    prior = dtw_repair(data, start, same, same, min_gain=0.2)
    assert prior.version == free.version == 1
    for (ks, kt), idx in prior.pairs.items():
        if ks.condition < 2:     # warped: DTW's alignment, far off the diagonal
            np.testing.assert_array_equal(idx, free.pairs[(ks, kt)])
            assert np.abs(idx[:, 0] - idx[:, 1]).max() > 5
        else:                    # same pace: the time pairs kept, though DTW's differ
            np.testing.assert_array_equal(idx, start.pairs[(ks, kt)])
    assert not same_pairs(free, start)
    assert not same_pairs(prior, free) and same_pairs(prior, prior)
    assert same_pairs(dtw_repair(data, start, same, same, min_gain=0.9), start)
    with pytest.raises(ValueError, match="min_gain"):
        dtw_repair(data, start, same, same, min_gain=1.0)


@pytest.mark.slow
def test_the_shared_em_refits_the_whole_ensemble_from_scratch_on_its_final_pairs():
    """fit_embedding_em, every method's DTW: the pairing is found in the whole ensemble's
    space, and the embedding handed on is a fresh fit (same seeds) on the final pairs; it
    recovers a known warp; a gain no pair clears hands on the time pairing's fit."""
    from .synthetic import two_view_data

    T, warp = 40, {0: 0.6, 1: 1.6, 2: 0.7, 3: 1.5}
    data, _, _ = two_view_data(samples=2, T=T, warp=warp)
    start = time_pairing(data)
    truth = {k: (lambda i, p=warp[k[0].condition]: (T - 1) * (i / (T - 1)) ** (1 / p))
             for k in start.pairs}
    cfg = EmbeddingConfig(members=2, ifs=IFSConfig(hidden=(32, 32), feature_dim=8,
                                                   decoder_hidden=(32,), epochs=60,
                                                   batch_size=64, lr=3e-3))
    fit = fit_embedding_em("ifs", data, start, cfg, seed=0, rounds=1)
    assert fit.pairing.version == 1 and fit.info["members"] == 2
    assert alignment_error(fit.pairing, truth) < 0.6 * alignment_error(start, truth)
    fresh = fit_embedding_logged("ifs", data, fit.pairing, cfg, seed=0)
    plain = fit_embedding_logged("ifs", data, start, cfg, seed=0)
    x = data.source_states()[:9]
    np.testing.assert_array_equal(fit.embedding.f(x), fresh.embedding.f(x))
    assert not np.allclose(fit.embedding.f(x), plain.embedding.f(x))
    in_ensemble = dtw_repair(data, start, plain.embedding.f, plain.embedding.g)
    assert same_pairs(fit.pairing, in_ensemble)    # re-paired in both members' features
    kept = fit_embedding_em("ifs", data, start, cfg, seed=0, rounds=3, min_gain=0.99)
    assert kept.pairing.version == 0
    np.testing.assert_array_equal(kept.embedding.f(x), plain.embedding.f(x))
