"""The plain KL-constrained LQR update, as it was before the fast one (commit 4650ad31): the
η search by ×10 steps and geometric bisection, each try the step-by-step Riccati sweep
(:func:`common.trajopt.riccati.backward`), the step-by-step forward pass and the einsum KL.

A test oracle, readable and slow: :mod:`common.trajopt.lqr` is tested against it
(tests/trajopt/test_lqr_fast.py) and ``benchmarks/lqr_update.py`` times the two.
"""

from __future__ import annotations

import numpy as np

from common.trajopt.dynamics import LinearDynamics
from common.trajopt.lqr import (
    EtaSearch,
    IllConditionedError,
    LQRResult,
    QuadraticCost,
)
from common.trajopt.lqr import _raise_hopeless as raise_hopeless
from common.trajopt.policy import LinearGaussianPolicy
from common.trajopt.riccati import NotPositiveDefiniteError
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
    eta0, delta = eta, del0
    while True:
        C, c = augmented_cost(cost, prev, eta)
        try:
            g = riccati_backward(C, c, dyn.F, dyn.f)
            return LinearGaussianPolicy.from_precision(g.K, g.k, g.inv_pol_covar), eta
        except NotPositiveDefiniteError:
            eta = eta0 + delta
            delta *= 2
            if eta >= max_eta:
                raise_hopeless(cost, dyn, max_eta)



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



def kl_constrained_update(
    cost: QuadraticCost,
    dyn: LinearDynamics,
    prev: LinearGaussianPolicy,
    eta: float,
    target_kl: float,
    search: EtaSearch | None = None,
) -> LQRResult:
    """Search ``η`` (from the last one: ×10 steps until the target is bracketed, then geometric
    bisection) until ``KL(p_new ‖ p_prev)`` lies within ``tol`` of ``target_kl``.

    Returns the accepted update, or when the tries run out the closest one whose KL is below the
    target (else the last). With the bound slack even at ``min_eta``, that update is returned.
    An ``η`` too large for the backward pass (round-off through unstable fitted dynamics leaves
    no positive-definite ``Q_uu``) caps the bracket: the search goes on below it. When no ``η``
    works at all, the update is a zero step: the previous policy, KL 0, ``kept`` set (NaNs in
    the dynamics or the cost still raise :class:`TrajOptError`).
    """
    search = EtaSearch() if search is None else search
    lo, hi = search.min_eta, search.max_eta
    lo_seen = hi_seen = False  # whether lo / hi are measured ηs or just the bracket's ends
    eta = float(np.clip(eta, lo, hi))
    best, result = None, None
    for tries in range(1, search.max_tries + 1):
        try:
            policy, eta_used = backward(cost, dyn, prev, eta, search.del0, search.max_eta)
        except IllConditionedError:
            if not lo_seen:  # no η at all has worked (the pass itself raised η up to the cap)
                return LQRResult(prev, eta, 0.0, target_kl, tries, kept=True)
            hi, hi_seen = eta, True
            eta = np.sqrt(lo * hi)
            continue
        mu, sigma = forward(policy, dyn)
        kl = kl_divergence(mu, sigma, policy, prev)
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
