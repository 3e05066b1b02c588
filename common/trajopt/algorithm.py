"""Trajectory-centric RL: iLQG with fitted local linear dynamics (GPS's ``AlgorithmTrajOpt``).

Each iteration, per condition: sample ``num_samples`` episodes of the current linear-Gaussian
policy, expand the cost around them, refit the GMM prior on the recent samples of all
conditions, fit the local dynamics, adapt the KL step from the last update's predicted and
actual improvement, and take the KL-constrained LQR step. Usage::

    result = run_ilqg(env, "shaped", env.test_conditions, ILQGConfig(), seed=0, iterations=15)
    for log in result.logs:
        print(log.iteration, log.cost, log.success_rate)

A service steps :class:`ILQG` itself, one :meth:`ILQG.iterate` per iteration, and may hand it
different costs each time (the live transfer reward).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from common.costs import Cost, CostExpansion
from common.trajectory import Trajectory
from common.trajopt.dynamics import DynamicsPriorGMM, LinearDynamics, fit_dynamics
from common.trajopt.lqr import (
    EtaSearch,
    QuadraticCost,
    adapt_step_mult,
    expected_cost,
    forward,
    kl_constrained_update,
)
from common.trajopt.policy import LinearGaussianPolicy, init_lqr, init_pd, init_tracking
from common.trajopt.sampling import Env, NonFiniteSampleError, check_finite, sample_condition

_LOG = logging.getLogger(__name__)


def check_keep_solved_from(first: int | None) -> None:
    """Refuse a ``keep_solved_from`` that is not a 1-based iteration or None (ValueError)."""
    if first is not None and first < 1:
        raise ValueError(f"keep_solved_from must be >= 1 (1-based) or None, got {first}")


@dataclass(frozen=True)
class ILQGConfig:
    """Hyper-parameters of :class:`ILQG` (defaults after GPS's MuJoCo examples).

    Attributes:
        num_samples: episodes per condition per iteration.
        kl_step: KL bound per time step; the target is ``kl_step · step_mult · T``.
        min_step_mult, max_step_mult: bounds of the adapted step multiplier.
        init: ``"pd"`` (PD toward x0) or ``"lqr"`` (LQR on a double-integrator guess).
        init_var: action variance of the initial policy.
        pd_gains: position gain of the PD initialisation.
        pd_vel_gains_mult: velocity gain as a multiple of ``pd_gains``.
        lqr_stiffness, lqr_stiffness_vel: the LQR initialisation's position and velocity costs.
        noise_smooth_sigma: width (steps) of the Gaussian filter on exploration noise; 0: white.
        initial_eta: the dual variable's first value.
        min_eta, max_eta, eta_tries, kl_tol, del0: the η search (see ``lqr.EtaSearch``).
        use_prior: fit dynamics with the GMM prior (else plain regularised least squares).
        prior_iterations: iterations of samples (all conditions) the prior's buffer keeps.
        gmm_max_clusters, gmm_min_samples_per_cluster: size of the mixture.
        gmm_em_iterations, gmm_warm_iterations: EM iterations from scratch / warm-started.
        gmm_max_points: EM on a random subset of at most this many points (None: all).
        prior_strength: scales the prior's weight ``m = n0 ≈ 1`` sample.
        dyn_regularization: added to the ``[xu, xu]`` block of each joint covariance.
        initial_state_var: floor of the fitted initial-state variance.
        seed: base of every random draw (noise per episode, GMM initialisation).
        reject_worse: when the last update made the fitted expected cost worse (its actual
            improvement is negative), discard it: take the (shrunk) step again from the policy
            before it, on that policy's own fit (a trust region; used by the pull target, whose
            tendon arm oscillates otherwise).
        keep_solved_from: from this iteration on (1-based), a condition whose samples all
            succeeded in one iteration and not all in the next goes back to the policy that
            solved it: the update made from the next's samples is discarded, the solved policy
            draws the samples again, and the step multiplier is halved. It reads only the
            samples' own success (``env.success``). ``None``: off (the default; measured in
            docs/results/pull-keep-solved and button-keep-solved).
    """

    num_samples: int = 5
    kl_step: float = 1.0
    min_step_mult: float = 0.01
    max_step_mult: float = 10.0
    init: str = "pd"
    init_var: float = 1.0
    pd_gains: float = 10.0
    pd_vel_gains_mult: float = 0.01
    lqr_stiffness: float = 1.0
    lqr_stiffness_vel: float = 0.5
    noise_smooth_sigma: float = 2.0
    initial_eta: float = 1.0
    min_eta: float = 1e-8
    max_eta: float = 1e16
    eta_tries: int = 50
    kl_tol: float = 0.1
    del0: float = 1e-4
    use_prior: bool = True
    prior_iterations: int = 20
    gmm_max_clusters: int = 20
    gmm_min_samples_per_cluster: int = 40
    gmm_em_iterations: int = 100
    gmm_warm_iterations: int = 10
    gmm_max_points: int | None = 4000
    prior_strength: float = 1.0
    dyn_regularization: float = 1e-6
    initial_state_var: float = 1e-6
    seed: int = 0
    reject_worse: bool = False
    keep_solved_from: int | None = None

    def __post_init__(self) -> None:
        if self.num_samples < 2:
            raise ValueError("num_samples must be >= 2 (a dynamics fit needs two samples)")
        check_keep_solved_from(self.keep_solved_from)
        if self.init not in ("pd", "lqr"):
            raise ValueError(f"init must be 'pd' or 'lqr', got {self.init!r}")

    @property
    def eta_search(self) -> EtaSearch:
        return EtaSearch(self.min_eta, self.max_eta, self.eta_tries, self.kl_tol, self.del0)


@dataclass(frozen=True)
class IterationLog:
    """What one iteration did (per-condition entries follow ``conditions``).

    Attributes:
        iteration: 0-based index; the samples came from the policies of this iteration.
        conditions: the conditions trained.
        cost: mean total cost of the iteration's samples; cost_per_condition likewise.
        success_rate: share of the iteration's samples that succeeded.
        kl, kl_target, eta, step_mult: of each condition's update.
        seconds: wall time of the iteration; sample_s, cost_s, fit_s, lqr_s: its parts.
        kept_solved: the conditions sent back to their solved policy by this update
            (``ILQGConfig.keep_solved_from``).
    """

    iteration: int
    conditions: tuple[int, ...]
    cost: float
    cost_per_condition: tuple[float, ...]
    success_rate: float
    kl: tuple[float, ...]
    kl_target: tuple[float, ...]
    eta: tuple[float, ...]
    step_mult: tuple[float, ...]
    seconds: float
    sample_s: float
    cost_s: float
    fit_s: float
    lqr_s: float
    kept_solved: tuple[int, ...] = ()


@dataclass(frozen=True)
class PreviousUpdate:
    """What the step adaptation needs of the last iteration of one condition: the policy that
    drew its samples, the dynamics and cost model fitted to them, and the cost object itself
    (``None`` when unknown, e.g. after a restart)."""

    policy: LinearGaussianPolicy
    dynamics: LinearDynamics
    cost: QuadraticCost
    cost_fn: Cost | None = None


@dataclass
class ConditionState:
    """The optimiser's state for one condition (mutable; replaced field by field).
    ``solved``: the policy whose samples all succeeded in the last iteration, if they did
    (kept only with ``ILQGConfig.keep_solved_from``)."""

    policy: LinearGaussianPolicy
    eta: float
    step_mult: float = 1.0
    previous: PreviousUpdate | None = None
    solved: LinearGaussianPolicy | None = None


@dataclass(frozen=True)
class ILQGResult:
    """Final policies per condition and one log per iteration."""

    policies: dict[int, LinearGaussianPolicy]
    logs: list[IterationLog] = field(default_factory=list)


def pd_indices(env: Env) -> tuple[np.ndarray, np.ndarray]:
    """State indices of the actuated positions and velocities: the env's ``pd_indices()`` if it
    has one, else the first ``dU`` entries and the next ``dU`` (the ``[q, q̇]`` layout)."""
    if hasattr(env, "pd_indices"):
        pos, vel = env.pd_indices()
        return np.asarray(pos, dtype=int), np.asarray(vel, dtype=int)
    return np.arange(env.dU), env.dU + np.arange(env.dU)


def initial_policy(env: Env, condition: int, config: ILQGConfig) -> LinearGaussianPolicy:
    """The configured initial policy of one condition."""
    x0 = np.asarray(env.x0(condition), dtype=float)
    if config.init == "lqr":
        return init_lqr(x0, env.T, env.dU, env.dt, config.init_var, config.lqr_stiffness,
                        config.lqr_stiffness_vel)
    pos, vel = pd_indices(env)
    return init_pd(x0, env.T, pos, vel, config.init_var, config.pd_gains, config.pd_vel_gains_mult)


def tracking_policy(env: Env, X_ref: np.ndarray, config: ILQGConfig,
                    gain: float = 1.0) -> LinearGaussianPolicy:
    """An initial policy that tracks the states ``X_ref`` ``[T, dX]`` with the PD
    initialisation's gains times ``gain`` (an informed start: a reference read off the source's
    demonstration, e.g. ``common.embedding.decode_states``)."""
    pos, vel = pd_indices(env)
    return init_tracking(X_ref, pos, vel, config.init_var, gain * config.pd_gains,
                         config.pd_vel_gains_mult)


def expand_costs(trajs: Sequence[Trajectory], cost: Cost) -> list[CostExpansion]:
    """The cost's expansion around each sample, refused if it is not finite."""
    exps = [cost.expand(tr) for tr in trajs]
    for n, e in enumerate(exps):
        if not all(np.all(np.isfinite(a)) for a in (e.l, e.lx, e.lu, e.lxx, e.luu, e.lux)):
            raise NonFiniteSampleError(f"the cost expansion of sample {n} of condition "
                                       f"{trajs[n].condition} has NaN/inf")
    return exps


