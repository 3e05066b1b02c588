"""The KL-constrained LQR update of a linear-Gaussian policy (Levine & Abbeel 2014; GPS's
``TrajOptLQRPython``), split into its parts.

``min_p E_p[cost]  s.t.  KL(p ‖ p̄) ≤ ε`` has the Lagrangian dual in ``η``: for a fixed ``η`` the
minimiser is the LQR solution of the augmented cost ``C/η − log p̄(u|x)`` (:func:`augmented_cost`,
:func:`backward`); :func:`forward` gives the new state-action marginals, :func:`kl_divergence`
the KL they imply, and :func:`kl_constrained_update` searches ``η`` until the KL hits ``ε``.
:func:`expected_cost` and :func:`adapt_step_mult` serve the step-size adaptation.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from common.costs import CostExpansion
from common.trajectory import Trajectory
from common.trajopt.dynamics import LinearDynamics
from common.trajopt.policy import LinearGaussianPolicy
from common.trajopt.riccati import (
    Gains,
    NotPositiveDefiniteError,
    backward_homogeneous,
    homogeneous_cost,
    homogeneous_dynamics,
)


class TrajOptError(RuntimeError):
    """The LQR update cannot produce a valid policy (NaN dynamics, hopeless conditioning)."""


class IllConditionedError(TrajOptError):
    """No ``η`` up to the largest leaves ``Q_uu`` positive definite although the dynamics and the
    cost are finite: round-off grown backward through unstable fitted dynamics."""


@dataclass(frozen=True, eq=False)
class QuadraticCost:
    """The cost as ``½ zᵀCm z + cvᵀz + cc`` per step, ``z = [x; u]`` in absolute coordinates:
    ``Cm [T, dX+dU, dX+dU]``, ``cv [T, dX+dU]``, ``cc [T]``."""

    Cm: np.ndarray
    cv: np.ndarray
    cc: np.ndarray

    @staticmethod
    def from_expansion(traj: Trajectory, exp: CostExpansion) -> QuadraticCost:
        """Re-centre one sample's expansion (taken at its own ``z_t``) at the origin."""
        Cm = np.block([[exp.lxx, np.swapaxes(exp.lux, 1, 2)], [exp.lux, exp.luu]])
        Cm = 0.5 * (Cm + np.swapaxes(Cm, 1, 2))
        z = np.concatenate([traj.X, traj.U], axis=1)
        g = np.concatenate([exp.lx, exp.lu], axis=1)
        Cz = np.einsum("tij,tj->ti", Cm, z)
        cv = g - Cz
        cc = exp.l - np.sum(g * z, axis=1) + 0.5 * np.sum(z * Cz, axis=1)
        return QuadraticCost(Cm, cv, cc)

    @staticmethod
    def average(trajs: Sequence[Trajectory], exps: Sequence[CostExpansion]) -> QuadraticCost:
        """The mean over samples of their re-centred expansions."""
        parts = [QuadraticCost.from_expansion(tr, e) for tr, e in zip(trajs, exps, strict=True)]
        return QuadraticCost(np.mean([p.Cm for p in parts], axis=0),
                             np.mean([p.cv for p in parts], axis=0),
                             np.mean([p.cc for p in parts], axis=0))


def augmentation(prev: LinearGaussianPolicy) -> tuple[np.ndarray, np.ndarray]:
    """``M, v`` of ``−log p̄(u|x)`` up to a constant: ``[[K̄ᵀP̄K̄, −K̄ᵀP̄], [−P̄K̄, P̄]]`` and
    ``[K̄ᵀP̄k̄; −P̄k̄]`` with ``P̄`` the previous policy's precision (independent of ``η``)."""
    K, P, k = prev.K, prev.inv_pol_covar, prev.k
    KtP = np.swapaxes(K, 1, 2) @ P
    M = np.block([[KtP @ K, -KtP], [-np.swapaxes(KtP, 1, 2), P]])
    v = np.concatenate([np.einsum("txu,tu->tx", KtP, k), -np.einsum("tuv,tv->tu", P, k)], axis=1)
    return M, v


