"""A transfer experiment's target (pull's ``ifs`` by default) with changed optimiser or
embedding settings, on tuning seeds (run from the repo root)::

    python docs/results/pull-target-variants/variants.py --name NAME \\
        [--ilqg '{"noise_smooth_sigma": 1.0}'] [--ifs '{"w_sim": 10.0}'] \\
        [--experiment button --seeds 100 ... 109] [--method cca] [--alignment dtw] \\
        --out docs/results/pull-target-variants --cache runs/cache_variants

``--ilqg`` replaces fields of the target's :class:`~common.trajopt.algorithm.ILQGConfig` only
(the known skills keep theirs, so the proxy data and the source's demonstrations stay those of
the default); ``--ifs`` replaces fields of the embedding's
:class:`~common.embedding.ifs.IFSConfig`. Everything else is the experiment's default
(5 samples per condition; 20 target iterations for pull, 15 for button, as in the committed
sweeps, or ``--iterations``); ``--method`` and ``--alignment`` choose the curve (default
``ifs``, time pairing).
Writes ``OUT/NAME.json`` (the settings and every seed's success curve) and prints the curves
and their means; each seed's run folder goes to ``RUNS/NAME/seed<k>`` with ``--runs RUNS``
(default: ``CACHE/runs/seed<k>``, overwritten by the next setting). Two seeds run at a time.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
from dataclasses import dataclass, replace  # noqa: E402
from multiprocessing import Pool  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.run import inproc  # noqa: E402
from common.run.experiment import ALIGNMENTS, METHODS, RunConfig  # noqa: E402
from common.run.pipeline import change_embedding_config  # noqa: E402

TUNING_SEEDS = (100, 101, 102, 103, 105, 106, 107, 108, 109)
ITERATIONS = {"pull": 20, "button": 15}


def _install(ilqg: dict, ifs: dict) -> None:
    """Patch the target's optimiser settings and the embedding's settings in this process
    (a worker's initializer: once per process, so the patches never stack)."""
    target_config = RunConfig.ilqg
    RunConfig.ilqg = lambda self, env: replace(target_config(self, env), **ilqg)
    change_embedding_config(lambda c: replace(c, ifs=replace(c.ifs, **ifs)))


@dataclass(frozen=True)
class Job:
    """One seed's run of one setting (sent to a worker process)."""

    seed: int
    args: argparse.Namespace
    runs: Path
    command: str


def run_seed(job: Job) -> tuple[int, list[float]]:
    a = job.args
    cfg = RunConfig(experiment=a.experiment, method=a.method, alignment=a.alignment,
                    seed=job.seed, iterations=a.iterations or ITERATIONS[a.experiment],
                    out=job.runs / f"seed{job.seed}", cache=a.cache)
    return job.seed, inproc.run_inproc(cfg, say=lambda m: None, command=job.command).success_rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--name", required=True, help="the setting's name (OUT/NAME.json)")
    p.add_argument("--ilqg", type=json.loads, default={},
                   help="JSON of the target's ILQGConfig fields to replace")
    p.add_argument("--ifs", type=json.loads, default={},
                   help="JSON of the embedding's IFSConfig fields to replace")
    p.add_argument("--experiment", choices=sorted(ITERATIONS), default="pull")
    p.add_argument("--method", choices=METHODS, default="ifs",
                   help="transfer method (run_local.py's --method)")
    p.add_argument("--alignment", choices=ALIGNMENTS, default="time")
    p.add_argument("--seeds", type=int, nargs="+", default=list(TUNING_SEEDS))
    p.add_argument("--iterations", type=int, default=None,
                   help="target iterations (default: pull 20, button 15)")
    p.add_argument("--out", type=Path, required=True, help="folder of NAME.json")
    p.add_argument("--cache", type=Path, required=True, help="the known skills' cache")
    p.add_argument("--runs", type=Path, default=None,
                   help="keep each seed's run folder in RUNS/NAME/seed<k>")
    a = p.parse_args()
    runs = a.cache / "runs" if a.runs is None else a.runs / a.name
    command = shlex.join(["python", "docs/results/pull-target-variants/variants.py",
                          *sys.argv[1:]])
    with Pool(2, initializer=_install, initargs=(a.ilqg, a.ifs)) as pool:
        curves = dict(pool.map(run_seed, [Job(s, a, runs, command) for s in a.seeds],
                               chunksize=1))
    for seed in a.seeds:
        print(seed, " ".join(f"{x:.2f}" for x in curves[seed]))
    s = np.array([curves[seed] for seed in a.seeds])
    at = [f"@{k} {s[:, k - 1].mean():.3f}" for k in (7, 10, 15) if k <= s.shape[1]]
    print("mean:", *at, f"max {s.mean(axis=0).max():.3f} AUC {s.mean():.3f}")
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"{a.name}.json").write_text(json.dumps(
        {"experiment": a.experiment, "method": a.method, "alignment": a.alignment,
         "ilqg": a.ilqg, "ifs": a.ifs,
         "success_rate": {str(k): v for k, v in curves.items()}}, indent=1) + "\n")


if __name__ == "__main__":
    main()
