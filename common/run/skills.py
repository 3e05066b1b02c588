"""Skills a robot already knows: iLQG policies trained on a task's shaped cost, and the
"optimal" trajectories they produce, cached on disk so that a second run reuses them.

Both the in-process experiment and the source/target services learn proxy skills (and the
source its test skill) through :func:`learn_skill`. A skill's demonstrations come, per
condition, from the policy that did best on that condition: the iteration whose episodes
succeeded most often (the final policies, drawn once more as demos, win ties), so that a late
iLQG step that loses a condition does not leave the source with failed demonstrations.

A cache entry is a folder named by a hash of the :class:`SkillSpec`; it holds ``demos.npz``
(the trajectories), ``policies.npz`` (the chosen linear-Gaussian policies; both read without
pickle) and ``skill.json`` (the spec, the per-iteration success and cost, the iteration each
condition's demos come from). ``policies.npz`` is written last and marks a complete entry.
An entry that does not read back (truncated, garbage, another format) is said, put aside and
learned again: a bad cache costs time, never the run.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from common.envs import ROBOTS, TASKS, make_env
from common.envs.model import model_digest
from common.files import UNREADABLE, UnreadableFileError, read_json, read_npz
from common.run.fingerprint import code_fingerprint
from common.run.versions import SKILL_PACKAGES, package_versions
from common.trajectory import Trajectory
from common.trajopt.algorithm import ILQG, ILQGConfig, IterationLog
from common.trajopt.defaults import config_for
from common.trajopt.io import load_policies, save_policies
from common.trajopt.policy import LinearGaussianPolicy
from common.trajopt.sampling import sample_condition

SKILL_FORMAT = 3
log = logging.getLogger("common.run.skills")


@dataclass(frozen=True)
class SkillSpec:
    """What to learn and how; its hash names the cache entry.

    Attributes:
        robot, task: which robot learns which task.
        cost: the cost kind it learns from (``shaped`` for every known skill).
        conditions: the task conditions trained (one policy each).
        iterations: iLQG iterations.
        demos: trajectories kept per condition, from each condition's best policy.
        seed: seed of the optimiser and of the demos' noise.
        T: episode length.
        ilqg: the optimiser's hyper-parameters (its seed is replaced by ``seed``); default: the
            defaults with the robot's own PD gains (``common.trajopt.defaults.config_for``).
    """

    robot: str
    task: str
    conditions: tuple[int, ...]
    cost: str = "shaped"
    iterations: int = 15
    demos: int = 5
    seed: int = 0
    T: int = 100
    ilqg: ILQGConfig | None = None

    def key(self) -> str:
        """A short stable hash of everything that changes the result: the spec, the code and
        models that learn it (so an edited task or optimiser never reuses stale skills; the
        robot's and task's specs and XML too, for those registered from outside), and
        the versions of MuJoCo and numpy (another simulator learns another skill)."""
        blob = json.dumps({"format": SKILL_FORMAT, "code": code_fingerprint(),
                           "model": model_digest(ROBOTS[self.robot], TASKS[self.task]),
                           "versions": package_versions(SKILL_PACKAGES), **asdict(self)},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def entry_name(self) -> str:
        """The cache folder's name: readable, and unique through the hash."""
        return f"{self.robot}-{self.task}-{self.key()}"


@dataclass(frozen=True, eq=False)
class Skill:
    """A learned skill: per condition, the full states ``[N, T, dX]`` and actions of its demos,
    whether each succeeded, the training curve, the policies the demos came from, and the
    iteration of each (``spec.iterations``: the final policies)."""

    spec: SkillSpec
    X: dict[int, np.ndarray]
    U: dict[int, np.ndarray]
    success: dict[int, np.ndarray]
    success_curve: tuple[float, ...]
    cost_curve: tuple[float, ...]
    policies: dict[int, LinearGaussianPolicy]
    demo_iterations: dict[int, int]

    @property
    def success_rate(self) -> float:
        """Share of the demos that succeed."""
        return float(np.mean(np.concatenate(list(self.success.values()))))


