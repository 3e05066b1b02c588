"""An example plugin: a test task and an experiment of our own (docs/extending.md).

    python run_local.py --plugins docs/examples/late_reach.py --experiment late_reach --inproc

``late_reach``: reach the red target, seen by the sparse cost only in the episode's last tenth
(the shaped cost, which the source learns its demonstrations from, sees it throughout), at
targets farther out than the ``reach`` proxy's. The experiment transfers it from arm3 to arm4
through an embedding learned on push and peg alone, so reach is no proxy. It shows the
mechanism; it is not one of the paper's experiments and nothing was tuned for it. Its sparse
cost still sees the hand's distance over the last tenth, which is gradient enough for arm4 to
learn it without transfer too (docs/extending.md has the figures).
"""

from common.envs import register_task
from common.envs.tasks import Placement, PointSuccess, PointTerm, TaskSpec
from common.run.experiment import AlphaSchedule, ExperimentSpec, register_experiment

LATE_REACH = TaskSpec(
    name="late_reach",
    fragment="reach.xml",              # an asset name, or the absolute path of your own XML
    tool=None,
    object_joints=(),                  # no object: the task state is empty
    points=("ee",),
    placements=tuple(Placement(angle, radius) for angle, radius in (
        (-35, 0.66), (-5, 0.70), (25, 0.64), (50, 0.68),      # conditions 0-3: training
        (-20, 0.68), (10, 0.66), (38, 0.70), (-50, 0.64))),   # 4-7: held out, the test
    shaped=(PointTerm("ee", "target"),),
    sparse=(PointTerm("ee", "target", 1.0, (0.9, 1.0)),),
    success=PointSuccess("ee", "target", 0.05),
)

register_task(LATE_REACH, robots=("arm3", "arm4"))
register_experiment(ExperimentSpec(
    name="late_reach", source_robot="arm3", target_robot="arm4", proxies=("push", "peg"),
    test_task="late_reach", alpha=AlphaSchedule(1.0), kl_step=2.0))
