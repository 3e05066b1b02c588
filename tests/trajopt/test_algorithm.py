"""iLQG end to end on the toy systems: the cost falls, runs are deterministic, bad samples are
refused, costs can change between iterations."""

import numpy as np
import pytest

from common.trajopt import ILQG, ILQGConfig, NonFiniteSampleError, run_ilqg

from .toys import Pendulum, PointMass


@pytest.mark.parametrize("env", [PointMass(noise=0.01), Pendulum()], ids=["pointmass", "pendulum"])
def test_a_short_run_lowers_the_cost(env):
    res = run_ilqg(env, "shaped", env.test_conditions, ILQGConfig(), seed=0, iterations=5)
    costs = [log.cost for log in res.logs]
    assert costs[-1] < 0.3 * costs[0]
    assert res.logs[-1].success_rate == 1.0 and res.logs[0].success_rate == 0.0
    for log in res.logs:
        assert log.conditions == env.test_conditions and len(log.kl) == 2
        assert log.seconds >= log.sample_s + log.fit_s + log.lqr_s


def test_kl_targets_are_met_on_the_linear_system():
    env = PointMass(noise=0.01)
    res = run_ilqg(env, "shaped", (0,), ILQGConfig(kl_step=0.2, max_step_mult=1.0), seed=0,
                   iterations=3)
    for log in res.logs:
        assert abs(log.kl[0] - log.kl_target[0]) < 0.1 * log.kl_target[0]


def _fingerprint(res):
    return ([log.cost for log in res.logs], [log.eta for log in res.logs],
            [res.policies[m].K.copy() for m in sorted(res.policies)])


def test_determinism_for_a_fixed_seed():
    env = PointMass(noise=0.05)
    a = _fingerprint(run_ilqg(env, "shaped", (0, 1), ILQGConfig(), seed=3, iterations=3))
    b = _fingerprint(run_ilqg(env, "shaped", (0, 1), ILQGConfig(), seed=3, iterations=3))
    c = _fingerprint(run_ilqg(env, "shaped", (0, 1), ILQGConfig(), seed=4, iterations=3))
    assert a[0] == b[0] and a[1] == b[1]
    for Ka, Kb in zip(a[2], b[2], strict=True):
        np.testing.assert_array_equal(Ka, Kb)
    assert a[0] != c[0]


def test_lqr_init_and_plain_least_squares_also_learn():
    env = PointMass(noise=0.01)
    cfg = ILQGConfig(init="lqr", use_prior=False, num_samples=8)
    res = run_ilqg(env, "shaped", (0,), cfg, seed=0, iterations=4)
    assert res.logs[-1].cost < 0.3 * res.logs[0].cost


class NaNEnv(PointMass):
    """Blows up (NaN state) at step 7 of condition 1."""

    def step(self, x, u):
        x = super().step(x, u)
        return x * np.nan if self._t_hook(x) else x

    def rollout(self, condition, controller, seed=0):
        self._steps, self._cond = 0, condition
        return super().rollout(condition, controller, seed)

    def _t_hook(self, x):
        self._steps += 1
        return self._cond == 1 and self._steps == 7


def test_nan_samples_are_refused_with_a_clear_error():
    with pytest.raises(NonFiniteSampleError, match=r"condition 1 .*NaN/inf in X at step 7"):
        run_ilqg(NaNEnv(), "shaped", (0, 1), ILQGConfig(), seed=0, iterations=1)


def test_costs_can_change_between_iterations():
    env = PointMass(noise=0.01)
    opt = ILQG(env, (0,), ILQGConfig())
    opt.iterate({0: env.cost("shaped", 0)})
    other = {0: env.cost("shaped", 3)}  # the target moves: the next samples chase it
    logs = [opt.iterate(other) for _ in range(4)]
    assert logs[-1].cost < 0.3 * logs[0].cost
    final = opt.sample()[0][0].X[-1, :2]
    np.testing.assert_allclose(final, env.targets[3], atol=0.2)


@pytest.mark.parametrize("reject", [False, True])
def test_an_update_that_made_the_fitted_cost_worse_is_retaken_when_rejecting(reject, monkeypatch):
    """With ``reject_worse`` a worsened update is discarded: the next step starts again from the
    policy before it (its KL from that policy meets the target); without, from the new one."""
    import common.trajopt.algorithm as algorithm
    from common.trajopt.lqr import forward, kl_divergence

    env = PointMass(noise=0.01)
    opt = ILQG(env, (0,), ILQGConfig(kl_step=0.2, max_step_mult=1.0, reject_worse=reject))
    costs = {0: env.cost("shaped", 0)}
    opt.iterate(costs)
    before, rejected = opt.states[0].previous, opt.states[0].policy
    monkeypatch.setattr(algorithm, "improvement", lambda *a: (1.0, -1.0))  # "it got worse"
    log = opt.iterate(costs)
    new = opt.states[0].policy
    start = before.policy if reject else rejected
    dyn = before.dynamics if reject else opt.states[0].previous.dynamics
    assert kl_divergence(*forward(new, dyn), new, start) == pytest.approx(log.kl_target[0], rel=0.1)
    assert (opt.states[0].previous is before) == reject


def test_a_zero_step_is_not_rejected_and_retaken_on_its_unusable_fit(monkeypatch):
    """A zero step (no usable η) kept the policy: when the next fit says that policy got worse,
    there is no update to discard, so the next step uses the new fit, not the unusable one."""
    import common.trajopt.algorithm as algorithm
    from common.trajopt.lqr import LQRResult

    env = PointMass(noise=0.01)
    opt = ILQG(env, (0,), ILQGConfig(reject_worse=True))
    costs = {0: env.cost("shaped", 0)}
    opt.iterate(costs)
    real, fits = algorithm.kl_constrained_update, []

    def zero_step(cost, dyn, prev, eta, target, search):
        fits.append(dyn)
        return LQRResult(prev, eta, 0.0, target, 1, kept=True)

    def recorded(cost, dyn, *rest):
        fits.append(dyn)
        return real(cost, dyn, *rest)

    monkeypatch.setattr(algorithm, "improvement", lambda *a: (1.0, -1.0))  # "it got worse"
    monkeypatch.setattr(algorithm, "kl_constrained_update", zero_step)
    opt.iterate(costs)
    kept = opt.states[0].policy
    monkeypatch.setattr(algorithm, "kl_constrained_update", recorded)
    opt.iterate(costs)
    assert fits[1] is not fits[0]
    assert opt.states[0].previous.policy is kept and opt.states[0].policy is not kept