def learn_skill(spec: SkillSpec, cache_dir: Path | None = None,
                progress: Callable[[str], None] | None = None) -> Skill:
    """Train the skill (or load it from ``cache_dir`` when the same spec ran before)."""
    entry = None if cache_dir is None else Path(cache_dir) / spec.entry_name()
    say = progress or (lambda _msg: None)
    if entry is not None and (entry / "policies.npz").is_file():
        try:
            return _load(entry, spec)
        except UNREADABLE as exc:
            _put_aside(entry)
            log.warning("skill cache entry %s is unreadable (%s): learning it again", entry, exc)
            say(f"skill cache entry {entry} is unreadable ({exc}): learning it again")
    env = make_env(spec.robot, spec.task, T=spec.T)
    base = config_for(env) if spec.ilqg is None else spec.ilqg
    opt = ILQG(env, spec.conditions, replace(base, seed=spec.seed))
    costs = {m: env.cost(spec.cost, m) for m in spec.conditions}
    logs: list[IterationLog] = []
    best = _BestDemos(env, spec.demos)
    for _ in range(spec.iterations):
        policies, t0 = opt.policies, time.perf_counter()
        samples = opt.sample()
        logs.append(opt.update(samples, costs, sample_s=time.perf_counter() - t0))
        best.offer(logs[-1].iteration, policies, samples)
        say(f"{spec.robot}/{spec.task} iteration {logs[-1].iteration + 1}/{spec.iterations}: "
            f"success {logs[-1].success_rate:.2f}, cost {logs[-1].cost:.3g}")
    best.offer(spec.iterations, opt.policies, rollouts(env, opt.policies, spec, spec.demos))
    skill = best.skill(spec, logs, lambda m, pol: rollouts(env, {m: pol}, spec, spec.demos)[m])
    if entry is not None:
        _save(entry, skill)
    return skill


@dataclass(frozen=True)
class _Candidate:
    """One condition's policy of one iteration, its episodes and their success flags."""

    iteration: int
    policy: LinearGaussianPolicy
    episodes: tuple[Trajectory, ...]
    successes: np.ndarray


class _BestDemos:
    """Per condition, the policy whose episodes succeeded most often so far (a later one wins a
    tie), with those episodes: the skill's demos come from it."""

    def __init__(self, env, demos: int) -> None:
        self.env, self.demos = env, demos
        self.best: dict[int, _Candidate] = {}

    def candidate(self, iteration: int, policy: LinearGaussianPolicy,
                  episodes: Sequence[Trajectory]) -> _Candidate:
        """``policy``'s ``episodes`` with their success flags."""
        ok = np.array([self.env.success(tr) for tr in episodes], dtype=bool)
        return _Candidate(iteration, policy, tuple(episodes), ok)

    def offer(self, iteration: int, policies: Mapping[int, LinearGaussianPolicy],
              episodes: Mapping[int, list[Trajectory]]) -> None:
        """Episodes of ``iteration``'s policies (``policies[m]`` produced ``episodes[m]``)."""
        for m, eps in episodes.items():
            new, held = self.candidate(iteration, policies[m], eps), self.best.get(m)
            if held is None or new.successes.mean() >= held.successes.mean():
                self.best[m] = new

    def skill(self, spec: SkillSpec, logs: list[IterationLog],
              draw: Callable[[int, LinearGaussianPolicy], list[Trajectory]]) -> Skill:
        """The skill made of each condition's best candidate; a candidate with another number
        of episodes than ``demos`` (the optimiser's ``num_samples`` differs) is drawn again
        with ``draw``."""
        for m, c in self.best.items():
            if len(c.episodes) != self.demos:
                self.best[m] = self.candidate(c.iteration, c.policy, draw(m, c.policy))
        chosen = {m: self.best[m] for m in spec.conditions}
        return Skill(spec, {m: np.stack([tr.X for tr in c.episodes]) for m, c in chosen.items()},
                     {m: np.stack([tr.U for tr in c.episodes]) for m, c in chosen.items()},
                     {m: c.successes for m, c in chosen.items()},
                     tuple(lg.success_rate for lg in logs), tuple(lg.cost for lg in logs),
                     {m: c.policy for m, c in chosen.items()},
                     {m: c.iteration for m, c in chosen.items()})


def rollouts(env, policies: Mapping[int, LinearGaussianPolicy], spec: SkillSpec, n: int,
             seed_offset: int = 0) -> dict[int, list[Trajectory]]:
    """``n`` noisy episodes of each condition's policy in ``policies``; ``seed_offset`` > 0
    draws episodes that no demo used (held-out trajectories for diagnostics)."""
    smooth = (config_for(env) if spec.ilqg is None else spec.ilqg).noise_smooth_sigma
    return {m: sample_condition(env, pol, m, n, spec.seed + seed_offset, spec.iterations, smooth)
            for m, pol in policies.items()}


