"""The finite-horizon LQR backward sweep on a time-varying quadratic model (arrays only).

One sweep solves ``min Σ_t ½ zᵀC_t z + c_tᵀz`` with ``z_t = [x_t; u_t]`` under the linear dynamics
``x_{t+1} = F_t z_t + f_t``. Both the KL-constrained update (:mod:`common.trajopt.lqr`, which
augments ``C, c`` first) and the double-integrator initialisation (:mod:`common.trajopt.policy`)
use it, so the Riccati recursion lives in exactly one place. Names follow the GPS code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class NotPositiveDefiniteError(np.linalg.LinAlgError):
    """``Q_uu`` at step ``t`` is not positive definite (the sweep cannot go on)."""

    def __init__(self, t: int) -> None:
        super().__init__(f"Q_uu is not positive definite at step {t}")
        self.t = t


@dataclass(frozen=True)
class Gains:
    """The sweep's controller: ``u = K x + k`` with precision ``inv_pol_covar = Q_uu``.

    Attributes:
        K: feedback gains ``[T, dU, dX]``.
        k: open-loop terms ``[T, dU]``.
        inv_pol_covar: ``Q_uu`` per step ``[T, dU, dU]``, the new policy's precision.
        Vxx, vx: value function per step ``[T, dX, dX]``, ``[T, dX]`` (quadratic, linear part).
    """

    K: np.ndarray
    k: np.ndarray
    inv_pol_covar: np.ndarray
    Vxx: np.ndarray
    vx: np.ndarray


def q_function(
    C: np.ndarray, c: np.ndarray, F: np.ndarray, f: np.ndarray, Vxx: np.ndarray, vx: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic ``Q`` and linear ``q`` of the Q-function at one step (symmetrised)."""
    FtV = F.T @ Vxx
    Q = C + FtV @ F
    q = c + F.T @ vx + FtV @ f
    return 0.5 * (Q + Q.T), q


def gains_from_q(Q: np.ndarray, q: np.ndarray, dX: int, t: int) -> tuple[np.ndarray, np.ndarray]:
    """``K = −Q_uu⁻¹Q_ux`` and ``k = −Q_uu⁻¹q_u``; raises if ``Q_uu`` is not PD."""
    Quu = Q[dX:, dX:]
    try:
        L = np.linalg.cholesky(Quu)  # the positive-definiteness test
    except np.linalg.LinAlgError:
        raise NotPositiveDefiniteError(t) from None
    if not np.all(np.isfinite(L)):
        raise NotPositiveDefiniteError(t)
    rhs = np.concatenate([Q[dX:, :dX], q[dX:, None]], axis=1)
    sol = -np.linalg.solve(Quu, rhs)
    return sol[:, :dX], sol[:, dX]


def value_from_q(
    Q: np.ndarray, q: np.ndarray, K: np.ndarray, k: np.ndarray, dX: int
) -> tuple[np.ndarray, np.ndarray]:
    """Value function ``V = Q_xx + Q_xu K``, ``v = q_x + Q_xu k`` after the action is chosen."""
    Qxu = Q[:dX, dX:]
    Vxx = Q[:dX, :dX] + Qxu @ K
    return 0.5 * (Vxx + Vxx.T), q[:dX] + Qxu @ k


def backward(C: np.ndarray, c: np.ndarray, F: np.ndarray, f: np.ndarray) -> Gains:
    """Solve the LQR from ``t = T−1`` down to 0.

    Args:
        C, c: cost per step, ``[T, dX+dU, dX+dU]`` and ``[T, dX+dU]``.
        F, f: dynamics per step, ``[T, dX, dX+dU]`` and ``[T, dX]`` (step ``T−1`` unused).

    Raises:
        NotPositiveDefiniteError: at the first step whose ``Q_uu`` is not positive definite.
    """
    T, dX = f.shape
    dU = C.shape[1] - dX
    K, k = np.zeros((T, dU, dX)), np.zeros((T, dU))
    Quu, Vxx_all, vx_all = np.zeros((T, dU, dU)), np.zeros((T, dX, dX)), np.zeros((T, dX))
    Vxx, vx = np.zeros((dX, dX)), np.zeros(dX)
    for t in range(T - 1, -1, -1):
        if t == T - 1:
            Q, q = 0.5 * (C[t] + C[t].T), c[t]
        else:
            Q, q = q_function(C[t], c[t], F[t], f[t], Vxx, vx)
        K[t], k[t] = gains_from_q(Q, q, dX, t)
        Vxx, vx = value_from_q(Q, q, K[t], k[t], dX)
        Quu[t], Vxx_all[t], vx_all[t] = Q[dX:, dX:], Vxx, vx
    return Gains(K, k, Quu, Vxx_all, vx_all)


