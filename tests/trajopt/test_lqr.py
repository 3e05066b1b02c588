"""The KL-constrained LQR: closed-form Riccati agreement, forward pass and KL against Monte
Carlo, the η search hitting its target, recovery from an indefinite cost."""

import numpy as np
import pytest

from common.trajopt.dynamics import LinearDynamics
from common.trajopt.lqr import (
    EtaSearch,
    QuadraticCost,
    TrajOptError,
    adapt_step_mult,
    augmented_cost,
    backward,
    expected_cost,
    forward,
    kl_constrained_update,
    kl_divergence,
)
from common.trajopt.policy import LinearGaussianPolicy
from common.trajopt.riccati import NotPositiveDefiniteError
from common.trajopt.riccati import backward as riccati_backward

from .linear import random_problem, riccati_reference, unit_policy

T, dX, dU = 12, 4, 2


def test_loose_bound_gives_the_riccati_solution():
    p = random_problem(T, dX, dU, seed=1)
    prev = unit_policy(T, dX, dU)
    res = kl_constrained_update(p.cost(), p.dynamics(), prev, eta=1.0, target_kl=1e12)
    K_ref, k_ref = riccati_reference(p)
    assert res.eta == EtaSearch().min_eta
    np.testing.assert_allclose(res.policy.K, K_ref, atol=1e-6, rtol=0)
    np.testing.assert_allclose(res.policy.k, k_ref, atol=1e-6, rtol=0)


def test_riccati_reference_is_not_trivially_matched():
    """The comparison above can fail: a perturbed problem gives different gains."""
    p, q = random_problem(T, dX, dU, seed=1), random_problem(T, dX, dU, seed=1)
    q.R = q.R * 1.01
    res = kl_constrained_update(q.cost(), q.dynamics(), unit_policy(T, dX, dU), 1.0, 1e12)
    assert np.max(np.abs(res.policy.K - riccati_reference(p)[0])) > 1e-4


def _simulate(policy: LinearGaussianPolicy, dyn: LinearDynamics, n: int, seed: int):
    rng = np.random.default_rng(seed)
    x = rng.multivariate_normal(dyn.x0mu, dyn.x0sigma, size=n)
    Z = np.zeros((T, n, dX + dU))
    for t in range(T):
        noise = rng.standard_normal((n, dU)) @ policy.chol_pol_covar[t].T
        u = x @ policy.K[t].T + policy.k[t] + noise
        Z[t] = np.concatenate([x, u], axis=1)
        w = rng.multivariate_normal(np.zeros(dX), dyn.dyn_covar[t], size=n)
        x = Z[t] @ dyn.F[t].T + dyn.f[t] + w
    return Z


def _gauss_kl(m1, S1, m2, S2):
    P2 = np.linalg.inv(S2)
    d = m2 - m1
    return 0.5 * (np.trace(P2 @ S1) + d @ P2 @ d - len(m1)
                  + np.linalg.slogdet(S2)[1] - np.linalg.slogdet(S1)[1])


def test_forward_pass_and_kl_match_monte_carlo():
    p = random_problem(T, dX, dU, seed=2)
    dyn = p.dynamics(x0sigma=0.05, dyn_covar=0.01)
    old = unit_policy(T, dX, dU, var=0.5, seed=3)
    new = kl_constrained_update(p.cost(), dyn, old, 1.0, 2.0 * T).policy
    mu, sigma = forward(new, dyn)
    Z = _simulate(new, dyn, 40000, seed=4)
    np.testing.assert_allclose(Z.mean(axis=1), mu, atol=0.03)
    cov = np.einsum("tni,tnj->tij", Z - Z.mean(1, keepdims=True), Z - Z.mean(1, keepdims=True))
    np.testing.assert_allclose(cov / Z.shape[1], sigma, atol=0.03 * np.abs(sigma).max())
    mc = 0.0
    for t in range(T):
        xs = Z[t, :2000, :dX]
        mc += np.mean([_gauss_kl(new.K[t] @ x + new.k[t], new.pol_covar[t],
                                 old.K[t] @ x + old.k[t], old.pol_covar[t]) for x in xs])
    assert kl_divergence(mu, sigma, new, old) == pytest.approx(mc, rel=0.03)


@pytest.mark.parametrize("target_per_step", [0.05, 0.5, 5.0])
def test_achieved_kl_within_ten_percent_of_target(target_per_step):
    p = random_problem(T, dX, dU, seed=5)
    target = target_per_step * T
    res = kl_constrained_update(p.cost(), p.dynamics(), unit_policy(T, dX, dU), 1.0, target)
    assert abs(res.kl - target) < 0.1 * target
    assert res.tries <= EtaSearch().max_tries


def test_expected_cost_matches_monte_carlo():
    p = random_problem(T, dX, dU, seed=6)
    dyn = p.dynamics(x0sigma=0.05, dyn_covar=0.01)
    pol = unit_policy(T, dX, dU, var=0.3)
    cost = p.cost()
    Z = _simulate(pol, dyn, 40000, seed=7)
    mc = (0.5 * np.einsum("tni,tij,tnj->tn", Z, cost.Cm, Z) + np.einsum("tni,ti->tn", Z, cost.cv))
    np.testing.assert_allclose(expected_cost(cost, *forward(pol, dyn)), mc.mean(1), rtol=0.02,
                               atol=0.02)


