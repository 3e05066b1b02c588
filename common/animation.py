"""What a run's success curve looks like: an animated GIF of the target on every test condition.

``run_local.py`` (in-process and distributed) writes, beside ``results.json`` and ``curve.png``,
the target's final policies (``policies.npz``, :mod:`common.trajopt.io`, no pickle) and
``episodes.gif``: one tile per test condition, the initial policy's episode on the top row and
the final policy's below, each a noise-free (mean-action) episode from the run's seed, its
border green where the episode succeeds. Nothing here changes a run: the episodes are rendered
after the last iteration, on the target's own simulator copy.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from pathlib import Path

import numpy as np

from common.envs.env import Env
from common.experiment import RunConfig
from common.trajopt.algorithm import ILQG, IterationLog, initial_policy
from common.trajopt.io import save_policies
from common.trajopt.policy import LinearGaussianPolicy

POLICIES_FILE, GIF_FILE = "policies.npz", "episodes.gif"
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


def condition_grid(env: Env, rows: Sequence[Mapping[int, LinearGaussianPolicy]], seed: int,
                   size: int = TILE, stride: int = STRIDE
                   ) -> tuple[list[np.ndarray], list[list[bool]]]:
    """The animation's frames: one row per policy set, one column per test condition; and
    each tile's success (``[row][column]``)."""
    steps = range(0, env.T, stride)
    tiles, success = [], []
    for policies in rows:
        row, ok = [], []
        for m in env.test_conditions:
            frames, won = episode_frames(env, m, policies[m], seed, set(steps), size)
            row.append(_framed(frames, won))
            ok.append(won)
        tiles.append(row)
        success.append(ok)
    frames = [np.concatenate([np.concatenate([tile[i] for tile in row], axis=1) for row in tiles],
                             axis=0) for i in range(len(steps))]
    return frames, success


def save_gif(frames: Sequence[np.ndarray], path: Path, caption: str,
             frame_ms: int = FRAME_MS) -> Path:
    """The uint8 RGB ``frames`` as a looping GIF under a white band holding ``caption``."""
    from PIL import Image, ImageDraw

    band = 14 * (caption.count("\n") + 1) + 4
    images = []
    for f in frames:
        image = Image.new("RGB", (f.shape[1], f.shape[0] + band), "white")
        image.paste(Image.fromarray(np.asarray(f, dtype=np.uint8)), (0, band))
        ImageDraw.Draw(image).multiline_text((4, 2), caption, fill="black", spacing=2)
        images.append(image.quantize(colors=128, dither=Image.Dither.NONE))
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=frame_ms, loop=0,
                   optimize=True)
    return path


def save_episodes_gif(cfg: RunConfig, policies: Mapping[int, LinearGaussianPolicy],
                      path: Path, robot: str | None = None) -> Path:
    """``episodes.gif`` of a run: its initial against its final ``policies`` on every test
    condition of its target ``robot`` (default: the experiment's), captioned with the run and
    the share of episodes that succeed."""
    spec = cfg.spec
    robot = spec.target_robot if robot is None else robot
    env = cfg.make_env(robot, spec.test_task)
    first = {m: initial_policy(env, m, cfg.ilqg(env)) for m in env.test_conditions}
    frames, ok = condition_grid(env, [first, policies], cfg.seed)
    curve = cfg.method if cfg.method in ("none", "shaped") else f"{cfg.method}-{cfg.alignment}"
    caption = (f"{cfg.experiment}: {robot} on {spec.test_task}, {curve}, seed "
               f"{cfg.seed}; one column per test condition, green: success\n"
               f"top: initial policy ({sum(ok[0])}/{len(ok[0])}), bottom: after "
               f"{cfg.iterations} iterations ({sum(ok[1])}/{len(ok[1])})")
    return save_gif(frames, path, caption)


def save_final_outputs(cfg: RunConfig, policies: Mapping[int, LinearGaussianPolicy],
                       gif: bool = True, say: Callable[[str], None] = print,
                       robot: str | None = None) -> list[Path]:
    """Write the target's final ``policies`` into ``cfg.out`` and, with ``gif``, the run's
    ``episodes.gif`` (of ``robot``, default the experiment's target); returns the files
    written. A GIF that cannot be rendered (no OpenGL
    context for MuJoCo) is reported through ``say`` and skipped: it never costs a run."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    save_policies(out / POLICIES_FILE, dict(policies))
    written = [out / POLICIES_FILE]
    (out / GIF_FILE).unlink(missing_ok=True)   # an older run's, in the same folder
    if gif:
        try:
            written.append(save_episodes_gif(cfg, policies, out / GIF_FILE, robot))
        except Exception as e:  # rendering is a view of the run, never a reason to lose it
            say(f"{GIF_FILE} not written: {type(e).__name__}: {e}")
    return written


def final_outputs_hook(cfg: RunConfig, gif: bool = True, say: Callable[[str], None] = print
                       ) -> Callable[[ILQG, IterationLog], None]:
    """An ``on_iteration`` hook (:func:`common.inproc.run_inproc`) that calls
    :func:`save_final_outputs` after the run's last iteration (``say``: a GIF not written)."""
    def hook(opt: ILQG, _log: IterationLog) -> None:
        if opt.iteration == cfg.iterations:
            save_final_outputs(cfg, opt.policies, gif, say)
    return hook
