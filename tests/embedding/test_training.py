"""The Adam loop: its minibatches are the rows of one seeded permutation per epoch, a full batch
is one step on all rows, the optional early stop ends training on a seeded held-out share, and
a fit that stopped early is handed on like any other (EM, ensemble, logs, info)."""

import math

import pytest
import torch

from common.embedding import EmbeddingConfig, fit_embedding_em, fit_embedding_logged
from common.embedding.ifs import IFSConfig
from common.embedding.training import AdamSchedule, split_holdout, train_adam

from .synthetic import two_view_data

SMALL = dict(hidden=(16,), feature_dim=4, decoder_hidden=(16,), batch_size=64, lr=3e-3)


def _linear_problem(n: int = 200, seed: int = 0):
    """y = x A + noise, fitted by a linear map: the loss plateaus at the noise floor."""
    gen = torch.Generator().manual_seed(seed)
    x = torch.randn(n, 3, generator=gen)
    y = x @ torch.randn(3, 2, generator=gen) + 0.1 * torch.randn(n, 2, generator=gen)
    w = torch.zeros(3, 2, requires_grad=True)

    def terms(xb: torch.Tensor, yb: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"mse": ((xb @ w - yb) ** 2).sum(-1).mean()}
    return w, terms, (x, y)


def test_batches_are_slices_of_one_permutation_per_epoch():
    rows = torch.arange(10, dtype=torch.float32)[:, None]
    seen: list[list[int]] = []
    p = torch.zeros(1, requires_grad=True)

    def terms(r: torch.Tensor) -> dict[str, torch.Tensor]:
        seen.append(r[:, 0].long().tolist())
        return {"x": (p * r).mean() ** 2}
    train_adam([p], terms, {"x": 1.0}, (rows,), AdamSchedule(2, 4, 0.1),
               torch.Generator().manual_seed(3))
    ref = torch.Generator().manual_seed(3)
    expected = []
    for _ in range(2):
        order = torch.randperm(10, generator=ref).tolist()
        expected += [order[0:4], order[4:8], order[8:10]]
    assert seen == expected


def test_full_batch_is_one_step_per_epoch_on_all_rows():
    w, terms, data = _linear_problem()
    calls: list[int] = []

    def counted(xb, yb):
        calls.append(len(xb))
        return terms(xb, yb)
    logs = train_adam([w], counted, {"mse": 1.0}, data, AdamSchedule(300, 10_000, 0.05),
                      torch.Generator().manual_seed(0))
    assert calls == [200] * 300 and len(logs) == 300
    assert logs[-1].loss < 0.05 < logs[0].loss


def test_epoch_logs_are_the_mean_of_the_steps_terms():
    w, terms, data = _linear_problem()
    logs = train_adam([w], terms, {"mse": 2.0}, data, AdamSchedule(3, 64, 0.01),
                      torch.Generator().manual_seed(0))
    assert [lg.epoch for lg in logs] == [0, 1, 2]
    assert all(lg.held_out is None for lg in logs)
    for lg in logs:
        assert lg.loss == pytest.approx(2.0 * lg.terms["mse"], rel=1e-6)


def test_early_stop_ends_on_the_held_out_plateau_and_logs_it():
    w, terms, data = _linear_problem()
    sched = AdamSchedule(400, 32, 0.05, holdout=0.2, eval_every=5, patience=2, tol=1e-2)
    logs = train_adam([w], terms, {"mse": 1.0}, data, sched, torch.Generator().manual_seed(0))
    assert 10 <= len(logs) < 400
    evaluated = [lg for lg in logs if lg.held_out is not None]
    assert [lg.epoch + 1 for lg in evaluated] == list(range(5, len(logs) + 1, 5))
    assert logs[-1].held_out is not None          # it stopped at an evaluation
    assert evaluated[-1].held_out < 0.1 < logs[0].loss
    # the same seed draws the same held-out rows and stops at the same epoch
    w2, terms2, data2 = _linear_problem()
    again = train_adam([w2], terms2, {"mse": 1.0}, data2, sched,
                       torch.Generator().manual_seed(0))
    assert len(again) == len(logs) and torch.equal(w, w2)


def test_split_holdout_is_seeded_disjoint_and_whole():
    train, held = split_holdout(50, 0.2, torch.Generator().manual_seed(1))
    assert len(held) == 10 and len(train) == 40
    assert sorted(torch.cat([train, held]).tolist()) == list(range(50))
    assert torch.equal(held, split_holdout(50, 0.2, torch.Generator().manual_seed(1))[1])
    assert len(split_holdout(3, 0.01, torch.Generator())[1]) == 1  # at least one row
    train, held = split_holdout(7, 0.0, torch.Generator())
    assert len(held) == 0 and train.tolist() == list(range(7))


@pytest.mark.parametrize("bad", [dict(holdout=1.0), dict(holdout=-0.1), dict(patience=0),
                                 dict(eval_every=0), dict(tol=-1.0), dict(batch_size=0),
                                 dict(lr=0.0), dict(lr=math.nan)])
def test_bad_schedules_are_refused(bad):
    with pytest.raises(ValueError):
        AdamSchedule(**{"epochs": 5, "batch_size": 8, "lr": 1e-3, **bad})


def test_rows_must_match():
    with pytest.raises(ValueError, match="row counts"):
        train_adam([torch.zeros(1, requires_grad=True)], lambda a, b: {}, {},
                   (torch.zeros(3, 1), torch.zeros(4, 1)), AdamSchedule(1, 2, 1e-3),
                   torch.Generator())


def test_an_ifs_fit_that_stops_early_goes_through_em_and_ensembles():
    data, _, _ = two_view_data(samples=1)
    ifs = IFSConfig(epochs=300, holdout=0.2, eval_every=2, patience=1, tol=0.1, **SMALL)
    cfg = EmbeddingConfig(ifs=ifs, members=2)
    fit = fit_embedding_em("ifs", data, config=cfg, seed=0, rounds=1)
    assert 2 <= len(fit.logs) < 300 and fit.info["epochs_run"] == len(fit.logs)
    assert math.isfinite(fit.info["final_loss"]) and fit.info["members"] == 2
    xs = data.source_states()[:5]
    assert fit.embedding.f(xs).shape == (5, 2 * ifs.feature_dim)
    off = fit_embedding_logged("ifs", data, config=EmbeddingConfig(
        ifs=IFSConfig(epochs=3, **SMALL)), seed=0)
    assert len(off.logs) == 3 and all(lg.held_out is None for lg in off.logs)
