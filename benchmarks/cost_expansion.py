"""Time the transfer cost's expansion on tendon3 pull (T = 100): the Gauss–Newton Hessian
Jᵀ·l_dd·J as :class:`common.costs.L1L2Cost` forms it (two matmuls) against the three-operand
``np.einsum("tnx,tnm,tmy->txy")`` it replaced (a naive loop over every index, O(T n² d²)), for
one embedding (n = 60 features) and an ensemble of three (n = 180).

    OMP_NUM_THREADS=1 python benchmarks/cost_expansion.py [--runs 5]

Prints, per feature size, the median seconds of each form, their ratio, the largest relative
difference of the two Hessians, and the median seconds of the whole expansion of one
condition's transfer cost (the maps' exact Jacobians included) through a random MLP ensemble.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from common.embedding.embedding import MappedEmbedding  # noqa: E402
from common.embedding.maps import EnsembleMap, MLPMap, init_mlp  # noqa: E402
from common.embedding.normalize import Normalizer  # noqa: E402
from common.embedding.transfer import transfer_cost  # noqa: E402
from common.envs import make_env  # noqa: E402
from common.trajectory import Trajectory  # noqa: E402


def median_s(fn: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def random_embedding(d_S: int, d_T: int, members: int, seed: int) -> MappedEmbedding:
    """The paper's shape (3 × 60 ReLU, 60 features) with random weights, K members."""
    gen = torch.Generator().manual_seed(seed)
    maps = [tuple(MLPMap.from_tensors(*init_mlp((d, 60, 60, 60, 60), gen)) for d in (d_S, d_T))
            for _ in range(members)]
    return MappedEmbedding("ifs", Normalizer.identity(d_S),
                           EnsembleMap(tuple(m[0] for m in maps)), Normalizer.identity(d_T),
                           EnsembleMap(tuple(m[1] for m in maps)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=5, help="timed repetitions (median printed)")
    args = p.parse_args()
    env = make_env("tendon3", "pull", T=100)
    rng = np.random.default_rng(0)
    d_agent = len(range(env.dX)[env.agent_slice])
    traj = Trajectory(rng.normal(size=(env.T, env.dX)), rng.normal(size=(env.T, env.dU)),
                      np.zeros((env.T, 0, 3)), np.zeros((env.T, 0, 3, env.dX)), (), 0, 0)
    print(f"tendon3 pull: T={env.T} dX={env.dX} (agent state {d_agent}), {args.runs} runs")
    for members in (1, 3):
        n = 60 * members
        J = rng.normal(size=(env.T, n, env.dX))
        ldd = np.broadcast_to(np.eye(n), (env.T, n, n)).copy()
        new = np.swapaxes(J, 1, 2) @ (ldd @ J)
        old = np.einsum("tnx,tnm,tmy->txy", J, ldd, J)
        t_new = median_s(lambda: np.swapaxes(J, 1, 2) @ (ldd @ J), args.runs)  # noqa: B023
        t_old = median_s(lambda: np.einsum("tnx,tnm,tmy->txy", J, ldd, J), args.runs)  # noqa: B023
        diff = float(np.abs(new - old).max() / np.abs(old).max())
        emb = random_embedding(d_agent, d_agent, members, seed=members)
        cost = transfer_cost(emb, np.zeros((env.T, n)), env.agent_slice)
        t_all = median_s(lambda: cost.expand(traj), args.runs)  # noqa: B023
        print(f"n={n:3d}: Jt.ldd.J matmul {t_new:.4f} s, einsum {t_old:.4f} s "
              f"(x{t_old / t_new:.0f}), max rel diff {diff:.1e}; "
              f"whole expansion {t_all:.4f} s")


if __name__ == "__main__":
    main()
