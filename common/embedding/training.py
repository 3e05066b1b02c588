"""Minibatch Adam over paired data, returning frozen per-epoch logs (the paper trains f, g and
the decoders end to end with Adam; direct mapping reuses the same loop)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import torch

LossTerms = Callable[[torch.Tensor], Mapping[str, torch.Tensor]]


@dataclass(frozen=True)
class EpochLog:
    """Mean losses over one epoch's minibatches. `terms` are unweighted; `loss` is the weighted
    total that was minimised."""

    epoch: int
    loss: float
    terms: Mapping[str, float]


@dataclass(frozen=True)
class AdamSchedule:
    """How long and how fast to train."""

    epochs: int
    batch_size: int
    lr: float


def train_adam(params: Sequence[torch.Tensor], loss_terms: LossTerms,
               weights: Mapping[str, float], n: int, schedule: AdamSchedule,
               generator: torch.Generator) -> list[EpochLog]:
    """Minimise Σ_k weights[k]·loss_terms(batch)[k] over shuffled minibatches of range(n).

    `loss_terms(idx)` gets a LongTensor of row indices and returns each term's batch mean.
    """
    opt = torch.optim.Adam(params, lr=schedule.lr)
    logs = []
    for epoch in range(schedule.epochs):
        order = torch.randperm(n, generator=generator)
        sums: dict[str, float] = {}
        total, batches = 0.0, 0
        for start in range(0, n, schedule.batch_size):
            terms = loss_terms(order[start:start + schedule.batch_size])
            loss = sum(weights[k] * v for k, v in terms.items())
            opt.zero_grad()
            loss.backward()
            opt.step()
            for k, v in terms.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            total += float(loss.detach())
            batches += 1
        logs.append(EpochLog(epoch, total / batches,
                             {k: v / batches for k, v in sums.items()}))
    return logs
