"""The steps of one transfer run, each a plain function, so that the in-process runner and the
three services compose the very same code:

1. both robots learn their proxy skills on the training conditions (:func:`proxy_skills`),
2. the source learns the test skill on the held-out conditions (:func:`source_test_skill`),
3. the proxy trajectories' agent states become :class:`~common.embedding.ProxyData`,
4. the embedding is fitted on a time or DTW pairing (:func:`learn_embedding`),
5. the target learns the test skill from its sparse cost plus the transfer cost
   (:func:`target_costs` each iteration, fed to the :class:`~common.trajopt.algorithm.ILQG`
   that :func:`target_optimizer` starts).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np

from common.costs import Cost, SumCost
from common.embedding import (
    Embedding,
    EmbeddingConfig,
    FitResult,
    IFSConfig,
    ProxyData,
    TrajKey,
    decode_states,
    feature_cost,
    fit_embedding_em,
    mean_source_features,
    mean_step_offset,
    time_pairing,
    transfer_cost,
)
from common.envs import make_env
from common.envs.env import Env
from common.envs.observed import ObservedEnv
from common.envs.render import WORKSPACE_CAMERA, gl_info
from common.run.embedding_cache import cached_fit, data_digest
from common.run.experiment import RunConfig
from common.run.images import flat, image_proxy_data, observed_env, render_demos
from common.run.results import RunResults
from common.run.skills import Skill, SkillSpec, learn_skill
from common.trajopt.algorithm import ILQG, ConditionState, IterationLog, tracking_policy

log = logging.getLogger(__name__)
Say = Callable[[str], None]


def _quiet(_msg: str) -> None:
    pass


def skill_spec(cfg: RunConfig, robot: str, task: str, conditions: Sequence[int]) -> SkillSpec:
    """The spec of a known skill of this run (shared by every method, so cached once)."""
    return SkillSpec(robot, task, tuple(conditions), "shaped", cfg.skill_iterations,
                     demos=cfg.samples, seed=cfg.seed, T=cfg.T)


def proxy_specs(cfg: RunConfig, robot: str) -> dict[str, SkillSpec]:
    """What ``robot``'s proxy skills are: one spec per proxy task, on the training conditions."""
    return {task: skill_spec(cfg, robot, task, cfg.make_env(robot, task).train_conditions)
            for task in cfg.proxy_tasks}


def proxy_skills(cfg: RunConfig, robot: str, say: Say = _quiet) -> dict[str, Skill]:
    """``robot``'s proxy skills on the training conditions, learned or loaded from the cache."""
    out = {}
    for task, spec in proxy_specs(cfg, robot).items():
        out[task] = learn_skill(spec, cfg.cache, say)
        say(f"{robot}/{task}: proxy skill ready, demo success {out[task].success_rate:.2f}")
    return out


def source_test_skill(cfg: RunConfig, say: Say = _quiet) -> Skill:
    """The source's test skill on the held-out conditions (its shaped cost)."""
    spec = cfg.spec
    env = cfg.make_env(spec.source_robot, spec.test_task)
    skill = learn_skill(skill_spec(cfg, spec.source_robot, spec.test_task, env.test_conditions),
                        cfg.cache, say)
    say(f"{spec.source_robot}/{spec.test_task}: test skill ready, "
        f"demo success {skill.success_rate:.2f}")
    return skill


def agent_states(skill: Skill, condition: int) -> np.ndarray:
    """The agent-specific states ``[N, T, d]`` of a skill's demos in one condition."""
    env = make_env(skill.spec.robot, skill.spec.task, T=skill.spec.T)
    return skill.X[condition][:, :, env.agent_slice]


def trajectory_keys(skills: Mapping[str, Skill]) -> dict[TrajKey, np.ndarray]:
    """Every demo's agent states keyed by (task, condition, sample)."""
    out = {}
    for task, skill in skills.items():
        for m in skill.spec.conditions:
            for n, states in enumerate(agent_states(skill, m)):
                out[TrajKey(task, m, n)] = states
    return out


def proxy_data(cfg: RunConfig, source: Mapping[str, Skill], target: Mapping[str, Skill]
               ) -> ProxyData:
    """The embedding learner's input: agent-state demos of both robots on the proxy tasks
    (an image experiment's: their frames, :func:`common.run.images.image_proxy_data`)."""
    if cfg.frame_size is not None:
        return image_proxy_data(source, target, cfg.frame_size, cfg.spec.source_robot,
                                cfg.spec.target_robot)
    return ProxyData(trajectory_keys(source), trajectory_keys(target),
                     cfg.spec.source_robot, cfg.spec.target_robot)


