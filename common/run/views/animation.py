"""What a run's success curve looks like: an animated GIF of the target on every test condition.

``run_local.py`` (in-process and distributed) writes, beside ``results.json`` and ``curve.png``,
the target's final policies (``policies.npz``, :mod:`common.trajopt.io`, no pickle) and
``episodes.gif``: one column per test condition; on top one of the source robot's
demonstrations whose mean feature path the transfer cost tracks (its first successful one,
shown when the run used them and the skill cache holds the source's test skill), then the
target's initial policy (the run's own: PD, or its decoded start) and its final one, each a
noise-free (mean-action) episode from the run's seed; a tile is framed green where its episode
succeeds. Nothing here changes a run: the episodes are rendered after the last iteration, on
the target's own simulator copy, and a skill is only ever read from the cache.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from common.embedding import Embedding
from common.embedding.store import EMBEDDING_FILE, load_embedding
from common.envs.env import Env
from common.envs.render import WORKSPACE_CAMERA
from common.run.experiment import RunConfig
from common.run.images import flat, observed_env
from common.run.pipeline import all_feature_targets, skill_spec, target_optimizer
from common.run.skills import Skill, cached_skill
from common.run.views.feature_points import save_feature_figure
from common.run.views.files import FEATURES_FILE, GIF_FILE, POLICIES_FILE, TRACKING_FILE
from common.run.views.tracking import save_tracking_plot
from common.trajopt.algorithm import ILQG, IterationLog
from common.trajopt.io import save_policies
from common.trajopt.policy import LinearGaussianPolicy

log = logging.getLogger("common.run.views")
TILE = 128          # pixels per side of one condition's tile
BORDER = 3          # pixels of the success/no-success frame around a tile
STRIDE = 2          # simulator steps per GIF frame
FRAME_MS = 80       # display time of one GIF frame
_GREEN, _GREY = (40, 170, 70), (150, 150, 150)


def episode_frames(env: Env, condition: int, policy: LinearGaussianPolicy, seed: int,
                   steps: Collection[int], size: int) -> tuple[list[np.ndarray], bool]:
    """Images of the policy's mean-action episode at ``steps`` (0-based, before each step's
    action), and whether the episode succeeded."""
    shots: list[np.ndarray] = []

    def act(t: int, x: np.ndarray) -> np.ndarray:
        if t in steps:
            shots.append(env.render(size, size))
        return policy.act(t, x)

    traj = env.rollout(condition, act, seed=seed)
    return shots, bool(env.success(traj))


def _framed(frames: list[np.ndarray], success: bool) -> list[np.ndarray]:
    color = np.array(_GREEN if success else _GREY, dtype=np.uint8)
    out = []
    for f in frames:
        h, w = f.shape[:2]
        tile = np.empty((h + 2 * BORDER, w + 2 * BORDER, 3), dtype=np.uint8)
        tile[:] = color
        tile[BORDER:BORDER + h, BORDER:BORDER + w] = f
        out.append(tile)
    return out


Tile = tuple[list[np.ndarray], bool]
"""One condition's frames (framed) and whether its episode succeeded."""


def policy_tiles(env: Env, policies: Mapping[int, LinearGaussianPolicy], seed: int,
                 steps: Sequence[int], size: int = TILE) -> list[Tile]:
    """One tile per test condition: the policy's mean-action episode from ``seed``."""
    tiles = []
    for m in env.test_conditions:
        frames, won = episode_frames(env, m, policies[m], seed, set(steps), size)
        tiles.append((_framed(frames, won), won))
    return tiles


def replay_tiles(env: Env, demos: Mapping[int, tuple[np.ndarray, bool]], steps: Sequence[int],
                 size: int = TILE) -> list[Tile]:
    """One tile per test condition: a recorded episode's states ``X [T, dX]`` shown again
    (the condition's task placed as ``reset`` places it), framed by its recorded outcome."""
    tiles = []
    for m in env.test_conditions:
        X, won = demos[m]
        env.reset(m)
        frames = []
        for t in steps:
            env.set_state(X[t])
            frames.append(env.render(size, size))
        tiles.append((_framed(frames, won), won))
    return tiles


def grid_frames(rows: Sequence[Sequence[Tile]]) -> list[np.ndarray]:
    """The animation's frames: the rows of tiles one under another, tiles side by side."""
    n = len(rows[0][0][0])
    return [np.concatenate([np.concatenate([tile[i] for tile, _ in row], axis=1)
                            for row in rows], axis=0) for i in range(n)]


def cached_source_skill(cfg: RunConfig) -> Skill | None:
    """The source's test skill of the run if its skill cache holds it readably (it is never
    learned here), else None."""
    spec = cfg.spec
    env = cfg.make_env(spec.source_robot, spec.test_task)
    skill_of = skill_spec(cfg, spec.source_robot, spec.test_task, env.test_conditions)
    return cached_skill(skill_of, cfg.cache)