def _indefinite(p):
    cost = p.cost()
    Cm = cost.Cm.copy()
    Cm[:, dX:, dX:] = -np.eye(dU)  # a cost that rewards large actions: no minimum alone
    return QuadraticCost(Cm, cost.cv, cost.cc)


def test_indefinite_cost_raises_eta_and_stays_finite():
    p = random_problem(T, dX, dU, seed=8)
    prev = unit_policy(T, dX, dU)
    cost = _indefinite(p)
    with pytest.raises(NotPositiveDefiniteError):
        riccati_backward(*augmented_cost(cost, prev, 1e-3), p.dynamics().F, p.dynamics().f)
    pol, eta = backward(cost, p.dynamics(), prev, eta=1e-3)
    assert eta > 1.0  # −I/η + P̄ needs η > 1 at least
    res = kl_constrained_update(cost, p.dynamics(), prev, 1e-3, 0.5 * T)
    assert res.eta >= eta
    for arr in (res.policy.K, res.policy.k, res.policy.pol_covar):
        assert np.all(np.isfinite(arr))
    assert np.isfinite(res.kl)


def test_nan_dynamics_give_a_clear_error():
    p = random_problem(T, dX, dU, seed=9)
    dyn = p.dynamics()
    F = dyn.F.copy()
    F[3, 0, 0] = np.nan
    bad = LinearDynamics(F, dyn.f, dyn.dyn_covar, dyn.x0mu, dyn.x0sigma)
    with pytest.raises(TrajOptError, match="NaN"):
        backward(p.cost(), bad, unit_policy(T, dX, dU), eta=1.0)


def test_hopeless_cost_gives_a_clear_error():
    p = random_problem(T, dX, dU, seed=9)
    cost = p.cost()
    Cm = cost.Cm.copy()
    Cm[:, dX:, dX:] = -np.eye(dU) * 1e30
    with pytest.raises(TrajOptError, match="positive-definite"):
        backward(QuadraticCost(Cm, cost.cv, cost.cc), p.dynamics(), unit_policy(T, dX, dU), 1.0)


@pytest.mark.slow
def test_eta_too_large_for_the_backward_pass_caps_the_search():
    # Strongly unstable dynamics: the KL stays far above a small target for every usable η, and
    # at η = 1e16 round-off leaves Q_uu indefinite. The search must stop below that η (it used
    # to raise) and hand back the largest usable η's update, its KL reported as it is.
    p = random_problem(40, dX, dU, seed=3)
    p.A = 2.0 * p.A
    prev, dyn = unit_policy(40, dX, dU, var=1e-2), p.dynamics()
    with pytest.raises(TrajOptError, match="positive-definite"):
        backward(p.cost(), dyn, prev, eta=1e16)
    res = kl_constrained_update(p.cost(), dyn, prev, 1.0, target_kl=1.0)
    assert 1e12 < res.eta < EtaSearch().max_eta
    assert res.kl > res.target_kl
    assert res.kl == pytest.approx(kl_divergence(*forward(res.policy, dyn), res.policy, prev))
    for arr in (res.policy.K, res.policy.k, res.policy.pol_covar):
        assert np.all(np.isfinite(arr))


@pytest.mark.slow
def test_no_usable_eta_keeps_the_previous_policy():
    # The same unstable problem, the search starting at the cap: every backward pass fails, so
    # the update is a zero step (it used to raise and end the run: button tuning seed 109).
    p = random_problem(40, dX, dU, seed=3)
    p.A = 2.0 * p.A
    prev, dyn = unit_policy(40, dX, dU, var=1e-2), p.dynamics()
    res = kl_constrained_update(p.cost(), dyn, prev, EtaSearch().max_eta, target_kl=1.0)
    assert res.kept and res.policy is prev and res.kl == 0.0
    assert not kl_constrained_update(p.cost(), dyn, prev, 1.0, target_kl=1.0).kept
    bad = p.dynamics()
    bad.F[3, 0, 0] = np.nan
    with pytest.raises(TrajOptError, match="NaN"):   # garbage in still stops the run
        kl_constrained_update(p.cost(), bad, prev, EtaSearch().max_eta, target_kl=1.0)


def test_step_adaptation_formula():
    assert adapt_step_mult(1.0, 1.0, 0.5) == pytest.approx(1.0)  # actual = half of predicted
    assert adapt_step_mult(1.0, 1.0, 1.0) == pytest.approx(5.0)  # model exact: grow, clipped
    assert adapt_step_mult(1.0, 1.0, -3.0) == pytest.approx(0.125)
    assert adapt_step_mult(1.0, -1.0, -3.0) == pytest.approx(0.1)  # predicted worse: shrink
    assert adapt_step_mult(8.0, 1.0, 1.0) == pytest.approx(10.0)
    assert adapt_step_mult(0.02, -1.0, 0.0) == pytest.approx(0.01)
