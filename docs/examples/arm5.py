"""An example plugin: a robot of our own (docs/extending.md).

    python run_local.py --plugins docs/examples/arm5.py --experiment arm5_button --inproc

``arm5``: a planar 5-link torque arm of arm3's reach (``arm5.xml`` beside this file), doing
reach, push, peg and button. ``arm5_button``: it learns the button from arm3's demonstrations
through an embedding learned on reach, push and peg, with button's settings (α = 1, the
target's KL step 2). Nothing was tuned for it.
"""

from pathlib import Path

from common.envs import RobotSpec, register_robot
from common.envs.registry import allow_pair
from common.run.experiment import AlphaSchedule, ExperimentSpec, register_experiment

register_robot(RobotSpec(
    name="arm5",
    fragments=(str(Path(__file__).resolve().with_name("arm5.xml")),),
    joints=("shoulder", "elbow", "wrist1", "wrist2", "wrist3"),
    actuation="torque",
    home=(-1.9, 1.9, 1.0, 0.8, 0.6),
    pd_gains=(3.0, 0.3),
))
for task in ("reach", "push", "peg", "button"):
    allow_pair("arm5", task)
register_experiment(ExperimentSpec(
    name="arm5_button", source_robot="arm3", target_robot="arm5",
    proxies=("reach", "push", "peg"), test_task="button", alpha=AlphaSchedule(1.0), kl_step=2.0))