def homogeneous_cost(C: np.ndarray, c: np.ndarray, dX: int) -> np.ndarray:
    """``C, c`` as one matrix ``[T, n+1, n+1]`` over ``z̃ = [x; 1; u]`` (``n = dX+dU``), so that
    ``½ z̃ᵀC̃z̃ = ½ zᵀCz + cᵀz``: the linear term rides in the row and column of the constant."""
    T, n = c.shape
    Ch = np.zeros((T, n + 1, n + 1))
    idx = np.r_[0:dX, dX + 1:n + 1]  # where z's entries go in z̃
    Ch[:, idx[:, None], idx[None, :]] = C
    Ch[:, dX, idx] = c
    Ch[:, idx, dX] = c
    return Ch


def homogeneous_dynamics(F: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``F, f`` as one map ``[T, dX+1, n+1]`` from ``z̃ = [x; 1; u]`` to ``x̃' = [x'; 1]``."""
    T, dX, n = F.shape
    Fh = np.zeros((T, dX + 1, n + 1))
    Fh[:, :dX, :dX], Fh[:, :dX, dX], Fh[:, :dX, dX + 1:] = F[:, :, :dX], f, F[:, :, dX:]
    Fh[:, dX, dX] = 1.0
    return Fh


def backward_homogeneous(Ch: np.ndarray, Fh: np.ndarray) -> Gains:
    """The sweep of :func:`backward` on :func:`homogeneous_cost` ``Ch [T, n+1, n+1]`` and
    :func:`homogeneous_dynamics` ``Fh [T, dX+1, n+1]``: the same result to round-off with a
    third of the numpy calls per step (the sweep is call-bound at these sizes).

    In homogeneous coordinates ``Q̃ = C̃ + F̃ᵀṼF̃`` carries ``Q`` and ``q`` at once, one solve
    gives ``[K k] = −Q_uu⁻¹Q̃_u,x̃`` and ``Ṽ = Q̃_x̃x̃ + Q̃_x̃u [K k]`` carries ``V`` and ``v``. The
    stored ``Q̃`` give every step's ``Ṽ`` and ``Q_uu`` afterwards at once, and ``Q_uu``'s positive
    definiteness is tested then, on every step together: a step after (in sweep order) an
    indefinite one is garbage that is never returned, because the first failing step in sweep
    order is found and raised (the test of :func:`gains_from_q`).

    Raises:
        NotPositiveDefiniteError: at the first step (from ``T−1`` down) whose ``Q_uu`` is not
            positive definite.
    """
    T, a = Fh.shape[0], Fh.shape[1]  # a = dX + 1
    dX = a - 1
    Qs = np.empty_like(Ch)
    sols = np.empty((T, Ch.shape[1] - a, a))
    FhT = np.swapaxes(Fh, 1, 2)
    V = np.zeros((a, a))
    singular = -1
    with np.errstate(all="ignore"):  # after an indefinite step: garbage, found and raised below
        for t in range(T - 1, -1, -1):
            Q = Qs[t] = Ch[t] + FhT[t] @ V @ Fh[t] if t < T - 1 else Ch[t]
            try:
                sol = sols[t] = np.linalg.solve(Q[a:, a:], Q[a:, :a])
            except np.linalg.LinAlgError:  # exactly singular: not PD, and the sweep ends here
                Qs[:t], singular = np.nan, t
                break
            V = Q[:a, :a] - Q[:a, a:] @ sol
    Quu = 0.5 * (Qs[:, a:, a:] + np.swapaxes(Qs[:, a:, a:], 1, 2))
    bad = _first_failure(Quu)
    if bad < 0 and singular >= 0:  # the Cholesky test passed where LU found no pivot
        bad = singular
    if bad >= 0:
        raise NotPositiveDefiniteError(bad)
    Vh = Qs[:, :a, :a] - Qs[:, :a, a:] @ sols
    Vh = 0.5 * (Vh + np.swapaxes(Vh, 1, 2))
    return Gains(-sols[:, :, :dX], -sols[:, :, dX], Quu, Vh[:, :dX, :dX], Vh[:, :dX, dX])


def _first_failure(Quu: np.ndarray) -> int:
    """The first step from ``T−1`` down whose ``Q_uu`` has no finite Cholesky factor, or −1."""
    try:
        if np.all(np.isfinite(np.linalg.cholesky(Quu))):
            return -1
    except np.linalg.LinAlgError:
        pass
    for t in range(Quu.shape[0] - 1, -1, -1):
        try:
            if not np.all(np.isfinite(np.linalg.cholesky(Quu[t]))):
                return t
        except np.linalg.LinAlgError:
            return t
    return -1


def fast_backward(C: np.ndarray, c: np.ndarray, F: np.ndarray, f: np.ndarray) -> Gains:
    """:func:`backward` through :func:`backward_homogeneous` (same arguments and result)."""
    return backward_homogeneous(homogeneous_cost(C, c, f.shape[1]), homogeneous_dynamics(F, f))