EmbeddingChange = Callable[[EmbeddingConfig], EmbeddingConfig]
_EMBEDDING_CHANGES: list[EmbeddingChange] = []


def change_embedding_config(change: EmbeddingChange) -> None:
    """Make this process's runs fit their method with ``change(c)`` of the settings ``c`` that
    :func:`embedding_config` gives: the one way a study script (docs/results) tries a setting
    that has no option. The product itself never calls it."""
    _EMBEDDING_CHANGES.append(change)


def embedding_config(cfg: RunConfig) -> EmbeddingConfig:
    """Method settings of this run: epochs and ifs's early stop from the options, the number of
    ensemble members, the velocities' weight in the input, the canonical directions CCA and KCCA
    keep (then any study's :func:`change_embedding_config`). DTW's rounds are
    :func:`learn_embedding`'s, for every method alike, so each fit trains on the pairs it is
    given."""
    base = EmbeddingConfig()
    ifs = IFSConfig(epochs=cfg.embedding_epochs, holdout=cfg.embedding_holdout)
    config = replace(base, ifs=ifs, image=cfg.frame_size,
                     direct=replace(base.direct, epochs=cfg.embedding_epochs),
                     cca=replace(base.cca, feature_dim=cfg.canonical_directions),
                     kcca=replace(base.kcca, feature_dim=cfg.canonical_directions),
                     members=cfg.members, velocity_weight=cfg.velocities)
    for change in _EMBEDDING_CHANGES:
        config = change(config)
    return config


def learn_embedding(cfg: RunConfig, data: ProxyData, say: Say = _quiet) -> FitResult:
    """Fit the run's method on the proxy data's time pairs and, with DTW alignment, go on with
    the EM that every method shares (:func:`~common.embedding.fit_embedding_em`: re-pair in the
    whole embedding's feature space, refit from scratch; docs/results/dtw-refit compares it on
    pull's tuning seeds with the EM inside ifs's fit that came before it, removed since).

    A fit of the same data, settings and code is loaded from the run's cache instead
    (:mod:`common.run.embedding_cache`)."""
    method = "none" if cfg.method == "shaped" else cfg.method
    rounds = cfg.dtw_rounds if cfg.alignment == "dtw" and method != "none" else 0
    config = embedding_config(cfg)
    parts = {"method": method, "config": repr(config), "seed": cfg.seed, "rounds": rounds,
             "dtw_band": cfg.dtw_band, "dtw_min_gain": cfg.dtw_min_gain,
             "proxies": list(cfg.proxy_tasks), "data": data_digest(data)}
    fit, loaded = cached_fit(cfg.cache, parts, cfg.plugins, lambda: fit_embedding_em(
        method, data, time_pairing(data, cfg.proxy_tasks), config, cfg.seed, rounds,
        cfg.dtw_band, cfg.dtw_min_gain))
    members = f", {cfg.members} members" if cfg.members > 1 and method != "none" else ""
    taken = fit.pairing.version
    repairs = (f", {taken} re-pairing{'s' * (taken != 1)} taken, mean step offset "
               f"{mean_step_offset(fit.pairing):.2f}" if cfg.alignment == "dtw" else "")
    how = "loaded from the cache (fitted" if loaded else "fitted"
    say(f"embedding {method} ({cfg.alignment}{members}) {how} on {fit.pairing.n_pairs} pairs"
        f"{repairs}{')' * loaded}")
    return fit


def feature_targets(emb: Embedding, source_test: Skill, condition: int,
                    size: tuple[int, int] | None = None) -> np.ndarray:
    """f̄ ``[T, k]``: mean of f over the source's successful test demos of one condition (all
    demos if none succeeded); of their frames of ``size`` in an image experiment."""
    states = (agent_states(source_test, condition) if size is None
              else flat(render_demos(source_test, condition, size)))
    return demo_feature_targets(emb, states, source_test.success[condition], condition)


def demo_feature_targets(emb: Embedding, states: np.ndarray, ok: np.ndarray,
                         condition: int) -> np.ndarray:
    """f̄ ``[T, k]`` from one condition's demo agent states ``[N, T, d]`` and success flags
    ``[N]`` (as the target agent receives them): the successful demos, else all."""
    if ok.any():
        states = states[ok]
    else:
        log.warning("no successful source demo in condition %d: using all", condition)
    return mean_source_features(emb, list(states))


def all_feature_targets(emb: Embedding, source_test: Skill,
                        size: tuple[int, int] | None = None) -> dict[int, np.ndarray]:
    """f̄ of every condition of the source's test skill (of its frames of ``size``, if any)."""
    return {m: feature_targets(emb, source_test, m, size) for m in source_test.spec.conditions}


