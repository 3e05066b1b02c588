"""The paper's transfer experiments and the options of one run, shared by the in-process
runner and the services (which learn exactly the same skills and embeddings).

    button:     arm3 → arm4, proxies reach / push / peg, test skill ``button``.
    pull:       arm3 → tendon3, proxy reach, test skill ``pull``; the transfer weight decays.
    push-image: arm3 → arm4, proxy reach, test skill ``blockpush``, seen through a camera: the
                embedding maps frames to feature points (paper §5.4).
    push-state: the same transfer with the state embedding (what the camera costs).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, fields, replace
from pathlib import Path

from common.embedding.pairing import check_min_gain
from common.embedding.registry import (
    CANONICAL_METHODS,
    canonical_method_names,
    check_velocity_weight,
    method_names,
)
from common.embedding.registry import METHODS as EMBEDDING_METHODS
from common.envs import Env, make_env
from common.run.checks import at_least, fraction, positive, rule, writable_dir
from common.run.experiments import (
    DYNAMICS_PRIORS,
    EXPERIMENTS,
    INIT_POLICIES,
    AlphaSchedule,
    ExperimentSpec,
    register_experiment,
)
from common.run.options import Options, add_options, check_fields, option
from common.run.plugins import PLUGINS_HELP, add_plugin_args, load_plugins, plugins_in_argv
from common.trajopt.algorithm import ILQGConfig, check_keep_solved_from
from common.trajopt.defaults import config_for

METHODS = (*EMBEDDING_METHODS, "shaped")
"""The built-in methods of a run; `method_choices` adds those plugins register."""
ALIGNMENTS = ("time", "dtw")
NO_EMBEDDING = ("none", "shaped")
"""The methods whose target uses no embedding and no source demonstration (the sparse cost
alone; the shaped cost)."""
TRANSFER_SCALES = ("unit", "raw")
def method_choices() -> tuple[str, ...]:
    """Every method a run may name: the embedding methods known now (built-in and
    registered: ``common.embedding.register_method``) and ``shaped``."""
    return (*method_names(), "shaped")


class LiveChoices:
    """argparse ``choices`` read when the options are parsed, not when the parser is made, so
    that what plugins register by then (:func:`parse_run_args`) is a valid choice."""

    def __init__(self, names: Callable[[], Iterable[str]]) -> None:
        self._names = names

    def __contains__(self, name: object) -> bool:
        return name in tuple(self._names())

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._names()))


EXPERIMENT_CHOICES = LiveChoices(lambda: EXPERIMENTS)
METHOD_CHOICES = LiveChoices(method_choices)


def _band(text: str) -> int | None:
    return None if text.lower() == "none" else int(text)


_band.__name__ = "int"   # argparse's "invalid int value" for a word that is neither


@dataclass(frozen=True)
class RunConfig:
    """One transfer run; each field is also a command-line option (:mod:`common.run.options`),
    its help declared here once."""

    experiment: str = option("button", "which experiment (button: arm3 → arm4; pull: arm3 → "
                             "tendon3; push-image: arm3 → arm4 through a camera; push-state: "
                             "the same with states).", choices=EXPERIMENT_CHOICES)
    method: str = option("ifs", "transfer method: ifs is the paper's; none learns from the "
                         "sparse cost alone; shaped trains the target on the shaped cost (an "
                         "upper bound).", choices=METHOD_CHOICES)
    alignment: str = option("time", "pairing of proxy states: time (same step) or dtw (EM with "
                            "dynamic time warping in the learned feature space).",
                            choices=ALIGNMENTS)
    proxies: tuple[str, ...] | None = option(None, "proxy tasks whose pairs train the "
                                             "embedding (default: the experiment's).",
                                             metavar="TASK")
    seed: int = option(0, "seed of every random draw of the run.", metavar="N",
                     check=at_least(0))
    # None: the experiment's own number, set when the config is made (__post_init__)
    iterations: int | None = option(None, "target iterations on the test task.", metavar="N",
                                    default_text=lambda: "the experiment's: " + ", ".join(
                                        f"{e.name} {e.iterations}" for e in EXPERIMENTS.values()),
                                    check=at_least(1))
    skill_iterations: int = option(15, "iLQG iterations of every known skill (proxies, source "
                                   "test skill).", metavar="N", check=at_least(1))
    # iLQG fits the dynamics to the samples: at least two, of at least one transition each
    samples: int = option(5, "target episodes per condition per iteration, at least 2.",
                          metavar="N", check=at_least(2))
    T: int = option(100, "steps per episode (dt = 0.05 s each), at least 2.", metavar="N",
                    check=at_least(2))
    alpha: float | None = option(None, "transfer weight α; given alone, constant (default: the "
                                 "experiment's schedule).", metavar="A",
                                 check=positive)
    late_alpha: float | None = option(None, "α from iteration decay_from on (default: the "
                                      "experiment's; none if alpha is given).", metavar="A",
                                      check=at_least(0))
    decay_from: int | None = option(None, "the 0-based target iteration where α becomes "
                                    "late_alpha (default: the experiment's).", metavar="I",
                                    check=at_least(0))
    transfer_scale: str = option(
        "unit", "unit divides the transfer cost by the spread of the source's feature targets "
        "(their total variance over steps and conditions), so that alpha means the same for "
        "every method whatever the scale of its feature space; raw uses alpha as is.",
        choices=TRANSFER_SCALES)
    dtw_rounds: int = option(3, "DTW re-pairing rounds when alignment is dtw, each followed by "
                             "a refit of the method from scratch on the new pairs (every method "
                             "alike: common.embedding.fit_embedding_em).", metavar="N",
                             check=at_least(0))
    dtw_band: int | None = option(None, "half-width in steps of the Sakoe-Chiba band that keeps "
                                  "the DTW re-pairing near the diagonal (none: unconstrained).",
                                  metavar="STEPS|none", parse=_band, default_text="none",
                                  check=at_least(0))
    dtw_min_gain: float = option(
        0.1, "a trajectory pair keeps its alignment unless DTW's re-pairing lowers its summed "
        "feature distance by more than this fraction, in [0, 1), and a re-pairing that changes "
        "nothing ends the DTW rounds (0: DTW's always; 0.1 was chosen on tuning seeds: "
        "docs/results/dtw-min-gain).", metavar="G", check=rule(check_min_gain))
    embedding_epochs: int = option(200, "training epochs of the learned embedding (ifs, "
                                   "direct).", metavar="N", check=at_least(1))
    embedding_holdout: float = option(
        0.0, "share, in [0, 1), of ifs's training pairs held out (seeded) to stop its training "
        "early once their loss stops falling (0: off, every epoch runs).", metavar="H",
        check=fraction)
    embedding_members: int | None = option(
        None, "fits of the method (seeds seed + 1000·k) whose mean transfer cost guides the "
        "target, an ensemble.", metavar="K", default_text=lambda: _per_experiment(
            "embedding_members"), check=at_least(1))
    velocity_weight: float | None = option(
        None, "scale, in (0, 1], of the velocity half of each agent state relative to the "
        "positions' after the embedding's per-dimension normalisation.", metavar="W",
        default_text=lambda: _per_experiment("velocity_weight"),
        check=rule(check_velocity_weight))
    cca_dim: int | None = option(
        None, "canonical directions that cca and kcca-* keep, the most correlated first "
        "(default: all of them, min(d_S, d_T), 6 on both experiments; the paper does not say; "
        "other methods ignore it, but for those a plugin registers reads_cca_dim). cca keeps "
        "at most min(d_S, d_T); a kernel CCA has as many directions as its subsample of pairs, "
        "so kcca-* keep what is asked.", metavar="K", check=at_least(1))
    keep_solved_from: int | None = option(
        None, "from this target iteration on (1-based), a test condition whose samples all "
        "succeeded and then not all goes back to the policy that solved it, with half the step "
        "(common.trajopt.ILQGConfig.keep_solved_from; default: off; 8 measured on pull in "
        "docs/results/pull-keep-solved: +0.05 at iteration 15 on tuning seeds, not adopted by "
        "its rule).", metavar="K", check=rule(check_keep_solved_from))
    init_policy: str | None = option(
        None, "the target's initial policy: pd holds its initial pose; decoded tracks, with a "
        "PD controller, the target states that g read backwards gives for the source's feature "
        "targets (every method with a transfer term alike; none and shaped start from pd).",
        choices=INIT_POLICIES, default_text=lambda: _per_experiment("init_policy", "s"))
    init_gain: float | None = option(
        None, "factor on the robot's PD gains of the decoded initial policy.", metavar="G",
        default_text=lambda: _per_experiment("init_gain"), check=positive)
    dynamics_prior: str | None = option(
        None, "the target's dynamics prior before its first samples: fresh starts empty; "
        "proxies pre-fills its Gaussian mixture with the target robot's own proxy-skill demos "
        "(the same robot's dynamics, the test task's object at rest), for every method alike.",
        choices=DYNAMICS_PRIORS, default_text=lambda: _per_experiment("dynamics_prior", "s"))
    image_size: int | None = option(
        None, "side in pixels of the square camera frames of an image experiment (push-image; "
        "small sizes make quick tests). A state experiment has none.", metavar="PX",
        default_text=lambda: _per_experiment_image(), check=at_least(4))
    plugins: tuple[str, ...] = option((), PLUGINS_HELP, metavar="MODULE_OR_FILE")
    out: Path = option(Path("runs/latest"), "output folder for results.json and curve.png.",
                       metavar="DIR", check=writable_dir)
    cache: Path = option(Path("runs/cache"), "folder caching learned skills across runs.",
                         metavar="DIR", check=writable_dir)

    def __post_init__(self) -> None:
        load_plugins(self.plugins)   # what they register is what the rest is checked against
        _choose("experiment", self.experiment, tuple(EXPERIMENTS))
        if self.iterations is None:   # the one default: the experiment's own number
            object.__setattr__(self, "iterations", self.spec.iterations)
        _choose("method", self.method, method_choices())
        _choose("alignment", self.alignment, ALIGNMENTS)
        _choose("transfer scale", self.transfer_scale, TRANSFER_SCALES)
        if self.init_policy is not None:
            _choose("initial policy", self.init_policy, INIT_POLICIES)
        if self.dynamics_prior is not None:
            _choose("dynamics prior", self.dynamics_prior, DYNAMICS_PRIORS)
        for p in self.proxies or ():
            _choose("proxy", p, self.spec.proxies)
        if self.image_size is not None and self.spec.image_size is None:
            raise ValueError(f"--image-size: experiment {self.experiment!r} sees states, "
                             "not images")
        if self.frame_size is not None and (self.init_policy == "decoded"
                                            or self.dynamics_prior == "proxies"):
            raise ValueError("an image experiment starts from pd with a fresh dynamics prior: "
                             "g of a frame has no Jacobian in the state to decode through, "
                             "and the proxies' demos carry no feature points")
        check_fields(self)   # each option's declared check: the command line's rules

    @property
    def spec(self) -> ExperimentSpec:
        return EXPERIMENTS[self.experiment]

    @property
    def proxy_tasks(self) -> tuple[str, ...]:
        return tuple(self.proxies) if self.proxies else self.spec.proxies

    @property
    def uses_embedding(self) -> bool:
        """Whether the target's cost has a transfer term, so the run learns an embedding and
        the source's test skill (every method but those of ``NO_EMBEDDING``)."""
        return self.method not in NO_EMBEDDING

    @property
    def members(self) -> int:
        """How many fits make the embedding (the option, else the experiment's)."""
        return self.embedding_members or self.spec.embedding_members

    @property
    def velocities(self) -> float:
        """The velocity weight of the embedding's input (the option, else the experiment's)."""
        return self.spec.velocity_weight if self.velocity_weight is None else self.velocity_weight

    @property
    def target_init(self) -> str:
        """The target's initial policy (the option, else the experiment's); ``pd`` for a
        method without a transfer term, whose target has nothing to decode."""
        if not self.uses_embedding:
            return "pd"
        return self.init_policy or self.spec.init_policy

    @property
    def target_prior(self) -> str:
        """The target's dynamics prior (the option, else the experiment's)."""
        return self.dynamics_prior or self.spec.dynamics_prior

    @property
    def tracking_gain(self) -> float:
        """The decoded initial policy's gain factor (the option, else the experiment's)."""
        return self.spec.init_gain if self.init_gain is None else self.init_gain

    @property
    def frame_size(self) -> tuple[int, int] | None:
        """The camera frames' ``(height, width)`` of an image experiment (the option, else the
        experiment's), None for a state experiment."""
        side = self.image_size or self.spec.image_size
        return None if side is None else (side, side)

    @property
    def canonical_directions(self) -> int | None:
        """``cca_dim`` where the method reads it (CANONICAL_METHODS and methods registered
        ``reads_cca_dim``), else None: a run of another method is the same run whatever
        ``cca_dim`` says."""
        return self.cca_dim if self.method in canonical_method_names() else None

    @property
    def alpha_schedule(self) -> AlphaSchedule:
        """The experiment's schedule with the options given replacing its parts (``alpha``
        alone: constant)."""
        spec = self.spec.alpha
        late = self.late_alpha
        if late is None and self.alpha is None:
            late = spec.late_alpha
        return AlphaSchedule(spec.alpha if self.alpha is None else self.alpha, late,
                             spec.decay_from if self.decay_from is None else self.decay_from)

    def make_env(self, robot: str, task: str) -> Env:
        """An environment of this run (its episode length)."""
        return make_env(robot, task, T=self.T)

    def ilqg(self, env: Env) -> ILQGConfig:
        """The target's optimiser settings on ``env`` (its robot's PD gains, the experiment's
        update rejection and KL step, the run's keep_solved_from)."""
        return replace(config_for(env, num_samples=self.samples, seed=self.seed),
                       reject_worse=self.spec.reject_worse, kl_step=self.spec.kl_step,
                       keep_solved_from=self.keep_solved_from)