def source_demos(skill: Skill) -> dict[int, tuple[np.ndarray, bool]]:
    """Per condition of ``skill`` its first successful demo's states (else its first demo's)
    and that demo's outcome."""
    demos = {}
    for m in skill.spec.conditions:
        i = int(np.argmax(skill.success[m])) if skill.success[m].any() else 0
        demos[m] = (skill.X[m][i], bool(skill.success[m][i]))
    return demos


def cached_source_demos(cfg: RunConfig) -> dict[int, tuple[np.ndarray, bool]] | None:
    """:func:`source_demos` of :func:`cached_source_skill` (None without it)."""
    skill = cached_source_skill(cfg)
    return None if skill is None else source_demos(skill)


def save_gif(frames: Sequence[np.ndarray], path: Path, caption: str,
             frame_ms: int = FRAME_MS) -> Path:
    """The uint8 RGB ``frames`` as a looping GIF under a white band holding ``caption``, every
    frame on one 128-colour palette taken from the first, middle and last frames (a palette per
    frame took 15 times as long and made the file larger)."""
    from PIL import Image, ImageDraw

    band = 14 * (caption.count("\n") + 1) + 4
    canvases = []
    for f in frames:
        image = Image.new("RGB", (f.shape[1], f.shape[0] + band), "white")
        image.paste(Image.fromarray(np.asarray(f, dtype=np.uint8)), (0, band))
        ImageDraw.Draw(image).multiline_text((4, 2), caption, fill="black", spacing=2)
        canvases.append(image)
    picks = sorted({0, len(canvases) // 2, len(canvases) - 1})
    sample = np.concatenate([np.asarray(canvases[i]) for i in picks], axis=0)
    palette = Image.fromarray(sample).quantize(colors=128, dither=Image.Dither.NONE)
    images = [c.quantize(palette=palette, dither=Image.Dither.NONE) for c in canvases]
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=frame_ms, loop=0,
                   optimize=True)
    return path


def initial_policies(cfg: RunConfig, env: Env, emb: Embedding | None = None,
                     source: Skill | None = None) -> dict[int, LinearGaussianPolicy]:
    """The target's policies before its first iteration, per test condition of ``env``: the
    run's own start (:func:`common.run.pipeline.target_optimizer`), decoded from ``emb`` and
    the source's test skill where the run starts decoded and both are at hand, else PD."""
    fbars = (all_feature_targets(emb, source, cfg.frame_size)
             if emb is not None and source is not None else None)
    start = replace(cfg, dynamics_prior="fresh")   # the prior changes no initial policy
    return target_optimizer(start, env, emb, fbars).policies


def run_embedding(cfg: RunConfig) -> Embedding | None:
    """The f and g a finished run wrote into its folder; None where it wrote none or the file
    is unreadable (said in the log)."""
    path = Path(cfg.out) / EMBEDDING_FILE
    if not path.is_file():
        return None
    try:
        return load_embedding(path)
    except ValueError as exc:   # an unreadable file: the views that need it are left out
        log.warning("%s unreadable: %s", path, exc)
        return None


@dataclass(frozen=True)
class Scene:
    """What a run's views share, made once: the target ``robot``'s test-task env, its initial
    policies, the source's test skill if the run used one and the skill cache holds it, and the
    run's f and g if its folder holds them."""

    robot: str
    env: Env
    first: dict[int, LinearGaussianPolicy]
    source: Skill | None
    embedding: Embedding | None = None

    @staticmethod
    def of(cfg: RunConfig, robot: str | None = None) -> Scene:
        robot = cfg.spec.target_robot if robot is None else robot
        env = cfg.make_env(robot, cfg.spec.test_task)
        source = cached_source_skill(cfg) if cfg.uses_embedding else None
        emb = run_embedding(cfg) if cfg.uses_embedding else None
        if cfg.frame_size is not None and emb is not None:   # its policies act on the points
            env = observed_env(env, emb, cfg.frame_size)
        return Scene(robot, env, initial_policies(cfg, env, emb, source), source, emb)


def _curve(cfg: RunConfig) -> str:
    return f"{cfg.method}-{cfg.alignment}" if cfg.uses_embedding else cfg.method


def save_tracking(cfg: RunConfig, scene: Scene, policies: Mapping[int, LinearGaussianPolicy],
                  path: Path) -> Path | None:
    """``tracking.png`` (:mod:`common.run.views.tracking`) of a run whose folder holds its f and
    g and whose skill cache holds the source's test skill; None (nothing written) otherwise."""
    if scene.source is None or scene.embedding is None:
        return None
    rows = {"initial policy": scene.first, f"after {cfg.iterations} iterations": policies}
    title = (f"{cfg.experiment} {_curve(cfg)}, seed {cfg.seed}: distance to the source's "
             "feature path along noise-free episodes")
    return save_tracking_plot(scene.embedding, scene.source, scene.env, rows, cfg.seed, path,
                              title, cfg.frame_size)


def save_features(cfg: RunConfig, scene: Scene, policies: Mapping[int, LinearGaussianPolicy],
                  path: Path, frames: int = 6) -> Path | None:
    """``features.png`` of an image run (the paper's feature-point figure): on the first test
    condition, the source's demonstration (top) and the target's final noise-free episode
    (below) at ``frames`` evenly spaced steps, each frame with its feature points (f of the
    source's frames; the points in the target's state), one colour per point on both; None
    (nothing written) for a state run or without the source's skill or the run's f and g."""
    if cfg.frame_size is None or scene.source is None or scene.embedding is None:
        return None
    env, m = scene.env, scene.env.test_conditions[0]
    height, width = cfg.frame_size
    steps = np.linspace(0, env.T - 1, frames).astype(int)
    shown = cfg.make_env(cfg.spec.source_robot, cfg.spec.test_task)
    source = shown.render_states(source_demos(scene.source)[m][0][steps], m, width, height,
                                 WORKSPACE_CAMERA)
    traj = env.rollout(m, lambda t, x: policies[m].act(t, x), seed=cfg.seed)
    physical = cfg.make_env(scene.robot, cfg.spec.test_task)
    target = physical.render_states(traj.X[steps, :physical.dX], m, width, height,
                                    WORKSPACE_CAMERA)
    return save_feature_figure(path, source, scene.embedding.f(flat(source)), target,
                               traj.X[steps][:, env.feature_slice])


def save_episodes_gif(cfg: RunConfig, scene: Scene, policies: Mapping[int, LinearGaussianPolicy],
                      path: Path, stride: int = STRIDE) -> Path:
    """``episodes.gif`` of a run: the source's demonstration on every test condition (where
    the scene holds the source's skill), then the target's initial and final ``policies``,
    captioned with the run and the share of episodes that succeed."""
    spec, env = cfg.spec, scene.env
    steps = range(0, env.T, stride)
    rows = {"initial policy": policy_tiles(env, scene.first, cfg.seed, steps),
            f"after {cfg.iterations} iterations": policy_tiles(env, policies, cfg.seed, steps)}
    if scene.source is not None:
        source = cfg.make_env(spec.source_robot, spec.test_task)
        rows = {f"{spec.source_robot}'s demonstration":
                replay_tiles(source, source_demos(scene.source), steps), **rows}
    counts = [f"{label} ({sum(ok for _, ok in row)}/{len(row)})" for label, row in rows.items()]
    caption = (f"{cfg.experiment}: {scene.robot} on {spec.test_task}, {_curve(cfg)}, seed "
               f"{cfg.seed}; one column per test condition, green: success\nrows: "
               + ", ".join(counts))
    return save_gif(grid_frames(list(rows.values())), path, caption)


def save_views(cfg: RunConfig, policies: Mapping[int, LinearGaussianPolicy],
               say: Callable[[str], None] = print, robot: str | None = None) -> list[Path]:
    """Write ``episodes.gif``, ``tracking.png`` (and an image run's ``features.png``) of the
    final ``policies`` (of ``robot``, default the experiment's target) into ``cfg.out``,
    replacing older ones; returns those written. A view that cannot be made (no OpenGL
    context for MuJoCo) is reported through ``say`` and skipped: it never costs a run."""
    out, written = Path(cfg.out), []
    views = {GIF_FILE: save_episodes_gif, TRACKING_FILE: save_tracking,
             FEATURES_FILE: save_features}
    for name in views:
        (out / name).unlink(missing_ok=True)   # an older run's, in the same folder
    try:
        scene = Scene.of(cfg, robot)
    except Exception as e:  # a view of the run, never a reason to lose it
        say(f"{', '.join(views)} not written: {type(e).__name__}: {e}")
        return written
    for name, make in views.items():
        try:
            path = make(cfg, scene, policies, out / name)
        except Exception as e:  # a view of the run, never a reason to lose it
            say(f"{name} not written: {type(e).__name__}: {e}")
        else:
            written += [path] if path is not None else []
    return written


def save_final_outputs(cfg: RunConfig, policies: Mapping[int, LinearGaussianPolicy],
                       gif: bool = True, say: Callable[[str], None] = print,
                       robot: str | None = None) -> list[Path]:
    """Write the target's final ``policies`` into ``cfg.out`` and, with ``gif``, the run's
    views (:func:`save_views`); returns the files written."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    save_policies(out / POLICIES_FILE, dict(policies))
    return [out / POLICIES_FILE, *(save_views(cfg, policies, say, robot) if gif else [])]


def final_outputs_hook(cfg: RunConfig, gif: bool = True, say: Callable[[str], None] = print
                       ) -> Callable[[ILQG, IterationLog], None]:
    """An ``on_iteration`` hook (:func:`common.run.inproc.run_inproc`) that calls
    :func:`save_final_outputs` after the run's last iteration (``say``: a GIF not written)."""
    def hook(opt: ILQG, _log: IterationLog) -> None:
        if opt.iteration == cfg.iterations:
            save_final_outputs(cfg, opt.policies, gif, say)
    return hook
