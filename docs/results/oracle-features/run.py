"""``run_local.py --inproc`` with an *oracle* feature space instead of a learned one: f and g
map each robot's agent state to its end effector's position in the plane (run from the repo
root)::

    python docs/results/oracle-features/run.py --experiment pull --seed 100 --iterations 20 \\
        --out runs/oracle/seed100 --cache runs/cache_oracle

(``--experiment button`` likewise: arm3 and arm4, the maps fitted in the button task's model.)

The maps are small MLPs (joint angles or tendon lengths → hand position; velocities are not
used) fitted by regression on random configurations of each arm, drawn uniformly within its
joint ranges and read off the simulator: privileged knowledge that the paper's method does not
have, covering the whole workspace rather than the proxies' paths. Everything else is the run's
(``ifs``'s slot is taken by the oracle: same transfer cost, same α and scale, same source
demonstrations). It asks how far tracking the source's demonstrations can take the target when
the feature space knows where the hand is everywhere: if it does not beat the learned space,
the feature space is not what holds pull back. Not an option of the product.
``--oracle-samples`` and ``--oracle-steps`` (default 20 000 and 4 000, every committed run's)
size the maps' regression; smaller only for a quick check of the script.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from common.embedding.data import ProxyData  # noqa: E402
from common.embedding.embedding import FitResult, _numpy_apply  # noqa: E402
from common.embedding.pairing import time_pairing  # noqa: E402
from common.envs import make_env  # noqa: E402
from common.run import inproc  # noqa: E402
from common.run.experiment import RunConfig, run_config_from_args  # noqa: E402
from common.run.scripts import run_patched  # noqa: E402

SAMPLES = 20000
STEPS = 4000


def hand_samples(robot: str, task: str, rng: np.random.Generator, samples: int = SAMPLES
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Agent positions ``[n, d]`` (joint angles, or tendon lengths for tendon3) and hand
    positions ``[n, 2]`` of random configurations within the robot's joint ranges (in the
    model of ``task``; the task's objects do not move the hand)."""
    env = make_env(robot, task)
    m, d = env.model, env.data
    joints = [m.joint(name) for name in env.robot_spec.joints]
    qadr = [int(j.qposadr[0]) for j in joints]
    tendon = env.robot_spec.actuation == "tendon"
    pos, hand = [], []
    for _ in range(samples):
        for j in joints:
            lo, hi = j.range if j.range[1] > j.range[0] else (-np.pi, np.pi)
            d.qpos[j.qposadr] = rng.uniform(lo, hi)
        mujoco.mj_fwdPosition(m, d)
        pos.append(np.array(d.ten_length[: len(joints)] if tendon else d.qpos[qadr]))
        hand.append(d.site("ee").xpos[:2].copy())
    return np.array(pos), np.array(hand)


def fit_map(x: np.ndarray, y: np.ndarray, seed: int, steps: int = STEPS
            ) -> Callable[[torch.Tensor], torch.Tensor]:
    """An MLP from ``x`` to ``y`` (inputs standardised inside), by Adam on squared error."""
    torch.manual_seed(seed)
    mu, sd = x.mean(0), x.std(0)
    net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], 128), torch.nn.Tanh(),
                              torch.nn.Linear(128, 128), torch.nn.Tanh(),
                              torch.nn.Linear(128, 2)).double()
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    X, Y = torch.from_numpy((x - mu) / sd), torch.from_numpy(y)
    g = torch.Generator().manual_seed(seed)
    for _ in range(steps):
        idx = torch.randint(len(X), (512,), generator=g)
        loss = ((net(X[idx]) - Y[idx]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    mu_t, sd_t = torch.from_numpy(mu), torch.from_numpy(sd)
    return lambda s: net((s - mu_t) / sd_t)


@dataclass(frozen=True, eq=False)
class OracleEmbedding:
    """f, g: agent state (positions first) → hand position, through the fitted maps."""

    f_map: Callable[[torch.Tensor], torch.Tensor]
    g_map: Callable[[torch.Tensor], torch.Tensor]
    d_S: int
    d_T: int
    method: str = "ifs"

    @property
    def feature_dim(self) -> int:
        return 2

    @property
    def meta(self) -> dict:
        return {"method": "oracle-hand"}

    def f_torch(self, x: torch.Tensor) -> torch.Tensor:
        return self.f_map(x[..., : self.d_S // 2])

    def g_torch(self, x: torch.Tensor) -> torch.Tensor:
        return self.g_map(x[..., : self.d_T // 2])

    def f(self, s: np.ndarray) -> np.ndarray:
        return _numpy_apply(self.f_torch, s)

    def g(self, s: np.ndarray) -> np.ndarray:
        return _numpy_apply(self.g_torch, s)

    def to_params(self) -> dict:
        raise NotImplementedError("the oracle is not sent anywhere")


def oracle(cfg: RunConfig, samples: int = SAMPLES, steps: int = STEPS) -> OracleEmbedding:
    """Fit both robots' maps on ``samples`` configurations by ``steps`` Adam steps (and print
    their held-out error)."""
    maps, dims = [], []
    spec = cfg.spec
    for k, robot in enumerate((spec.source_robot, spec.target_robot)):
        x, y = hand_samples(robot, spec.test_task, np.random.default_rng([cfg.seed, k]), samples)
        n = len(x) * 9 // 10
        net = fit_map(x[:n], y[:n], cfg.seed + k, steps)
        with torch.no_grad():
            err = net(torch.from_numpy(x[n:])).numpy() - y[n:]
        print(f"oracle map {robot}: held-out RMSE {np.sqrt((err ** 2).sum(1).mean()):.4f} m",
              flush=True)
        maps.append(net)
        dims.append(2 * x.shape[1])
    return OracleEmbedding(maps[0], maps[1], dims[0], dims[1])


def _patch(ns: argparse.Namespace) -> None:
    if ns.oracle_samples < 10 or ns.oracle_steps < 1:
        sys.exit("--oracle-samples must be >= 10 and --oracle-steps >= 1")
    emb = oracle(run_config_from_args(ns), ns.oracle_samples, ns.oracle_steps)

    def learn_embedding(cfg: RunConfig, data: ProxyData, say=None) -> FitResult:
        """The oracle, fitted on no pairs; the fit records the proxy data's time pairing, as a
        time-aligned run's does."""
        return FitResult(emb, time_pairing(data, cfg.proxy_tasks))

    inproc.learn_embedding = learn_embedding


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--oracle-samples", type=int, default=SAMPLES,
                   help=f"random configurations per arm for the maps (default {SAMPLES})")
    p.add_argument("--oracle-steps", type=int, default=STEPS,
                   help=f"Adam steps of each map's regression (default {STEPS})")


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch, _add_args)


if __name__ == "__main__":
    sys.exit(main())
