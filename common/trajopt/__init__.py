"""Trajectory-centric RL: time-varying linear-Gaussian policies, local linear dynamics fitted
with a GMM prior, and the KL-constrained iLQG update (Levine & Abbeel 2014; the GPS code).

Entry points: :func:`run_ilqg` (a pure function returning policies and per-iteration logs) and
:class:`ILQG` (stepped one iteration at a time, costs swappable between iterations).

The names below load on first use (:mod:`common.lazy`): ``python -m common.run.learn_skill``
imports this package before it limits BLAS/OpenMP threads.
"""

from __future__ import annotations

from common.lazy import lazy_exports

_EXPORTS = {
    "ILQG": "algorithm", "ILQGConfig": "algorithm", "ILQGResult": "algorithm",
    "IterationLog": "algorithm", "initial_policy": "algorithm", "run_ilqg": "algorithm",
    "DynamicsPriorGMM": "dynamics", "LinearDynamics": "dynamics", "fit_dynamics": "dynamics",
    "load_checkpoint": "io", "load_policies": "io", "resume": "io", "save_checkpoint": "io",
    "save_policies": "io",
    "IllConditionedError": "lqr", "QuadraticCost": "lqr", "TrajOptError": "lqr",
    "kl_constrained_update": "lqr",
    "LinearGaussianPolicy": "policy", "init_lqr": "policy", "init_pd": "policy",
    "Env": "sampling", "NonFiniteSampleError": "sampling",
}

__getattr__ = lazy_exports(__name__, _EXPORTS)
__all__ = sorted(_EXPORTS)
