"""The plain KL-constrained LQR update, as it was before the fast one (commit 4650ad31): the
passes of each η try as they were: the step-by-step Riccati sweep
(:func:`common.trajopt.riccati.backward`), the step-by-step forward pass and the einsum KL; the
η search (×10 steps and geometric bisection, unchanged since) is the product's own.

A test oracle, readable and slow: :mod:`common.trajopt.lqr` is tested against it
(tests/trajopt/test_lqr_fast.py) and ``benchmarks/lqr_update.py`` times the two.
"""

from __future__ import annotations

import numpy as np

from common.trajopt.dynamics import LinearDynamics
from common.trajopt.lqr import (
    EtaSearch,
    LQRResult,
    QuadraticCost,
    raising_eta,
    search_eta,
)
from common.trajopt.policy import LinearGaussianPolicy
from common.trajopt.riccati import backward as riccati_backward


def augmented_cost(
    cost: QuadraticCost, prev: LinearGaussianPolicy, eta: float
) -> tuple[np.ndarray, np.ndarray]:
    """``C/η − log p̄(u|x)`` up to a constant: adds ``[[K̄ᵀP̄K̄, −K̄ᵀP̄], [−P̄K̄, P̄]]`` and
    ``[K̄ᵀP̄k̄; −P̄k̄]`` with ``P̄`` the previous policy's precision."""
    K, P, k = prev.K, prev.inv_pol_covar, prev.k
    KtP = np.swapaxes(K, 1, 2) @ P
    M = np.block([[KtP @ K, -KtP], [-np.swapaxes(KtP, 1, 2), P]])
    v = np.concatenate([np.einsum("txu,tu->tx", KtP, k), -np.einsum("tuv,tv->tu", P, k)], axis=1)
    return cost.Cm / eta + M, cost.cv / eta + v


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
    return raising_eta(lambda e: riccati_backward(*augmented_cost(cost, prev, e), dyn.F, dyn.f),
                       eta, del0, max_eta, cost, dyn)



def forward(policy: LinearGaussianPolicy, dyn: LinearDynamics) -> tuple[np.ndarray, np.ndarray]:
    """State-action marginals ``mu [T, dX+dU]``, ``sigma [T, dX+dU, dX+dU]`` of the policy under
    the fitted dynamics, from the fitted initial-state Gaussian."""
    T, dX, dU = policy.T, policy.dX, policy.dU
    mu, sigma = np.zeros((T, dX + dU)), np.zeros((T, dX + dU, dX + dU))
    mx, Sxx = dyn.x0mu, dyn.x0sigma
    for t in range(T):
        K = policy.K[t]
        SKt = Sxx @ K.T
        sigma[t, :dX, :dX], sigma[t, :dX, dX:] = Sxx, SKt
        sigma[t, dX:, :dX], sigma[t, dX:, dX:] = SKt.T, K @ SKt + policy.pol_covar[t]
        mu[t, :dX], mu[t, dX:] = mx, K @ mx + policy.k[t]
        if t < T - 1:
            Fm = dyn.F[t]
            mx = Fm @ mu[t] + dyn.f[t]
            Sxx = Fm @ sigma[t] @ Fm.T + dyn.dyn_covar[t]
            Sxx = 0.5 * (Sxx + Sxx.T)
    return mu, sigma


def kl_divergence(
    mu: np.ndarray, sigma: np.ndarray, new: LinearGaussianPolicy, old: LinearGaussianPolicy
) -> float:
    """``Σ_t E_{x_t ~ p_new}[KL(p_new(u|x_t) ‖ p_old(u|x_t))]`` from the new marginals."""
    dX, dU = new.dX, new.dU
    mx, Sxx = mu[:, :dX], sigma[:, :dX, :dX]
    P = old.inv_pol_covar
    dK, dk = new.K - old.K, new.k - old.k
    dmean = np.einsum("tux,tx->tu", dK, mx) + dk
    quad = np.einsum("tu,tuv,tv->t", dmean, P, dmean)
    spread = np.einsum("tuv,tvx,txy,tuy->t", P, dK, Sxx, dK)
    trace = np.einsum("tuv,tvu->t", P, new.pol_covar)
    logdet_old = 2 * np.sum(np.log(np.diagonal(old.chol_pol_covar, axis1=1, axis2=2)), axis=1)
    logdet_new = 2 * np.sum(np.log(np.diagonal(new.chol_pol_covar, axis1=1, axis2=2)), axis=1)
    kl = 0.5 * (trace + quad + spread - dU + logdet_old - logdet_new)
    return float(np.sum(np.maximum(kl, 0.0)))



class _PlainPasses:
    """The plain passes of one update, for :func:`common.trajopt.lqr.search_eta`."""

    def __init__(self, cost: QuadraticCost, dyn: LinearDynamics, prev: LinearGaussianPolicy):
        self.cost, self.dyn, self.prev = cost, dyn, prev

    def backward(self, eta: float, del0: float, max_eta: float
                 ) -> tuple[LinearGaussianPolicy, float]:
        return backward(self.cost, self.dyn, self.prev, eta, del0, max_eta)

    def kl(self, policy: LinearGaussianPolicy) -> float:
        return kl_divergence(*forward(policy, self.dyn), policy, self.prev)


def kl_constrained_update(
    cost: QuadraticCost,
    dyn: LinearDynamics,
    prev: LinearGaussianPolicy,
    eta: float,
    target_kl: float,
    search: EtaSearch | None = None,
) -> LQRResult:
    """The update with the plain passes and the product's η search (the search of 4650ad31:
    ×10 steps until bracketed, then geometric bisection)."""
    return search_eta(_PlainPasses(cost, dyn, prev), prev, eta, target_kl,
                      EtaSearch() if search is None else search)
