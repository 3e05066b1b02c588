"""Minibatch Adam over paired data, returning frozen per-epoch logs (the paper trains f, g and
the decoders end to end with Adam; direct mapping reuses the same loop).

The loop is written for small networks on a CPU, where per-step overheads dominate: the rows
are permuted once per epoch and the minibatches are contiguous slices of the permuted tensors,
Adam is torch's fused kernel, gradients are dropped (``set_to_none``) rather than zeroed, and
the epoch's loss terms are summed as tensors and read once per epoch (no per-step sync to
Python floats). A batch as large as the data (full batch) skips the permutation altogether.
An optional early stop holds out a seeded share of the rows and ends training once their loss
stops improving (``AdamSchedule.holdout``; off by default).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import torch

LossTerms = Callable[..., Mapping[str, torch.Tensor]]
"""``loss_terms(*batch)`` gets one minibatch slice of each data tensor (same rows) and returns
each loss term's batch mean."""


@dataclass(frozen=True)
class EpochLog:
    """Mean losses over one epoch's minibatches. `terms` are unweighted; `loss` is the weighted
    total that was minimised. `held_out` is the weighted loss on the held-out rows when the
    early stop evaluated it after this epoch (None otherwise)."""

    epoch: int
    loss: float
    terms: Mapping[str, float]
    held_out: float | None = None


@dataclass(frozen=True)
class AdamSchedule:
    """How long and how fast to train, and when to stop early.

    epochs: most passes over the training rows. batch_size: rows per Adam step (≥ the rows:
        full batch, one step per epoch). lr: Adam's learning rate.
    holdout: share of the rows, in [0, 1), held out (drawn with the training generator) to
        decide an early stop; 0 (the default) trains every epoch on all rows.
    eval_every: with a holdout, epochs between two evaluations of the held-out loss.
    patience: with a holdout, evaluations in a row without a relative improvement of more
        than `tol` over the best held-out loss so far after which training stops.
    tol: relative improvement of the held-out loss that counts as progress.
    """

    epochs: int
    batch_size: int
    lr: float
    holdout: float = 0.0
    eval_every: int = 5
    patience: int = 3
    tol: float = 1e-3

    def __post_init__(self) -> None:
        if self.epochs < 0 or self.batch_size < 1 or not self.lr > 0:
            raise ValueError(f"need epochs >= 0, batch_size >= 1, lr > 0: {self}")
        if not 0.0 <= self.holdout < 1.0:
            raise ValueError(f"holdout must be in [0, 1), got {self.holdout}")
        if self.eval_every < 1 or self.patience < 1 or not self.tol >= 0:
            raise ValueError(f"need eval_every >= 1, patience >= 1, tol >= 0: {self}")


def mlp_train_forward(weights: Sequence[torch.Tensor], biases: Sequence[torch.Tensor],
                      x: torch.Tensor) -> torch.Tensor:
    """The training loops' MLP forward: :func:`common.embedding.maps.mlp_forward`'s maths with
    each bias folded into its GEMM (addmm) and the ReLU in place, fewer kernels per step."""
    h = x
    last = len(weights) - 1
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        h = torch.addmm(b, h, w)
        if i < last:
            h = torch.relu_(h)
    return h


def mean_sq_dist(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Mean over rows of ‖a − b‖² (one fused kernel and backward, no temporaries)."""
    return torch.nn.functional.mse_loss(a, b, reduction="sum") / len(a)


def _weighted(terms: Mapping[str, torch.Tensor], weights: Mapping[str, float]) -> torch.Tensor:
    """Σ_k weights[k]·terms[k], without the multiplications by 1 (the same floats, fewer
    autograd nodes)."""
    total = None
    for k, v in terms.items():
        w = weights[k]
        part = v if w == 1.0 else w * v
        total = part if total is None else total + part
    if total is None:
        raise ValueError("loss_terms returned no terms")
    return total


def split_holdout(n: int, share: float, generator: torch.Generator
                  ) -> tuple[torch.Tensor, torch.Tensor]:
    """(training rows, held-out rows) of range(n): round(share·n) rows drawn with `generator`,
    at least one on each side once share > 0."""
    if share <= 0.0:
        return torch.arange(n), torch.arange(0)
    if n < 2:
        raise ValueError(f"a holdout needs at least 2 rows, got {n}")
    k = min(max(1, round(share * n)), n - 1)
    order = torch.randperm(n, generator=generator)
    return order[k:].sort().values, order[:k].sort().values


class _EarlyStop:
    """Best held-out loss so far and the evaluations since it improved by more than tol."""

    def __init__(self, schedule: AdamSchedule) -> None:
        self.schedule, self.best, self.stale = schedule, math.inf, 0

    def offer(self, value: float) -> bool:
        """Record one evaluation; True when training should stop."""
        if not math.isfinite(value):
            return True
        if value < self.best * (1.0 - self.schedule.tol) or self.best == math.inf:
            self.best, self.stale = min(value, self.best), 0
        else:
            self.stale += 1
        return self.stale >= self.schedule.patience


def train_adam(params: Sequence[torch.Tensor], loss_terms: LossTerms,
               weights: Mapping[str, float], data: Sequence[torch.Tensor],
               schedule: AdamSchedule, generator: torch.Generator) -> list[EpochLog]:
    """Minimise Σ_k weights[k]·loss_terms(*batch)[k] over shuffled minibatches of the rows of
    `data` (tensors with the same first dimension); one EpochLog per epoch run, fewer than
    `schedule.epochs` when the early stop ends training."""
    n = len(data[0])
    if any(len(t) != n for t in data):
        raise ValueError(f"data tensors have different row counts: {[len(t) for t in data]}")
    train_rows, held_rows = split_holdout(n, schedule.holdout, generator)
    if len(held_rows):
        held = [t[held_rows] for t in data]
        data = [t[train_rows] for t in data]
        n = len(train_rows)
    stop = _EarlyStop(schedule)
    opt = torch.optim.Adam(params, lr=schedule.lr, fused=True)
    names: list[str] = []
    logs = []
    for epoch in range(schedule.epochs):
        if schedule.batch_size >= n:
            shuffled = data  # one full batch: its mean does not depend on the order
        else:
            order = torch.randperm(n, generator=generator)
            shuffled = [t[order] for t in data]
        sums = None
        batches = 0
        for start in range(0, n, schedule.batch_size):
            terms = loss_terms(*(t[start:start + schedule.batch_size] for t in shuffled))
            loss = _weighted(terms, weights)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            with torch.no_grad():
                row = torch.stack([loss, *terms.values()])
                if sums is None:
                    names, sums = list(terms), torch.zeros(len(row), dtype=torch.float64)
                sums.add_(row)
            batches += 1
        means = (sums / batches).tolist() if sums is not None else []
        held_out = None
        if len(held_rows) and ((epoch + 1) % schedule.eval_every == 0
                               or epoch + 1 == schedule.epochs):
            with torch.no_grad():
                held_out = float(_weighted(loss_terms(*held), weights))
        logs.append(EpochLog(epoch, means[0] if means else math.nan,
                             dict(zip(names, means[1:], strict=True)), held_out))
        if held_out is not None and stop.offer(held_out):
            break
    return logs