def _choose(what: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"unknown {what} {value!r}; choose one of {', '.join(choices)}")


SIZE_OPTIONS = ("skill_iterations", "samples", "T", "dtw_rounds", "embedding_epochs")
"""The integer options that size a run, shared by every command."""
TARGET_OPTIONS = ("alpha", "late_alpha", "decay_from", "transfer_scale", "keep_solved_from",
                  "init_policy", "init_gain", "dynamics_prior")
"""The target's options (the transfer weight's schedule, the optimiser, its initial policy
and dynamics prior), shared likewise."""
EMBEDDING_OPTIONS = ("dtw_band", "dtw_min_gain", "embedding_members", "velocity_weight",
                     "cca_dim", "embedding_holdout", "image_size")
"""The embedding's options, shared likewise."""
RUN_GROUPS = (("what to run", ("experiment", "method", "alignment", "proxies", "seed",
                               "iterations")),
              ("sizes", SIZE_OPTIONS),
              ("the target: transfer weight and optimiser", TARGET_OPTIONS),
              ("the embedding", EMBEDDING_OPTIONS))


def _per_experiment(name: str, form: str = "g") -> str:
    """An experiment-dependent default in words: "the experiment's: button 1, pull 3"."""
    return "the experiment's: " + ", ".join(f"{e.name} {getattr(e, name):{form}}"
                                            for e in EXPERIMENTS.values())