def target_env(cfg: RunConfig, emb: Embedding | None) -> Env | ObservedEnv:
    """The target's test-task environment; in an image experiment with an embedding, one
    whose state carries g's features of each step's frame
    (:func:`common.run.images.observed_env`)."""
    env = cfg.make_env(cfg.spec.target_robot, cfg.spec.test_task)
    if cfg.frame_size is None or emb is None or not cfg.uses_embedding:
        return env
    return observed_env(env, emb, cfg.frame_size)


def target_costs(cfg: RunConfig, env: Env, emb: Embedding | None,
                 fbars: Mapping[int, np.ndarray] | None, iteration: int) -> dict[int, Cost]:
    """The target's cost per held-out condition at ``iteration``: the shaped cost for the upper
    bound, the sparse cost alone for ``none``, else sparse + w·½‖g(s_T) − f̄‖² with the
    feature targets ``fbars`` of each condition and w = α (``raw``) or α / spread(f̄)
    (``unit``: see :func:`feature_spread`)."""
    if cfg.method == "shaped":
        return {m: env.cost("shaped", m) for m in env.test_conditions}
    if not has_transfer(cfg, emb, fbars):
        return {m: env.cost("sparse", m) for m in env.test_conditions}
    weight = cfg.alpha_schedule.at(iteration)
    if cfg.transfer_scale == "unit":
        weight /= feature_spread(fbars)
    def transfer(m: int) -> Cost:
        if isinstance(env, ObservedEnv):   # the features are state: ½ w‖x̃[features] − f̄‖²
            return feature_cost(fbars[m], env.feature_slice, weight)
        return transfer_cost(emb, fbars[m], env.agent_slice, weight)
    return {m: SumCost([env.cost("sparse", m), transfer(m)]) for m in env.test_conditions}


def has_transfer(cfg: RunConfig, emb: Embedding | None,
                 fbars: Mapping[int, np.ndarray] | None) -> bool:
    """Whether the target's cost has a transfer term (not for none, shaped, or no embedding)."""
    return cfg.uses_embedding and emb is not None and fbars is not None


def feature_spread(fbars: Mapping[int, np.ndarray]) -> float:
    """Total variance of the feature targets over all steps and conditions (floored): the
    scale of the feature space along the source's demonstrations."""
    stacked = np.concatenate([np.asarray(f) for f in fbars.values()])
    return max(float(stacked.var(axis=0).sum()), 1e-8)


def decoded_reference(env: Env, emb: Embedding, fbar: np.ndarray, condition: int) -> np.ndarray:
    """The target states ``[T, dX]`` of one condition that follow f̄: its initial state with the
    agent part replaced, step by step, by g read backwards (:func:`decode_states`, moves
    measured in the spread of g's normalised input where the embedding has one)."""
    x0 = np.asarray(env.x0(condition), dtype=float)
    start = x0[env.agent_slice]
    norm = getattr(emb, "norm_T", None)
    scale = norm.std if norm is not None else np.ones_like(start)
    X_ref = np.tile(x0, (len(fbar), 1))
    X_ref[:, env.agent_slice] = decode_states(emb, fbar, start, scale)
    return X_ref


def target_optimizer(cfg: RunConfig, env: Env, emb: Embedding | None,
                     fbars: Mapping[int, np.ndarray] | None,
                     proxies: Mapping[str, Skill] | None = None) -> ILQG:
    """The target's optimiser before its first iteration: each held-out condition starts from
    the run's initial policy (``RunConfig.target_init``): PD toward its initial pose, or
    ``decoded``, PD along :func:`decoded_reference` with the gains times ``tracking_gain``
    (only with a transfer term; else PD). With ``RunConfig.target_prior`` ``proxies``, its
    dynamics prior starts from the target robot's proxy skills (:func:`prefill_prior`;
    ``proxies`` must then be given: :func:`proxy_skills` of the target robot)."""
    config = cfg.ilqg(env)
    states = None
    if cfg.target_init == "decoded" and has_transfer(cfg, emb, fbars):
        states = {m: ConditionState(tracking_policy(
            env, decoded_reference(env, emb, fbars[m], m), config, cfg.tracking_gain),
            config.initial_eta) for m in env.test_conditions}
    opt = ILQG(env, env.test_conditions, config, states=states)
    if cfg.target_prior == "proxies":
        if proxies is None:
            raise ValueError("a dynamics prior from the proxies needs the target's proxy skills")
        prefill_prior(opt, env, proxies)
    return opt