def improvement(prev: PreviousUpdate, policy: LinearGaussianPolicy, dyn: LinearDynamics,
                cost: QuadraticCost) -> tuple[float, float]:
    """Predicted and actual improvement of the last update: the expected cost of the old
    policy under the old fit, minus that of the new policy under the old fit (predicted) and
    under the new fit (actual)."""
    before = expected_cost(prev.cost, *forward(prev.policy, prev.dynamics)).sum()
    predicted = expected_cost(prev.cost, *forward(policy, prev.dynamics)).sum()
    actual = expected_cost(cost, *forward(policy, dyn)).sum()
    return float(before - predicted), float(before - actual)


class ILQG:
    """The iLQG optimiser over a set of conditions, stepped one iteration at a time.

    Args:
        env: the environment (see :class:`common.trajopt.sampling.Env`).
        conditions: the conditions to train, one policy each.
        config: hyper-parameters.
        states: per-condition states to resume from (see :mod:`common.trajopt.io`); default:
            the configured initial policies.
        iteration: the index of the next iteration (when resuming).
        prior: a dynamics prior to resume from; default: a fresh one (if ``use_prior``).
    """

    def __init__(
        self,
        env: Env,
        conditions: Sequence[int],
        config: ILQGConfig = ILQGConfig(),
        states: Mapping[int, ConditionState] | None = None,
        iteration: int = 0,
        prior: DynamicsPriorGMM | None = None,
    ) -> None:
        self.env, self.config = env, config
        self.conditions = tuple(int(m) for m in conditions)
        self.iteration = iteration
        self.states = dict(states) if states is not None else {
            m: ConditionState(initial_policy(env, m, config), config.initial_eta)
            for m in self.conditions}
        if prior is None and config.use_prior:
            prior = DynamicsPriorGMM(
                config.prior_iterations * config.num_samples * len(self.conditions),
                config.gmm_max_clusters, config.gmm_min_samples_per_cluster,
                config.prior_strength, config.gmm_em_iterations, config.gmm_warm_iterations,
                config.gmm_max_points)
        self.prior = prior

    @property
    def policies(self) -> dict[int, LinearGaussianPolicy]:
        """The current policy of each condition (the one the next samples come from)."""
        return {m: s.policy for m, s in self.states.items()}

    def sample(self) -> dict[int, list[Trajectory]]:
        """This iteration's episodes of every condition."""
        c = self.config
        return {m: sample_condition(self.env, self.states[m].policy, m, c.num_samples, c.seed,
                                    self.iteration, c.noise_smooth_sigma)
                for m in self.conditions}

    def iterate(self, costs: Mapping[int, Cost]) -> IterationLog:
        """Sample, then :meth:`update` with ``costs`` (one per condition)."""
        t0 = time.perf_counter()
        samples = self.sample()
        return self.update(samples, costs, sample_s=time.perf_counter() - t0)

    def update(self, samples: Mapping[int, Sequence[Trajectory]], costs: Mapping[int, Cost],
               sample_s: float = 0.0) -> IterationLog:
        """One policy update from this iteration's samples of every condition.

        ``costs`` may differ from the last call's: a condition whose cost is a new object keeps
        its step multiplier this once instead of adapting it (the last step had another goal)."""
        t0 = time.perf_counter()
        for m in self.conditions:
            check_finite(samples[m])
        exps = {m: expand_costs(samples[m], costs[m]) for m in self.conditions}
        models = {m: QuadraticCost.average(samples[m], exps[m]) for m in self.conditions}
        t1 = time.perf_counter()
        dyns = self._fit(samples)
        t2 = time.perf_counter()
        sampled = self.policies
        results = {m: self._step(m, dyns[m], models[m], costs[m]) for m in self.conditions}
        steps = tuple(self.states[m].step_mult for m in self.conditions)   # of these steps
        succ = {m: [self.env.success(tr) for tr in samples[m]] for m in self.conditions}
        kept = self._keep_solved(sampled, succ)
        t3 = time.perf_counter()
        totals = [np.array([e.total for e in exps[m]]) for m in self.conditions]
        log = IterationLog(
            iteration=self.iteration, conditions=self.conditions,
            cost=float(np.mean(np.concatenate(totals))),
            cost_per_condition=tuple(float(c.mean()) for c in totals),
            success_rate=float(np.mean([ok for m in self.conditions for ok in succ[m]])),
            kl=tuple(results[m].kl for m in self.conditions),
            kl_target=tuple(results[m].target_kl for m in self.conditions),
            eta=tuple(results[m].eta for m in self.conditions),
            step_mult=steps, seconds=sample_s + t3 - t0, sample_s=sample_s, cost_s=t1 - t0,
            fit_s=t2 - t1, lqr_s=t3 - t2, kept_solved=kept)
        self.iteration += 1
        return log

    def _keep_solved(self, sampled: Mapping[int, LinearGaussianPolicy],
                     succ: Mapping[int, Sequence[bool]]) -> tuple[int, ...]:
        """With ``keep_solved_from``: remember each policy whose samples all succeeded, and
        send a condition that lost its solved policy's success back to that policy; returns
        the conditions sent back."""
        first = self.config.keep_solved_from
        if first is None:
            return ()
        kept = []
        for m in self.conditions:
            s = self.states[m]
            solved, s.solved = s.solved, (sampled[m] if all(succ[m]) else None)
            if solved is not None and s.solved is None and self.iteration + 1 >= first:
                self._revert(m, solved)
                kept.append(m)
        return tuple(kept)

    def _revert(self, m: int, solved: LinearGaussianPolicy) -> None:
        """Sample ``solved`` again next iteration, with half the step and no step adaptation
        (the last update's prediction was made for the discarded policy)."""
        s = self.states[m]
        s.policy, s.previous = solved, None
        s.step_mult = max(self.config.min_step_mult, 0.5 * s.step_mult)
        _LOG.info("iteration %d, condition %d: lost the success of its solved policy, which "
                  "draws the next samples again", self.iteration + 1, m)

    def _fit(self, samples: Mapping[int, Sequence[Trajectory]]) -> dict[int, LinearDynamics]:
        X = {m: np.stack([tr.X for tr in samples[m]]) for m in self.conditions}
        U = {m: np.stack([tr.U for tr in samples[m]]) for m in self.conditions}
        if self.prior is not None:
            labels = np.concatenate([[m] * len(X[m]) for m in self.conditions])
            rng = np.random.default_rng([self.config.seed, self.iteration, 7919])
            self.prior.update(np.concatenate([X[m] for m in self.conditions]),
                              np.concatenate([U[m] for m in self.conditions]), labels, rng)
        c = self.config
        return {m: fit_dynamics(X[m], U[m], self.prior, m, c.dyn_regularization,
                                c.initial_state_var) for m in self.conditions}

    def _step(self, m: int, dyn: LinearDynamics, cost: QuadraticCost, cost_fn: Cost):
        """Adapt the step size, take the KL-constrained step, remember what the next needs.

        With ``reject_worse``, an update that made the fitted cost worse is discarded: the
        (shrunk) step is taken again from the policy before it, on that policy's fit, which
        stays the reference of the next check. A zero step (no usable η) made no update, so
        there is nothing to discard after it: the next step starts from the kept policy on the
        new fit, not again on the fit that had no usable η."""
        s, c = self.states[m], self.config
        base = PreviousUpdate(s.policy, dyn, cost, cost_fn)
        # A changed cost leaves the step as it was: the last step aimed at another objective.
        prev = s.previous
        if prev is not None and (prev.cost_fn is None or prev.cost_fn is cost_fn):
            predicted, actual = improvement(prev, s.policy, dyn, cost)
            s.step_mult = adapt_step_mult(s.step_mult, predicted, actual, c.min_step_mult,
                                          c.max_step_mult)
            if c.reject_worse and actual < 0 and s.policy is not prev.policy:
                base = prev
        target = c.kl_step * s.step_mult * self.env.T
        result = kl_constrained_update(base.cost, base.dynamics, base.policy, s.eta, target,
                                       c.eta_search)
        if result.kept:
            _LOG.warning("iteration %d, condition %d: no usable eta on this fit (ill-conditioned "
                         "dynamics); the policy is kept for this iteration", self.iteration, m)
        s.previous = base
        s.policy, s.eta = result.policy, result.eta
        return result


def run_ilqg(
    env: Env,
    cost: str | Mapping[int, Cost],
    conditions: Sequence[int] | None = None,
    config: ILQGConfig = ILQGConfig(),
    seed: int | None = None,
    iterations: int = 10,
    callback: Callable[[IterationLog], None] | None = None,
) -> ILQGResult:
    """Run ``iterations`` iterations of iLQG and return the final policies and the logs.

    Args:
        env: the environment.
        cost: a cost kind of the env (``"shaped"``/``"sparse"``) or one cost per condition.
        conditions: default ``env.train_conditions``.
        config: hyper-parameters; ``seed``, if given, replaces ``config.seed``.
        callback: called with each iteration's log as soon as it is done.
    """
    if seed is not None:
        config = replace(config, seed=seed)
    conditions = tuple(env.train_conditions if conditions is None else conditions)
    costs = ({m: env.cost(cost, m) for m in conditions} if isinstance(cost, str) else cost)
    opt = ILQG(env, conditions, config)
    logs = []
    for _ in range(iterations):
        logs.append(opt.iterate(costs))
        if callback is not None:
            callback(logs[-1])
    return ILQGResult(opt.policies, logs)
