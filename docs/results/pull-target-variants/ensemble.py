"""Pull's ``ifs`` target guided by an ensemble of K embeddings, on tuning seeds (run from the
repo root)::

    python docs/results/pull-target-variants/ensemble.py --k 3 \\
        --out docs/results/pull-target-variants --cache runs/cache_variants

Member k is the run's embedding fitted with seed ``seed + 1000·k`` (member 0 is the default's
own). The ensemble's features are the members' concatenated and divided by √K, so that
½‖g − f̄‖² is the mean of the members' transfer costs (and K = 1 is the default exactly).
Writes ``OUT/ensemble<K>.json`` (every seed's success curve) and prints the curves.

This script made the lead; the product now has the same ensemble as ``--embedding-members K``
(``common.embedding.maps.EnsembleMap``), and this script's members are single fits whatever
the experiment's default.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
from dataclasses import dataclass, replace  # noqa: E402
from multiprocessing import Pool  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from common.embedding import Embedding  # noqa: E402
from common.run import inproc, pipeline  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402

TUNING_SEEDS = (100, 101, 102, 103, 105, 106, 107, 108, 109)


@dataclass(frozen=True, eq=False)
class Ensemble:
    """K embeddings as one: features concatenated, scaled by 1/√K."""

    members: tuple[Embedding, ...]
    method: str = "ifs"

    @property
    def feature_dim(self) -> int:
        return sum(m.feature_dim for m in self.members)

    @property
    def meta(self) -> dict:
        return self.members[0].meta

    def _scale(self) -> float:
        return float(np.sqrt(len(self.members)))

    def f(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([m.f(x) for m in self.members], axis=-1) / self._scale()

    def g(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([m.g(x) for m in self.members], axis=-1) / self._scale()

    def f_torch(self, x: torch.Tensor) -> torch.Tensor:
        return torch.cat([m.f_torch(x) for m in self.members], dim=-1) / self._scale()

    def g_torch(self, x: torch.Tensor) -> torch.Tensor:
        return torch.cat([m.g_torch(x) for m in self.members], dim=-1) / self._scale()


@dataclass(frozen=True)
class _Fit:
    embedding: Ensemble


def run_seed(job: tuple[int, int, Path]) -> tuple[int, list[float]]:
    seed, k, cache = job
    learn = pipeline.learn_embedding

    def learn_ensemble(cfg: RunConfig, data, say=pipeline._quiet) -> _Fit:
        return _Fit(Ensemble(tuple(learn(replace(cfg, seed=cfg.seed + 1000 * i,
                                                 embedding_members=1), data).embedding
                                   for i in range(k))))

    inproc.learn_embedding = learn_ensemble
    cfg = RunConfig(experiment="pull", method="ifs", seed=seed, iterations=20,
                    out=Path(cache) / "runs" / f"ensemble{k}-seed{seed}", cache=Path(cache))
    return seed, inproc.run_inproc(cfg, say=lambda m: None, command="ensemble.py").success_rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--k", type=int, required=True)
    p.add_argument("--seeds", type=int, nargs="+", default=list(TUNING_SEEDS))
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--cache", type=Path, required=True)
    a = p.parse_args()
    with Pool(2) as pool:
        curves = dict(pool.map(run_seed, [(s, a.k, a.cache) for s in a.seeds], chunksize=1))
    for seed in a.seeds:
        print(seed, " ".join(f"{x:.2f}" for x in curves[seed]))
    s = np.array([curves[seed] for seed in a.seeds])
    print(f"K={a.k}: @10 {s[:, 9].mean():.3f} @15 {s[:, 14].mean():.3f} AUC {s.mean():.3f}")
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"ensemble{a.k}.json").write_text(json.dumps(
        {"k": a.k, "success_rate": {str(k): v for k, v in curves.items()}}, indent=1) + "\n")


if __name__ == "__main__":
    main()
