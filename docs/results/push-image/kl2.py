"""Tuning candidate C of docs/results/push-image: push-image with a KL step of 2 (button's).

    python run_local.py --inproc --plugins docs/results/push-image/kl2.py \\
        --experiment push-image-kl2 --seed 100
"""

from dataclasses import replace

from common.run.experiments import EXPERIMENTS, register_experiment

if "push-image-kl2" not in EXPERIMENTS:
    register_experiment(replace(EXPERIMENTS["push-image"], name="push-image-kl2", kl_step=2.0))
