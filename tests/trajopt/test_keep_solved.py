"""``keep_solved_from``: a condition that lost the success of its solved policy samples that
policy again (with half the step); only from the configured iteration on; a checkpoint keeps
the solved policy, so a resumed run goes on exactly; off by default."""

import numpy as np
import pytest

from common.trajopt import ILQG, ILQGConfig, resume, save_checkpoint

from .toys import PointMass


class Scripted(PointMass):
    """A point mass whose samples succeed or fail as ``verdicts[iteration]`` says, per
    condition (the optimiser reads only ``success``)."""

    def __init__(self, verdicts: list[dict[int, bool]]) -> None:
        super().__init__(noise=0.01)
        self.verdicts, self.opt = verdicts, None

    def success(self, traj) -> bool:
        return self.verdicts[self.opt.iteration][traj.condition]


def _optimiser(verdicts, **config) -> tuple[ILQG, dict]:
    env = Scripted(verdicts)
    env.opt = ILQG(env, (0, 1), ILQGConfig(**config))
    return env.opt, {m: env.cost("shaped", m) for m in (0, 1)}


SOLVED_THEN_LOST = [{0: True, 1: False}, {0: False, 1: False}, {0: False, 1: False}]


def test_a_lost_condition_samples_its_solved_policy_again_with_half_the_step():
    opt, costs = _optimiser(SOLVED_THEN_LOST, keep_solved_from=1)
    first = opt.iterate(costs)
    solved = opt.states[0].solved
    assert first.kept_solved == () and solved is not None and opt.states[1].solved is None
    second = opt.iterate(costs)
    assert second.kept_solved == (0,)
    s = opt.states[0]
    assert s.policy is solved and s.previous is None and s.solved is None
    assert s.step_mult == pytest.approx(0.5 * second.step_mult[0])
    assert opt.states[1].policy is not solved and opt.states[1].previous is not None
    third = opt.iterate(costs)   # lost again: nothing solved in between, nothing to go back to
    assert third.kept_solved == () and third.success_rate == 0.0


@pytest.mark.parametrize("first", [None, 3])
def test_off_or_before_its_iteration_the_run_is_the_products(first):
    plain, costs = _optimiser(SOLVED_THEN_LOST)
    opt, costs_k = _optimiser(SOLVED_THEN_LOST, keep_solved_from=first)
    for n in range(2):
        a, b = plain.iterate(costs), opt.iterate(costs_k)
        assert b.kept_solved == () and (a.cost, a.eta, a.step_mult) == (b.cost, b.eta, b.step_mult)
        if n == 0:   # the solved policy is remembered only where the option is on
            assert (opt.states[0].solved is None) == (first is None)
    np.testing.assert_array_equal(plain.policies[0].K, opt.policies[0].K)


def test_a_checkpoint_keeps_the_solved_policy_and_the_resumed_run_goes_on_exactly(tmp_path):
    straight, costs = _optimiser(SOLVED_THEN_LOST, keep_solved_from=1)
    ref = [straight.iterate(costs) for _ in range(3)]
    first, costs1 = _optimiser(SOLVED_THEN_LOST, keep_solved_from=1)
    first.iterate(costs1)
    save_checkpoint(tmp_path / "ck.npz", first)
    env = Scripted(SOLVED_THEN_LOST)
    env.opt = again = resume(env, first.config, tmp_path / "ck.npz")
    np.testing.assert_array_equal(again.states[0].solved.K, first.states[0].solved.K)
    assert again.states[1].solved is None
    logs = [again.iterate(costs1) for _ in range(2)]
    assert [lg.kept_solved for lg in logs] == [r.kept_solved for r in ref[1:]] == [(0,), ()]
    assert [lg.cost for lg in logs] == [r.cost for r in ref[1:]]
    np.testing.assert_array_equal(again.policies[0].K, straight.policies[0].K)


def test_an_iteration_before_the_first_is_refused():
    with pytest.raises(ValueError, match="keep_solved_from"):
        ILQGConfig(keep_solved_from=0)