def as_test_episodes(env: Env, skills: Mapping[str, Skill]) -> tuple[np.ndarray, np.ndarray]:
    """The demos of the same robot's ``skills`` as states and actions of ``env``'s task,
    ``[N, T, dX]`` and ``[N, T, dU]``: each demo's agent states and actions, with the test
    task's own part held at its initial value (its object at rest, as it is in the proxies'
    free motion of the arm)."""
    rest = np.asarray(env.x0(env.test_conditions[0]), dtype=float)
    X, U = [], []
    for skill in skills.values():
        for m in skill.spec.conditions:
            demos = agent_states(skill, m)
            states = np.broadcast_to(rest, (*demos.shape[:2], len(rest))).copy()
            states[:, :, env.agent_slice] = demos
            X.append(states)
            U.append(skill.U[m])
    return np.concatenate(X), np.concatenate(U)


def prefill_prior(opt: ILQG, env: Env, skills: Mapping[str, Skill]) -> None:
    """Put the target robot's proxy-skill demos (:func:`as_test_episodes`) in the buffer of
    ``opt``'s dynamics prior and fit its mixture, before the first samples: an informed prior
    on the robot's own dynamics over the states its proxies visited (they stay in the buffer
    until ``prior_iterations`` of samples push them out)."""
    if opt.prior is None:
        raise ValueError("the target's optimiser has no dynamics prior (use_prior is off)")
    X, U = as_test_episodes(env, skills)
    if X.shape[1:] != (env.T, env.dX) or U.shape[1:] != (env.T, env.dU):
        raise ValueError(f"proxy demos of shape {X.shape[1:]}, {U.shape[1:]} do not fit the "
                         f"test task's {(env.T, env.dX)}, {(env.T, env.dU)}")
    rng = np.random.default_rng([opt.config.seed, 7919, 1])
    opt.prior.update(X, U, np.full(len(X), -1), rng)


class TargetCosts:
    """:func:`target_costs`, rebuilt only when the embedding, the feature targets or α change.

    The optimiser takes a new cost object for a new objective (and skips one step adaptation),
    so an unchanged objective must come back as the same objects: α's schedule is part of the
    key only when there is a transfer term (it once rebuilt the shaped and sparse-only costs at
    the decay, so that those targets skipped a step adaptation there for nothing).
    """

    def __init__(self, cfg: RunConfig, env: Env) -> None:
        self.cfg, self.env = cfg, env
        self._key: tuple | None = None
        self._held: tuple = ()
        self._costs: dict[int, Cost] = {}

    def __call__(self, emb: Embedding | None, fbars: Mapping[int, np.ndarray] | None,
                 iteration: int) -> dict[int, Cost]:
        alpha = (self.cfg.alpha_schedule.at(iteration) if has_transfer(self.cfg, emb, fbars)
                 else None)
        key = (id(emb), id(fbars), alpha)
        if key != self._key:
            self._costs = target_costs(self.cfg, self.env, emb, fbars, iteration)
            self._key, self._held = key, (emb, fbars)   # held: ids stay unique while cached
        return self._costs


def run_results(cfg: RunConfig, env: Env, logs: Sequence[IterationLog], wall_s: float,
                command: str, mode: str) -> RunResults:
    """The results of the target's iterations ``logs`` on ``env`` (``mode``: how it ran);
    with ``keep_solved_from``, ``kept_solved`` lists each [iteration (1-based), condition] sent
    back to its solved policy; an image run's ``frames`` says how its frames were drawn (size,
    camera, the GL strings of :func:`common.envs.render.gl_info`)."""
    results = RunResults(
        experiment=cfg.experiment, method=cfg.method, alignment=cfg.alignment, seed=cfg.seed,
        success_rate=[lg.success_rate for lg in logs],
        episodes_per_iteration=cfg.samples * len(env.test_conditions), wall_s=wall_s,
        command=command, extra={"cost": [lg.cost for lg in logs],
                                "proxies": list(cfg.proxy_tasks), "mode": mode,
                                "embedding_members": cfg.members,
                                "velocity_weight": cfg.velocities,
                                "cca_dim": cfg.canonical_directions})
    if cfg.frame_size is not None:   # pixels, so every result seen through them, depend on it
        results.extra["frames"] = {"size": list(cfg.frame_size), "camera": WORKSPACE_CAMERA,
                                   **gl_info()}
    if cfg.keep_solved_from is not None:
        results.extra["kept_solved"] = [[lg.iteration + 1, m] for lg in logs
                                        for m in lg.kept_solved]
    return results
