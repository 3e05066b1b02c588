"""Time-varying linear-Gaussian policies ``p(u_t|x_t) = N(K_t x_t + k_t, Σ_t)`` and their
initialisations (a PD controller toward ``x0`` or along a reference; an LQR on a
double-integrator guess).

Sampling noise is explicit: :func:`sample_noise` draws it from a numpy ``Generator`` that the
caller seeds per (iteration, condition, sample), so an episode is reproducible from its seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.trajopt.riccati import backward


@dataclass(frozen=True, eq=False)
class LinearGaussianPolicy:
    """A frozen linear-Gaussian controller (GPS's names; all arrays read-only).

    Attributes:
        K: gains ``[T, dU, dX]``.
        k: offsets ``[T, dU]``.
        pol_covar: action covariance Σ_t ``[T, dU, dU]``.
        chol_pol_covar: lower Cholesky factor L_t of Σ_t (``L Lᵀ = Σ``).
        inv_pol_covar: precision Σ_t⁻¹.
    """

    K: np.ndarray
    k: np.ndarray
    pol_covar: np.ndarray
    chol_pol_covar: np.ndarray
    inv_pol_covar: np.ndarray

    def __post_init__(self) -> None:
        T, dU, dX = self.K.shape
        for name, shape in (("k", (T, dU)), ("pol_covar", (T, dU, dU)),
                            ("chol_pol_covar", (T, dU, dU)), ("inv_pol_covar", (T, dU, dU))):
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} must be {shape}, got {getattr(self, name).shape}")
        for name in ("K", "k", "pol_covar", "chol_pol_covar", "inv_pol_covar"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @staticmethod
    def from_covariance(
        K: np.ndarray, k: np.ndarray, pol_covar: np.ndarray
    ) -> LinearGaussianPolicy:
        """Build from the covariance; Cholesky factor and precision are derived."""
        pol_covar = 0.5 * (pol_covar + np.swapaxes(pol_covar, 1, 2))
        inv = np.linalg.inv(pol_covar)
        return LinearGaussianPolicy(K, k, pol_covar, np.linalg.cholesky(pol_covar),
                                    0.5 * (inv + np.swapaxes(inv, 1, 2)))

    @staticmethod
    def from_precision(
        K: np.ndarray, k: np.ndarray, inv_pol_covar: np.ndarray
    ) -> LinearGaussianPolicy:
        """Build from the precision (what the LQR backward pass produces)."""
        inv_pol_covar = 0.5 * (inv_pol_covar + np.swapaxes(inv_pol_covar, 1, 2))
        cov = np.linalg.inv(inv_pol_covar)
        cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
        return LinearGaussianPolicy(K, k, cov, np.linalg.cholesky(cov), inv_pol_covar)

    @property
    def T(self) -> int:
        return self.K.shape[0]

    @property
    def dU(self) -> int:
        return self.K.shape[1]

    @property
    def dX(self) -> int:
        return self.K.shape[2]

    def act(self, t: int, x: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
        """Action at step ``t`` in state ``x``; ``noise`` is a standard-normal ``[dU]`` draw
        (``None`` gives the mean action)."""
        u = self.K[t] @ x + self.k[t]
        if noise is not None:
            u = u + self.chol_pol_covar[t] @ noise
        return u

    def noise_terms(self, noise: np.ndarray) -> np.ndarray:
        """``chol_t @ noise_t`` for every step, ``[T, dU]`` from standard-normal ``noise
        [T, dU]``: the open-loop part of :meth:`act`'s noisy action, so that an episode's
        ``act(t, x, noise[t])`` is ``(K[t] @ x + k[t]) + noise_terms(noise)[t]``, bit for bit
        (one stacked matrix-vector product per step, as ``act`` does)."""
        noise = np.asarray(noise, dtype=float)
        if noise.shape != (self.T, self.dU):
            raise ValueError(f"noise must have shape {(self.T, self.dU)}, got {noise.shape}")
        return np.matmul(self.chol_pol_covar, noise[:, :, None])[:, :, 0]


def sample_noise(
    rng: np.random.Generator, T: int, dU: int, smooth_sigma: float = 0.0
) -> np.ndarray:
    """Standard-normal noise ``[T, dU]``, optionally smoothed over time by a Gaussian filter of
    width ``smooth_sigma`` steps and rescaled back to unit variance per dimension (GPS's smooth
    noise: smoother exploration moves a torque-driven arm farther)."""
    noise = rng.standard_normal((T, dU))
    if smooth_sigma <= 0:
        return noise
    var_before = np.var(noise, axis=0)
    radius = int(4 * smooth_sigma + 0.5)
    s = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (s / smooth_sigma) ** 2)
    kernel /= kernel.sum()
    if radius <= T:  # np.pad's "symmetric" mode, the same copies without its overhead
        padded = np.concatenate([noise[radius - 1 :: -1] if radius else noise[:0], noise,
                                 noise[: -radius - 1 : -1]])
    else:
        padded = np.pad(noise, ((radius, radius), (0, 0)), mode="symmetric")
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * radius + 1, axis=0)
    smooth = windows[:T] @ kernel
    var_after = np.maximum(np.var(smooth, axis=0), 1e-12)
    return smooth * np.sqrt(var_before / var_after)


def _constant_policy(K: np.ndarray, k: np.ndarray, T: int, init_var: float) -> LinearGaussianPolicy:
    dU = K.shape[0]
    eye = np.tile(np.eye(dU), (T, 1, 1))
    return LinearGaussianPolicy(np.tile(K, (T, 1, 1)), np.tile(k, (T, 1)), init_var * eye,
                                np.sqrt(init_var) * eye, eye / init_var)


def _pd_gains(dX: int, pos_idx: np.ndarray, vel_idx: np.ndarray, pos_gains: float,
              vel_gains_mult: float) -> np.ndarray:
    """``K [dU, dX]`` of a PD controller: ``−g`` on each position, ``−g·m`` on its velocity."""
    pos_idx, vel_idx = np.asarray(pos_idx, dtype=int), np.asarray(vel_idx, dtype=int)
    if len(pos_idx) != len(vel_idx):
        raise ValueError("one position and one velocity index per action")
    dU = len(pos_idx)
    K = np.zeros((dU, dX))
    K[np.arange(dU), pos_idx] = -pos_gains
    K[np.arange(dU), vel_idx] = -pos_gains * vel_gains_mult
    return K


def init_pd(
    x0: np.ndarray,
    T: int,
    pos_idx: np.ndarray,
    vel_idx: np.ndarray,
    init_var: float = 1.0,
    pos_gains: float = 10.0,
    vel_gains_mult: float = 0.01,
) -> LinearGaussianPolicy:
    """A PD controller holding the actuated coordinates at their value in ``x0``:
    ``u = −g (x[pos] − x0[pos]) − g·m x[vel]`` with ``g = pos_gains``, ``m = vel_gains_mult``,
    and action variance ``init_var``. ``pos_idx``/``vel_idx`` name one state index per action."""
    K = _pd_gains(len(x0), pos_idx, vel_idx, pos_gains, vel_gains_mult)
    return _constant_policy(K, -K @ x0, T, init_var)


def init_tracking(
    X_ref: np.ndarray,
    pos_idx: np.ndarray,
    vel_idx: np.ndarray,
    init_var: float = 1.0,
    pos_gains: float = 10.0,
    vel_gains_mult: float = 0.01,
) -> LinearGaussianPolicy:
    """A PD controller tracking the state sequence ``X_ref`` ``[T, dX]`` on the actuated
    coordinates, ``u_t = −g (x[pos] − X_ref_t[pos]) − g·m (x[vel] − X_ref_t[vel])``, with action
    variance ``init_var`` (:func:`init_pd` holds the constant sequence ``x0``)."""
    X_ref = np.asarray(X_ref, dtype=float)
    T, dX = X_ref.shape
    K = _pd_gains(dX, pos_idx, vel_idx, pos_gains, vel_gains_mult)
    held = _constant_policy(K, np.zeros(len(K)), T, init_var)
    return LinearGaussianPolicy(held.K, -X_ref @ K.T, held.pol_covar, held.chol_pol_covar,
                                held.inv_pol_covar)


def double_integrator(dX: int, dU: int, dt: float, gains: np.ndarray | None = None) -> np.ndarray:
    """GPS's dynamics guess ``F [dX, dX+dU]``: the first ``dU`` state entries are positions, the
    next ``dU`` their velocities, each driven by its action with gain ``gains`` (rest zero)."""
    g = np.ones(dU) if gains is None else np.asarray(gains, dtype=float)
    if dX < 2 * dU:
        raise ValueError(f"need dX >= 2·dU for a double integrator, got dX={dX}, dU={dU}")
    F = np.zeros((dX, dX + dU))
    i = np.arange(dU)
    F[i, i] = 1.0
    F[i, dU + i] = dt
    F[i, dX + i] = dt**2 * g
    F[dU + i, dU + i] = 1.0
    F[dU + i, dX + i] = dt * g
    return F


def init_lqr(
    x0: np.ndarray,
    T: int,
    dU: int,
    dt: float,
    init_var: float = 1.0,
    stiffness: float = 1.0,
    stiffness_vel: float = 0.5,
    final_weight: float = 1.0,
    gains: np.ndarray | None = None,
) -> LinearGaussianPolicy:
    """An LQR controller for :func:`double_integrator`, with a stiffness cost holding the
    positions at ``x0`` and unit action cost, all divided by ``init_var`` (so the policy's
    covariance at the last step is about ``init_var``), as in GPS's ``init_lqr``."""
    dX = len(x0)
    F = double_integrator(dX, dU, dt, gains)
    diag = np.concatenate([stiffness * np.ones(dU), stiffness * stiffness_vel * np.ones(dU),
                           np.zeros(dX - 2 * dU), np.ones(dU)]) / init_var
    Ctt = np.diag(diag)
    ctt = -Ctt @ np.concatenate([x0, np.zeros(dU)])
    C = np.tile(Ctt, (T, 1, 1))
    c = np.tile(ctt, (T, 1))
    C[-1] *= final_weight
    c[-1] *= final_weight
    gains_ = backward(C, c, np.tile(F, (T, 1, 1)), np.zeros((T, dX)))
    return LinearGaussianPolicy.from_precision(gains_.K, gains_.k, gains_.inv_pol_covar)
