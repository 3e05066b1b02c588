"""The experiments (which robots, proxy skills, test skill and defaults each run has) and the
one way to add one (:func:`register_experiment`); :mod:`common.run.experiment` holds the
options of one run.
"""

from __future__ import annotations

from dataclasses import dataclass

from common.embedding.registry import check_velocity_weight
from common.envs import PAIRS, ROBOTS
from common.names import check_new_name

DYNAMICS_PRIORS = ("fresh", "proxies")
"""The target's dynamics prior before its first samples: ``fresh`` (empty, GPS's) or
``proxies``, the GMM pre-filled with the target robot's own proxy-skill demos
(:func:`common.run.pipeline.prefill_prior`), for every method alike."""
INIT_POLICIES = ("pd", "decoded")
"""The target's initial policy: ``pd`` holds its initial pose (GPS's initialisation);
``decoded`` tracks the agent states that g read backwards gives for the source's feature
targets (:func:`common.embedding.decode_states`), for every method with a transfer term."""


@dataclass(frozen=True)
class AlphaSchedule:
    """The transfer weight α per target iteration: ``alpha`` before iteration ``decay_from``
    (0-based), ``late_alpha`` from then on (``None``: no decay)."""

    alpha: float = 1.0
    late_alpha: float | None = None
    decay_from: int = 8

    def at(self, iteration: int) -> float:
        if self.late_alpha is not None and iteration >= self.decay_from:
            return self.late_alpha
        return self.alpha


@dataclass(frozen=True)
class ExperimentSpec:
    """Which robots, which proxy skills, which test skill, the default transfer weight,
    whether the target's iLQG rejects updates that made its fitted cost worse, its KL step,
    its initial policy (``INIT_POLICIES``) and that policy's gain factor on the robot's PD
    gains, its dynamics prior (``DYNAMICS_PRIORS``), and by default how many fits of the
    embedding make the run's ensemble, how loud the velocities are in the embedding's input
    (``EmbeddingConfig.velocity_weight``) and how many target iterations a run takes when the
    command line does not say (``run_local.py``, the services and the sweeps alike)."""

    name: str
    source_robot: str
    target_robot: str
    proxies: tuple[str, ...]
    test_task: str
    alpha: AlphaSchedule
    reject_worse: bool = False
    kl_step: float = 1.0
    embedding_members: int = 1
    velocity_weight: float = 1.0
    iterations: int = 10
    init_policy: str = "pd"
    init_gain: float = 1.0
    dynamics_prior: str = "fresh"
    image_size: int | None = None
    """The side in pixels of the square camera frames that the embedding sees instead of the
    agent states (the image experiment, paper §5.4); None: a state experiment."""


EXPERIMENTS = {
    # button's KL step was chosen on tuning seeds 100-109 (docs/results/button-target-variants),
    # its decoded start with three times the PD gains on seeds 100-119 (results/learn-faster)
    "button": ExperimentSpec("button", "arm3", "arm4", ("reach", "push", "peg"), "button",
                             AlphaSchedule(1.0), kl_step=2.0, iterations=15,
                             init_policy="decoded", init_gain=3.0),
    # pull's schedule and reject_worse were chosen on tuning seeds 100-103 and 105
    # (docs/results/pull-alpha-tuning), its three embedding members on seeds 100-103 and
    # 105-119 (docs/results/pull-target-variants), its velocity weight on seeds 100-103 and
    # 105-119 (docs/results/velocity-weight: 0.3, then 0.1), its decoded start with the PD
    # gains on seeds 100-119 (docs/results/learn-faster)
    "pull": ExperimentSpec("pull", "arm3", "tendon3", ("reach",), "pull",
                           AlphaSchedule(10.0, late_alpha=5.0, decay_from=12), reject_worse=True,
                           embedding_members=3, velocity_weight=0.1, iterations=20,
                           init_policy="decoded", init_gain=1.0),
    # the paper's image experiment (§5.4): f = g a conv net with feature points on 64 px frames
    # of one fixed camera; the target's state carries the points of the frame of each step
    "push-image": ExperimentSpec("push-image", "arm3", "arm4", ("reach",), "blockpush",
                                 AlphaSchedule(1.0), iterations=15, image_size=64),
    # the same transfer with the state embedding: what seeing through a camera costs
    "push-state": ExperimentSpec("push-state", "arm3", "arm4", ("reach",), "blockpush",
                                 AlphaSchedule(1.0), iterations=15),
}


def register_experiment(spec: ExperimentSpec) -> None:
    """Add ``spec`` to :data:`EXPERIMENTS` (a plugin's way to a new experiment:
    docs/extending.md). Raises ValueError if the name is taken or not letters, digits, ``_``
    and ``-`` (as the built-in ``push-image``), or a robot cannot do one of its tasks
    (register those first: :mod:`common.envs.registry`)."""
    check_new_name("experiment", spec.name, EXPERIMENTS, also="_-")
    if not spec.proxies or spec.test_task in spec.proxies:
        raise ValueError(f"experiment {spec.name!r}: needs proxy tasks, and its test task "
                         f"{spec.test_task!r} not among them")
    for robot in (spec.source_robot, spec.target_robot):
        if robot not in ROBOTS:
            raise ValueError(f"experiment {spec.name!r}: unknown robot {robot!r}")
        for task in (*spec.proxies, spec.test_task):
            if (robot, task) not in PAIRS:
                raise ValueError(f"experiment {spec.name!r}: {robot} does not do {task!r} "
                                 "(register the task for it first)")
    if spec.alpha.alpha <= 0 or spec.kl_step <= 0 or spec.embedding_members < 1:
        raise ValueError(f"experiment {spec.name!r}: needs alpha > 0, kl_step > 0 and "
                         "embedding_members >= 1")
    check_velocity_weight(spec.velocity_weight)
    if spec.init_policy not in INIT_POLICIES or spec.init_gain <= 0 or \
            spec.dynamics_prior not in DYNAMICS_PRIORS:
        raise ValueError(f"experiment {spec.name!r}: init_policy must be one of "
                         f"{', '.join(INIT_POLICIES)}, init_gain > 0 and dynamics_prior one "
                         f"of {', '.join(DYNAMICS_PRIORS)}")
    if spec.image_size is not None and (spec.image_size < 4 or spec.init_policy != "pd"
                                        or spec.dynamics_prior != "fresh"):
        raise ValueError(f"experiment {spec.name!r}: an image experiment needs image_size >= 4 "
                         "and starts from pd with a fresh dynamics prior")
    EXPERIMENTS[spec.name] = spec