def heldout_rollouts(skill: Skill, n: int, seed_offset: int = 1000
                     ) -> dict[int, list[Trajectory]]:
    """Fresh episodes of a skill's policies, with noise no demo used."""
    env = make_env(skill.spec.robot, skill.spec.task, T=skill.spec.T)
    return rollouts(env, skill.policies, skill.spec, n, seed_offset)


def _save(entry: Path, skill: Skill) -> None:
    """Write the entry into a new folder beside it, then rename that into place, so that no
    process reads half an entry and two that learned the same skill at once (two target
    services of one robot, the workers of a parallel sweep) leave one whole entry: the first
    to finish keeps its own, the other's (the same skill: it is seeded) is dropped. A partial
    entry left by an older version is replaced."""
    entry.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{entry.name}.", dir=entry.parent))
    try:
        tmp.chmod(0o755)
        _write_entry(tmp, skill)
        if entry.is_dir() and not (entry / "policies.npz").is_file():
            shutil.rmtree(entry, ignore_errors=True)
        try:
            tmp.rename(entry)
        except OSError:
            if not (entry / "policies.npz").is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _write_entry(entry: Path, skill: Skill) -> None:
    arrays = {}
    for m in skill.spec.conditions:
        arrays.update({f"X{m}": skill.X[m], f"U{m}": skill.U[m], f"ok{m}": skill.success[m]})
    np.savez(entry / "demos.npz", format=np.array(SKILL_FORMAT), **arrays)
    meta = {"format": SKILL_FORMAT, "spec": asdict(skill.spec),
            "success_curve": skill.success_curve, "cost_curve": skill.cost_curve,
            "demo_iterations": {str(m): i for m, i in skill.demo_iterations.items()}}
    (entry / "skill.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    save_policies(entry / "policies.npz", skill.policies)


def cached_skill(spec: SkillSpec, cache_dir: Path) -> Skill | None:
    """The skill ``cache_dir`` holds for ``spec`` (never learned here); None if it holds none,
    or only an unreadable entry (said in the log; :func:`learn_skill` replaces it)."""
    entry = Path(cache_dir) / spec.entry_name()
    if not (entry / "policies.npz").is_file():
        return None   # policies.npz is written last: no entry, or a partial one
    try:
        return _load(entry, spec)
    except UNREADABLE as exc:
        log.warning("skill cache entry %s is unreadable (%s)", entry, exc)
        return None


def _put_aside(entry: Path) -> None:
    """Drop an unreadable entry: renamed first (atomic: a process reading it meanwhile sees a
    whole entry or none), then removed."""
    aside = entry.with_name(f".{entry.name}.unreadable-{os.getpid()}")
    try:
        entry.rename(aside)
    except OSError:   # gone already (another process put it aside)
        return
    shutil.rmtree(aside, ignore_errors=True)


def _load(entry: Path, spec: SkillSpec) -> Skill:
    """The entry's skill; UnreadableFileError or another of ``UNREADABLE`` if a file of it is
    missing, truncated, garbage, of another format, or does not fit ``spec``."""
    meta, demos = read_json(entry / "skill.json"), read_npz(entry / "demos.npz")
    version = int(demos["format"]) if "format" in demos else None
    if version != SKILL_FORMAT or meta.get("format") != SKILL_FORMAT:
        raise UnreadableFileError(f"{entry}: skill format {version}, expected {SKILL_FORMAT}")
    X = {m: demos[f"X{m}"] for m in spec.conditions}
    U = {m: demos[f"U{m}"] for m in spec.conditions}
    ok = {m: demos[f"ok{m}"].astype(bool) for m in spec.conditions}
    policies = load_policies(entry / "policies.npz")
    if any(m not in policies for m in spec.conditions):
        raise UnreadableFileError(f"{entry}: policies.npz lacks a condition of {spec.conditions}")
    return Skill(spec, X, U, ok, tuple(meta["success_curve"]), tuple(meta["cost_curve"]),
                 policies, {int(m): int(i) for m, i in meta["demo_iterations"].items()})
