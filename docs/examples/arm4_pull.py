"""An example plugin: a robot pair the paper did not try on one of its tasks (docs/extending.md).

    python run_local.py --plugins docs/examples/arm4_pull.py --experiment arm4_pull --inproc

``arm4_pull``: the 4-link torque arm learns pull (the block on its rail, seen by the sparse cost
only through the block's joint) from the 3-link arm's demonstrations, through an embedding
learned on reach, push and peg, with button's settings (α = 1, the target's KL step 2). Nothing
was tuned for it.
"""

from common.envs import allow_pair
from common.run.experiment import AlphaSchedule, ExperimentSpec, register_experiment

allow_pair("arm4", "pull")   # arm4 may do pull: the task and the robot are the built-in ones
register_experiment(ExperimentSpec(
    name="arm4_pull", source_robot="arm3", target_robot="arm4",
    proxies=("reach", "push", "peg"), test_task="pull", alpha=AlphaSchedule(1.0), kl_step=2.0))
