"""One whole transfer experiment in one process (``python run_local.py --inproc``).

The same steps the services run (see :mod:`common.run.pipeline`), called in order: proxy skills of
both robots and the source's test skill (cached on disk), the embedding, then the target's
iterations on the test task with the transfer cost. Writes ``results.json`` and ``curve.png``,
and the learned f and g (``embedding.npz``, :mod:`common.embedding.store`).
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time
from collections.abc import Callable, Iterator

from common.embedding import mean_step_offset
from common.embedding.store import EMBEDDING_FILE, save_embedding
from common.run.experiment import RunConfig, run_config_argv
from common.run.pipeline import (
    TargetCosts,
    all_feature_targets,
    learn_embedding,
    proxy_data,
    proxy_skills,
    proxy_specs,
    run_results,
    source_test_skill,
    target_env,
    target_optimizer,
)
from common.run.results import RunResults, save_results
from common.run.skills import cached_skill
from common.run.threads import child_env
from common.run.views.embedding_quality import embedding_quality
from common.trajopt.algorithm import ILQG, IterationLog


@contextlib.contextmanager
def skills_aside(cfg: RunConfig, robot: str, say: Callable[[str], None]) -> Iterator[None]:
    """While the body runs, learn ``robot``'s proxy skills that the cache lacks in a worker
    process (:mod:`common.run.skill_worker`), so a cold run uses two cores; nothing when the
    cache holds them all. A worker that fails is said and costs nothing: the skills it did
    not learn are learned here afterwards, as they would be without it."""
    if all(cached_skill(spec, cfg.cache) is not None
           for spec in proxy_specs(cfg, robot).values()):
        yield
        return
    worker = subprocess.Popen(
        [sys.executable, "-m", "common.run.skill_worker", robot, *run_config_argv(cfg)],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=child_env())
    say(f"{robot}: learning its proxy skills in a worker process (pid {worker.pid})")
    try:
        yield
    finally:
        out, _ = worker.communicate()
        if worker.returncode != 0:
            tail = "\n".join(out.splitlines()[-5:])
            say(f"{robot}: the skill worker failed (exit {worker.returncode}); learning here:"
                f"\n{tail}")


def run_inproc(cfg: RunConfig, say: Callable[[str], None] = print,
               command: str | None = None,
               on_iteration: Callable[[ILQG, IterationLog], None] | None = None) -> RunResults:
    """Run the experiment ``cfg`` describes and write its results into ``cfg.out``.

    ``on_iteration(opt, log)`` is called after each target iteration (e.g. the evaluation
    keeps the final policies for its image strips)."""
    t0 = time.perf_counter()
    spec = cfg.spec
    emb, fbars, quality, pairing, target = None, None, None, None, None
    if cfg.uses_embedding:
        with skills_aside(cfg, spec.target_robot, say):
            source = proxy_skills(cfg, spec.source_robot, say)
            source_test = source_test_skill(cfg, say)
        target = proxy_skills(cfg, spec.target_robot, say)
        fit = learn_embedding(cfg, proxy_data(cfg, source, target), say)
        emb, pairing = fit.embedding, {"version": fit.pairing.version,
                                       "mean_step_offset": mean_step_offset(fit.pairing)}
        try:
            save_embedding(emb, cfg.out / EMBEDDING_FILE)
        except NotImplementedError as e:  # a diagnostic's embedding that has no arrays
            say(f"{EMBEDDING_FILE} not written: {e}")
        fbars = all_feature_targets(emb, source_test, cfg.frame_size)
        quality = embedding_quality(emb, source, target, size=cfg.frame_size).as_dict()
        say("embedding on held-out proxy episodes: " + ", ".join(
            f"{k} {v:.3g}" for k, v in quality.items()))
    env = target_env(cfg, emb)
    if target is None and cfg.target_prior == "proxies":   # a method without an embedding
        target = proxy_skills(cfg, spec.target_robot, say)
    opt = target_optimizer(cfg, env, emb, fbars, target)
    costs = TargetCosts(cfg, env)
    logs: list[IterationLog] = []
    for i in range(cfg.iterations):
        logs.append(opt.iterate(costs(emb, fbars, i)))
        if on_iteration is not None:
            on_iteration(opt, logs[-1])
        say(f"target {spec.target_robot}/{spec.test_task} [{cfg.method}] iteration "
            f"{i + 1}/{cfg.iterations}: success {logs[-1].success_rate:.2f}, "
            f"cost {logs[-1].cost:.3g}, {logs[-1].seconds:.2f} s")
    results = run_results(cfg, env, logs, time.perf_counter() - t0,
                          command if command is not None else " ".join(sys.argv), "inproc")
    if quality is not None:
        results.extra["embedding_quality"] = quality
        results.extra["pairing"] = pairing
    path = save_results(results, cfg.out)
    say(f"wrote {path} and {cfg.out / 'curve.png'}")
    return results
