"""What one image-experiment run costs on this machine, part by part: the steps of
``run_local.py --inproc --experiment push-image`` (method ifs, time pairing) timed one by one,
the target's iterations split into rendering, the conv net on each frame, and the rest
(sampling physics, the dynamics fit, the LQR), with the frames per second of render + net
inside an iteration and the Adam step time of the embedding's fit.

The skills come from the cache (``--cache``; learned first if missing, not timed as a part);
the embedding is fitted here without its cache, so its time is a fit's.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/push_image.py [--seed 100] [--iterations 15]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from pathlib import Path

from common.embedding import fit_embedding_em, time_pairing
from common.run.experiment import RunConfig
from common.run.pipeline import (
    TargetCosts,
    all_feature_targets,
    embedding_config,
    proxy_data,
    proxy_skills,
    source_test_skill,
    target_env,
    target_optimizer,
)


class Clock:
    """Seconds spent per named part."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    def timed(self, part: str, fn: Callable, *args: object) -> object:
        t0 = time.perf_counter()
        out = fn(*args)
        self.seconds[part] = self.seconds.get(part, 0.0) + time.perf_counter() - t0
        return out

    def wrap(self, part: str, fn: Callable) -> Callable:
        return lambda *args: self.timed(part, fn, *args)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=100, help="a tuning seed (default 100)")
    parser.add_argument("--iterations", type=int, default=None,
                        help="target iterations (default: the experiment's)")
    parser.add_argument("--image-size", type=int, default=None, help="frame side in pixels")
    parser.add_argument("--cache", type=Path, default=Path("runs/cache"), help="skill cache")
    args = parser.parse_args(argv)
    cfg = RunConfig(experiment="push-image", seed=args.seed, iterations=args.iterations,
                    image_size=args.image_size, cache=args.cache, out=Path("/tmp/bench-push"))
    clock, start = Clock(), time.perf_counter()
    source = proxy_skills(cfg, "arm3")
    target = proxy_skills(cfg, "arm4")
    source_test = source_test_skill(cfg)
    clock.seconds["skills (cache)"] = time.perf_counter() - start
    data = clock.timed("rendering proxy demos", proxy_data, cfg, source, target)
    config = embedding_config(cfg)
    fit = clock.timed("embedding training", fit_embedding_em, "ifs", data,
                      time_pairing(data, cfg.proxy_tasks), config, cfg.seed, 0)
    emb = fit.embedding
    fbars = clock.timed("f̄ (source demos rendered + f)", all_feature_targets, emb,
                        source_test, cfg.frame_size)
    env = target_env(cfg, emb)
    env.frame = clock.wrap("target: rendering", env.frame)
    env.features = clock.wrap("target: conv net", env.features)
    opt, costs = target_optimizer(cfg, env, emb, fbars), TargetCosts(cfg, env)
    t0 = time.perf_counter()
    for i in range(cfg.iterations):
        opt.iterate(costs(emb, fbars, i))
    iterating = time.perf_counter() - t0
    seen = clock.seconds["target: rendering"] + clock.seconds["target: conv net"]
    clock.seconds["target: the rest (physics, fits, LQR)"] = iterating - seen
    total = time.perf_counter() - start
    frames = cfg.iterations * cfg.samples * len(env.test_conditions) * cfg.T
    steps = len(fit.logs) * math.ceil(fit.pairing.n_pairs / config.image_ifs.batch_size)
    print(f"push-image ifs, seed {cfg.seed}, {cfg.frame_size[0]} px, {cfg.iterations} "
          f"iterations, {fit.pairing.n_pairs} pairs")
    for part, s in clock.seconds.items():
        print(f"  {part:42s} {s:8.1f} s  {100 * s / total:5.1f} %")
    print(f"  {'total':42s} {total:8.1f} s")
    print(f"render + net inside the iterations: {frames / seen:.0f} frames/s ({frames} frames)")
    print(f"Adam step of the embedding (batch {config.image_ifs.batch_size}): "
          f"{1000 * clock.seconds['embedding training'] / max(steps, 1):.0f} ms "
          f"({steps} steps, rendering excluded)")
    print(f"target iteration: {iterating / cfg.iterations:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