def augmented_cost(
    cost: QuadraticCost, prev: LinearGaussianPolicy, eta: float
) -> tuple[np.ndarray, np.ndarray]:
    """``C/η − log p̄(u|x)`` up to a constant: ``C/η + M`` and ``c/η + v`` (:func:`augmentation`)."""
    M, v = augmentation(prev)
    return cost.Cm / eta + M, cost.cv / eta + v


class _Update:
    """What every backward pass of one update shares, built once: the cost and the
    augmentation in homogeneous form (``C̃(η) = C̃/η + M̃``) and the homogeneous dynamics."""

    def __init__(self, cost: QuadraticCost, dyn: LinearDynamics, prev: LinearGaussianPolicy):
        dX = dyn.dX
        self.cost, self.dyn, self.prev = cost, dyn, prev
        self.Ch = homogeneous_cost(cost.Cm, cost.cv, dX)
        self.Mh = homogeneous_cost(*augmentation(prev), dX)
        self.Fh = homogeneous_dynamics(dyn.F, dyn.f)

    def backward(
        self, eta: float, del0: float, max_eta: float
    ) -> tuple[LinearGaussianPolicy, float]:
        """:func:`backward` on the shared parts (the pass with ``C̃/η + M̃``)."""
        return raising_eta(lambda e: backward_homogeneous(self.Ch / e + self.Mh, self.Fh),
                           eta, del0, max_eta, self.cost, self.dyn)

    def kl(self, policy: LinearGaussianPolicy) -> float:
        """The KL of ``policy`` from the previous one under the fitted dynamics."""
        return kl_divergence(*forward(policy, self.dyn), policy, self.prev)


def raising_eta(solve: Callable[[float], Gains], eta: float, del0: float, max_eta: float,
                cost: QuadraticCost, dyn: LinearDynamics) -> tuple[LinearGaussianPolicy, float]:
    """``solve(η)`` as a policy, ``η`` raised (``η0 + δ``, ``δ`` doubling from ``del0``) while
    ``Q_uu`` is not positive definite; at ``η ≥ max_eta`` :class:`TrajOptError` (what the
    backward pass of any implementation shares)."""
    eta0, delta = eta, del0
    while True:
        try:
            g = solve(eta)
            return LinearGaussianPolicy.from_precision(g.K, g.k, g.inv_pol_covar), eta
        except NotPositiveDefiniteError:
            eta = eta0 + delta
            delta *= 2
            if eta >= max_eta:
                _raise_hopeless(cost, dyn, max_eta)


def backward(
    cost: QuadraticCost,
    dyn: LinearDynamics,
    prev: LinearGaussianPolicy,
    eta: float,
    del0: float = 1e-4,
    max_eta: float = 1e16,
) -> tuple[LinearGaussianPolicy, float]:
    """The new policy for dual variable ``η``, and the ``η`` actually used.

    If ``Q_uu`` is not positive definite, ``η`` grows (``η0 + δ``, ``δ`` doubling from ``del0``)
    and the pass restarts; at ``η ≥ max_eta`` it raises :class:`TrajOptError`.
    """
    return _Update(cost, dyn, prev).backward(eta, del0, max_eta)


def _raise_hopeless(cost: QuadraticCost, dyn: LinearDynamics, max_eta: float) -> None:
    if dyn.has_nan():
        raise TrajOptError("NaNs or infs in the fitted dynamics: check the samples")
    if not all(np.all(np.isfinite(a)) for a in (cost.Cm, cost.cv, cost.cc)):
        raise TrajOptError("NaNs or infs in the cost model: check the cost expansion")
    raise IllConditionedError(f"no positive-definite Q_uu even for eta >= {max_eta:g}: check "
                              "that the dynamics and the cost are reasonably well conditioned")