def _per_experiment_image() -> str:
    return "the experiment's: " + ", ".join(f"{e.name} {e.image_size}" for e in
                                            EXPERIMENTS.values() if e.image_size is not None)


def add_run_args(parser: argparse.ArgumentParser) -> None:
    """Every option of :class:`RunConfig`, in groups."""
    for title, names in RUN_GROUPS:
        add_options(parser.add_argument_group(title), RunConfig, names)
    files = parser.add_argument_group("plugins and files")
    add_plugin_args(files)
    add_options(files, RunConfig, ("out", "cache"))


def parse_run_args(parser: argparse.ArgumentParser, argv: list[str] | None = None,
                   whole: bool = True) -> argparse.Namespace:
    """``parser.parse_args(argv)`` after importing the plugins ``argv`` names, so that an
    experiment they register is a valid ``--experiment``; with ``whole``, the options together
    must make a RunConfig (e.g. a proxy of the experiment), else argparse's ``error:`` and exit
    2 (a script that registers what its options name later checks them then)."""
    load_plugins(plugins_in_argv(argv))
    ns = parser.parse_args(argv)
    if whole:
        try:
            run_config_from_args(ns)
        except ValueError as exc:
            parser.error(str(exc))
    return ns


def run_config_from_args(ns: argparse.Namespace) -> RunConfig:
    """The RunConfig the parsed options describe."""
    names = {f.name for f in fields(RunConfig)}
    kwargs = {k: v for k, v in vars(ns).items() if k in names}
    for name in ("proxies", "plugins"):
        if kwargs.get(name):
            kwargs[name] = tuple(kwargs[name])
    return RunConfig(**kwargs)


def run_config_argv(cfg: RunConfig) -> list[str]:
    """The command-line options that give ``cfg`` back through ``add_run_args``."""
    argv: list[str] = []
    for f in fields(cfg):
        value = getattr(cfg, f.name)
        if value is None or value == ():
            continue
        flag = "--" + f.name.replace("_", "-")
        if isinstance(value, tuple):
            argv += [flag, *map(str, value)]
        else:
            argv += [flag, str(Path(value).resolve()) if isinstance(value, Path) else str(value)]
    return argv


__all__ = ["ALIGNMENTS", "CANONICAL_METHODS", "DYNAMICS_PRIORS", "EMBEDDING_OPTIONS",
           "EXPERIMENTS",
           "EXPERIMENT_CHOICES", "INIT_POLICIES", "METHODS", "METHOD_CHOICES", "NO_EMBEDDING",
           "RUN_GROUPS",
           "SIZE_OPTIONS", "TARGET_OPTIONS", "TRANSFER_SCALES", "LiveChoices", "method_choices",
           "AlphaSchedule", "ExperimentSpec", "Options", "RunConfig", "add_options",
           "add_plugin_args", "add_run_args", "parse_run_args", "register_experiment",
           "run_config_argv", "run_config_from_args"]
