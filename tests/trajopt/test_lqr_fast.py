"""The fast LQR update against the plain one (tests/trajopt/lqr_reference.py): the homogeneous
Riccati sweep equals the step-by-step sweep to round-off and fails at the same step, the
closed-loop forward pass and the matmul KL equal the plain ones, and the η search takes the
plain search's steps."""

import numpy as np
import pytest

from common.trajopt.lqr import (
    EtaSearch,
    augmented_cost,
    forward,
    kl_constrained_update,
    kl_divergence,
)
from common.trajopt.riccati import NotPositiveDefiniteError, backward, fast_backward

from . import lqr_reference as ref
from .linear import random_problem, unit_policy


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("shape", [(12, 4, 2), (30, 10, 4)])
def test_fast_riccati_equals_the_plain_one(shape, seed):
    T, dX, dU = shape
    p = random_problem(T, dX, dU, seed=seed)
    eta = 10.0 ** np.random.default_rng(seed).uniform(-2, 2)
    C, c = augmented_cost(p.cost(), unit_policy(T, dX, dU, seed=seed), eta)
    dyn = p.dynamics()
    g0, g1 = backward(C, c, dyn.F, dyn.f), fast_backward(C, c, dyn.F, dyn.f)
    for name in ("K", "k", "inv_pol_covar", "Vxx", "vx"):
        a, b = getattr(g0, name), getattr(g1, name)
        assert np.max(np.abs(a - b)) <= 1e-10 * max(1.0, np.max(np.abs(a))), name


@pytest.mark.parametrize("bad_step", [11, 6, 0])
def test_fast_riccati_fails_at_the_same_step(bad_step):
    T, dX, dU = 12, 4, 2
    p = random_problem(T, dX, dU, seed=4)
    cost = p.cost()
    C = cost.Cm.copy()
    C[bad_step, dX:, dX:] = -100.0 * np.eye(dU)  # Q_uu indefinite there whatever follows
    dyn = p.dynamics()
    with pytest.raises(NotPositiveDefiniteError) as plain:
        backward(C, cost.cv, dyn.F, dyn.f)
    with pytest.raises(NotPositiveDefiniteError) as fast:
        fast_backward(C, cost.cv, dyn.F, dyn.f)
    assert plain.value.t == fast.value.t == bad_step


def test_fast_riccati_refuses_nan_dynamics_at_the_same_step():
    T, dX, dU = 12, 4, 2
    p = random_problem(T, dX, dU, seed=9)
    dyn = p.dynamics()
    F = dyn.F.copy()
    F[5, 0, 0] = np.nan  # an x-column: step 5's Q_uu stays finite, its V and step 4's Q_uu not
    C, c = p.cost().Cm, p.cost().cv
    with pytest.raises(NotPositiveDefiniteError) as plain:
        backward(C, c, F, dyn.f)
    with pytest.raises(NotPositiveDefiniteError) as fast:
        fast_backward(C, c, F, dyn.f)
    assert plain.value.t == fast.value.t == 4


@pytest.mark.parametrize("seed", range(4))
def test_forward_and_kl_equal_the_plain_ones(seed):
    T, dX, dU = 20, 6, 3
    p = random_problem(T, dX, dU, seed=seed)
    dyn = p.dynamics(x0sigma=0.05, dyn_covar=0.01)
    old = unit_policy(T, dX, dU, var=0.5, seed=seed)
    new, _ = ref.backward(p.cost(), dyn, old, 1.0)
    mu0, s0 = ref.forward(new, dyn)
    mu1, s1 = forward(new, dyn)
    np.testing.assert_allclose(mu1, mu0, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s1, s0, rtol=1e-10, atol=1e-12 * np.abs(s0).max())
    assert kl_divergence(mu1, s1, new, old) == pytest.approx(
        ref.kl_divergence(mu0, s0, new, old), rel=1e-10)


def test_the_search_takes_the_plain_searchs_steps():
    T, dX, dU = 12, 4, 2
    for seed in range(8):
        p = random_problem(T, dX, dU, seed=seed)
        prev, dyn = unit_policy(T, dX, dU, seed=seed), p.dynamics()
        for target in (0.02 * T, 0.3 * T, 3.0 * T):
            old = ref.kl_constrained_update(p.cost(), dyn, prev, 1.0, target)
            new = kl_constrained_update(p.cost(), dyn, prev, 1.0, target)
            assert abs(new.kl - target) < 0.1 * target
            assert new.tries == old.tries and new.eta == pytest.approx(old.eta, rel=1e-9)
            assert new.kl == pytest.approx(old.kl, rel=1e-8)


def test_a_slack_bound_ends_at_min_eta():
    # KL(η) levels off toward small η at the plain LQR solution's KL; a target just above that
    # level is slack everywhere: the search walks down to min_eta, as the plain one does.
    T, dX, dU = 12, 4, 2
    p = random_problem(T, dX, dU, seed=2)
    prev, dyn = unit_policy(T, dX, dU, seed=2), p.dynamics()
    floor = ref.kl_constrained_update(p.cost(), dyn, prev, 1.0, 1e12)
    assert floor.eta == EtaSearch().min_eta
    target = 1.5 * floor.kl
    old = ref.kl_constrained_update(p.cost(), dyn, prev, 1.0, target)
    new = kl_constrained_update(p.cost(), dyn, prev, 1.0, target)
    assert new.eta == old.eta == EtaSearch().min_eta
    assert new.kl < target and new.tries == old.tries


def test_fast_riccati_singular_last_step():
    T, dX, dU = 12, 4, 2
    p = random_problem(T, dX, dU, seed=4)
    cost = p.cost()
    C = cost.Cm.copy()
    C[T - 1, dX:, dX:] = 0.0  # Q_uu = 0 at the last step: the solve itself fails
    dyn = p.dynamics()
    with pytest.raises(NotPositiveDefiniteError) as fast:
        fast_backward(C, cost.cv, dyn.F, dyn.f)
    assert fast.value.t == T - 1