def forward(policy: LinearGaussianPolicy, dyn: LinearDynamics) -> tuple[np.ndarray, np.ndarray]:
    """State-action marginals ``mu [T, dX+dU]``, ``sigma [T, dX+dU, dX+dU]`` of the policy under
    the fitted dynamics, from the fitted initial-state Gaussian.

    Only the state's moments are propagated step by step, through the closed loop
    ``x' = (F_x + F_u K) x + F_u k + f`` with noise ``F_u Σ F_uᵀ + Σ^dyn`` (all built at once);
    the actions' moments follow from them for every step together.
    """
    T, dX = policy.T, policy.dX
    K, k = policy.K, policy.k
    Fx, Fu = dyn.F[:, :, :dX], dyn.F[:, :, dX:]
    A = Fx + Fu @ K
    b = (Fu @ k[:, :, None])[:, :, 0] + dyn.f
    W = Fu @ policy.pol_covar @ np.swapaxes(Fu, 1, 2) + dyn.dyn_covar
    # X̃ = [[Σx, μx], [0, 1]] moves as X̃' = [[A, b], [0, 1]] X̃ [[Aᵀ, 0], [0, 1]] + [[W, 0], [0, 0]]
    Ah, AhT = np.zeros((T, dX + 1, dX + 1)), np.zeros((T, dX + 1, dX + 1))
    Ah[:, :dX, :dX], Ah[:, :dX, dX], Ah[:, dX, dX] = A, b, 1.0
    AhT[:, :dX, :dX], AhT[:, dX, dX] = np.swapaxes(A, 1, 2), 1.0
    Wh = np.zeros((T, dX + 1, dX + 1))
    Wh[:, :dX, :dX] = W
    Xh = np.zeros((T, dX + 1, dX + 1))
    X = Xh[0]  # a view: filled in place
    X[:dX, :dX], X[:dX, dX], X[dX, dX] = dyn.x0sigma, dyn.x0mu, 1.0
    for t in range(T - 1):
        X = Xh[t + 1] = Ah[t] @ X @ AhT[t] + Wh[t]
    Sxx, mx = 0.5 * (Xh[:, :dX, :dX] + np.swapaxes(Xh[:, :dX, :dX], 1, 2)), Xh[:, :dX, dX]
    SKt = Sxx @ np.swapaxes(K, 1, 2)
    sigma = np.block([[Sxx, SKt], [np.swapaxes(SKt, 1, 2), K @ SKt + policy.pol_covar]])
    mu = np.concatenate([mx, (K @ mx[:, :, None])[:, :, 0] + k], axis=1)
    return mu, sigma


def kl_divergence(
    mu: np.ndarray, sigma: np.ndarray, new: LinearGaussianPolicy, old: LinearGaussianPolicy
) -> float:
    """``Σ_t E_{x_t ~ p_new}[KL(p_new(u|x_t) ‖ p_old(u|x_t))]`` from the new marginals."""
    dX, dU = new.dX, new.dU
    mx, Sxx = mu[:, :dX], sigma[:, :dX, :dX]
    P = old.inv_pol_covar
    dK, dk = new.K - old.K, new.k - old.k
    dmean = (dK @ mx[:, :, None])[:, :, 0] + dk
    quad = np.sum(dmean * (P @ dmean[:, :, None])[:, :, 0], axis=1)
    spread = np.sum((P @ dK @ Sxx) * dK, axis=(1, 2))
    trace = np.einsum("tuv,tvu->t", P, new.pol_covar)
    logdet_old = 2 * np.sum(np.log(np.diagonal(old.chol_pol_covar, axis1=1, axis2=2)), axis=1)
    logdet_new = 2 * np.sum(np.log(np.diagonal(new.chol_pol_covar, axis1=1, axis2=2)), axis=1)
    kl = 0.5 * (trace + quad + spread - dU + logdet_old - logdet_new)
    return float(np.sum(np.maximum(kl, 0.0)))


