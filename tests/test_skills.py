"""A skill's demos come, per condition, from the policy that succeeded most often (later ones
win ties), and a cached skill loads with the same choice."""

import numpy as np

from common.run.skills import SkillSpec, _BestDemos, learn_skill
from common.trajectory import Trajectory


class _SeedSuccess:
    """Stands in for an env's success test only: an episode succeeds when its seed is odd."""

    @staticmethod
    def success(tr: Trajectory) -> bool:
        return tr.seed % 2 == 1


def _episodes(seeds: list[int], condition: int) -> list[Trajectory]:
    T, dX = 3, 2
    return [Trajectory(np.full((T, dX), float(s)), np.zeros((T, 1)), np.zeros((T, 0, 3)),
                       np.zeros((T, 0, 3, dX)), (), condition, s) for s in seeds]


def test_best_iteration_per_condition_and_later_wins_ties():
    best = _BestDemos(_SeedSuccess(), demos=2)
    offers = {0: {0: [1, 3], 1: [0, 2]},     # condition 0: 2 of 2; condition 1: 0 of 2
              1: {0: [0, 2], 1: [1, 2]},     # 0 of 2; 1 of 2
              2: {0: [1, 2], 1: [2, 3]}}     # the final draw: 1 of 2; 1 of 2 (a tie)
    for it, per_cond in offers.items():
        best.offer(it, {m: f"policy{it}" for m in per_cond},
                   {m: _episodes(seeds, m) for m, seeds in per_cond.items()})
    skill = best.skill(SkillSpec("arm3", "reach", (0, 1), iterations=2, demos=2), [],
                       draw=lambda m, pol: [])
    assert skill.demo_iterations == {0: 0, 1: 2}
    assert skill.policies == {0: "policy0", 1: "policy2"}
    assert skill.success[0].tolist() == [True, True] and skill.success[1].tolist() == [False, True]
    assert skill.X[0][:, 0, 0].tolist() == [1.0, 3.0]


def test_other_episode_counts_are_drawn_again():
    best = _BestDemos(_SeedSuccess(), demos=3)
    best.offer(0, {0: "policy0"}, {0: _episodes([1, 3], 0)})
    skill = best.skill(SkillSpec("arm3", "reach", (0,), iterations=1, demos=3), [],
                       draw=lambda m, pol: _episodes([5, 6, 7], m))
    assert skill.demo_iterations == {0: 0} and skill.X[0].shape[0] == 3
    assert skill.success[0].tolist() == [True, False, True]


def test_a_learned_skill_names_its_demo_iterations_and_reloads_them(tmp_path):
    spec = SkillSpec("arm3", "reach", (0, 1), iterations=2, demos=2, T=20)
    skill = learn_skill(spec, tmp_path)
    assert set(skill.demo_iterations) == {0, 1}
    assert all(0 <= i <= spec.iterations for i in skill.demo_iterations.values())
    assert all(skill.X[m].shape[0] == spec.demos for m in spec.conditions)
    again = learn_skill(spec, tmp_path)
    assert again.demo_iterations == skill.demo_iterations
    assert all((again.X[m] == skill.X[m]).all() for m in spec.conditions)