def expected_cost(cost: QuadraticCost, mu: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Expected cost per step ``[T]`` of a Gaussian over ``z`` under the quadratic model
    (GPS's Laplace estimate)."""
    return (cost.cc + 0.5 * np.einsum("tij,tij->t", sigma, cost.Cm)
            + 0.5 * np.einsum("ti,tij,tj->t", mu, cost.Cm, mu) + np.sum(mu * cost.cv, axis=1))


@dataclass(frozen=True)
class EtaSearch:
    """Settings of the search over the dual variable.

    Attributes:
        min_eta, max_eta: the bracket.
        max_tries: backward passes at most per update.
        tol: accept when ``|KL − ε| < tol·ε``.
        del0: first increment of ``η`` when ``Q_uu`` is not positive definite.
    """

    min_eta: float = 1e-8
    max_eta: float = 1e16
    max_tries: int = 50
    tol: float = 0.1
    del0: float = 1e-4


@dataclass(frozen=True, eq=False)
class LQRResult:
    """One KL-constrained update: the policy, its ``η``, the achieved and target KL, the
    number of backward passes it took, and whether it ``kept`` the previous policy because no
    ``η`` was usable."""

    policy: LinearGaussianPolicy
    eta: float
    kl: float
    target_kl: float
    tries: int
    kept: bool = False


def kl_constrained_update(
    cost: QuadraticCost,
    dyn: LinearDynamics,
    prev: LinearGaussianPolicy,
    eta: float,
    target_kl: float,
    search: EtaSearch = EtaSearch(),
) -> LQRResult:
    """Search ``η`` (from the last one: ×10 steps until the target is bracketed, then geometric
    bisection) until ``KL(p_new ‖ p_prev)`` lies within ``tol`` of ``target_kl``.

    Returns the accepted update, or when the tries run out the closest one whose KL is below the
    target (else the last). With the bound slack even at ``min_eta``, that update is returned.
    An ``η`` too large for the backward pass (round-off through unstable fitted dynamics leaves
    no positive-definite ``Q_uu``) caps the bracket: the search goes on below it. When no ``η``
    works at all, the update is a zero step: the previous policy, KL 0, ``kept`` set (NaNs in
    the dynamics or the cost still raise :class:`TrajOptError`).

    A search that met the same tolerance in half the tries (a power law of KL in ``η``, then
    the secant) learned button's transfer worse on 15 tuning seeds (docs/results/eta-search):
    the tolerance does not make all accepted ``η`` alike.
    """
    return search_eta(_Update(cost, dyn, prev), prev, eta, target_kl, search)


class Passes(Protocol):
    """What the η search needs of one update: a backward pass for an ``η`` (the policy and the
    ``η`` used, raising :class:`IllConditionedError` when none up to the cap works) and the KL
    of a policy from the previous one."""

    def backward(self, eta: float, del0: float, max_eta: float
                 ) -> tuple[LinearGaussianPolicy, float]: ...

    def kl(self, policy: LinearGaussianPolicy) -> float: ...


def search_eta(passes: Passes, prev: LinearGaussianPolicy, eta: float, target_kl: float,
               search: EtaSearch = EtaSearch()) -> LQRResult:
    """The search of :func:`kl_constrained_update` on any implementation of its passes (the
    plain step-by-step ones are the tests' oracle)."""
    lo, hi = search.min_eta, search.max_eta
    lo_seen = hi_seen = False  # whether lo / hi are measured ηs or just the bracket's ends
    eta = float(np.clip(eta, lo, hi))
    best, result = None, None
    for tries in range(1, search.max_tries + 1):
        try:
            policy, eta_used = passes.backward(eta, search.del0, search.max_eta)
        except IllConditionedError:
            if not lo_seen:  # no η at all has worked (the pass itself raised η up to the cap)
                return LQRResult(prev, eta, 0.0, target_kl, tries, kept=True)
            hi, hi_seen = eta, True
            eta = np.sqrt(lo * hi)
            continue
        kl = passes.kl(policy)
        result = LQRResult(policy, eta_used, kl, target_kl, tries)
        if abs(kl - target_kl) < search.tol * target_kl:
            return result
        if eta_used > eta:  # smaller ηs have no positive-definite solution
            lo, lo_seen = eta_used, True
        if kl < target_kl:
            if best is None or kl > best.kl:
                best = result
            if eta_used <= lo:  # the bound is slack at the smallest usable η
                return result
            hi, hi_seen = eta_used, True
            eta = np.sqrt(lo * hi) if lo_seen else max(0.1 * hi, lo)
        else:
            if eta_used >= hi:
                break
            lo, lo_seen = eta_used, True
            eta = np.sqrt(lo * hi) if hi_seen else min(10.0 * lo, hi)
    return best if best is not None else result


def adapt_step_mult(
    step_mult: float, predicted: float, actual: float, min_mult: float = 0.01,
    max_mult: float = 10.0,
) -> float:
    """New step multiplier from the predicted and actual improvement of the last update:
    the KL that maximises a quadratic model of the improvement (GPS's ``_stepadjust``)."""
    mult = predicted / (2.0 * max(1e-4, predicted - actual))
    mult = min(5.0, max(0.1, mult))
    return min(max_mult, max(min_mult, mult * step_mult))
