"""Embedding training time per 1000 Adam steps: the paper's f, g and decoders as
``common.embedding`` trains them (``fit_embedding_logged("ifs", ...)``) against a plain
``torch.nn`` loop of the same networks, batch and loss on the same data, and against the
library's loop as it was before issue 38 (a per-step index gather, a float sync per loss term
and step, unfused Adam, a separate bias add), interleaved in the same run (best of
``--repeats``). Then the cost of an epoch at full batch, and where the optional early stop
(``IFSConfig.holdout``) ends on this data.

The data has the button experiment's shape (arm3 → arm4 agent states, three proxy tasks, the
training conditions, ``--demos`` episodes each of ``--T`` steps); its values are random walks,
which time the same as trained skills' states.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/embedding_training.py [--epochs 20]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import torch

from common.embedding import (
    EmbeddingConfig,
    IFSConfig,
    ProxyData,
    TrajKey,
    fit_embedding_logged,
    time_pairing,
)
from common.embedding.ifs import _init_nets
from common.embedding.maps import mlp_forward
from common.embedding.normalize import Normalizer
from common.embedding.pairing import paired_states
from common.envs import make_env

TASKS = ("reach", "push", "peg")


def proxy_data(T: int, demos: int, seed: int = 0) -> ProxyData:
    """Random-walk agent states of arm3 and arm4 keyed like the button experiment's demos."""
    rng = np.random.default_rng(seed)
    out = {}
    for robot in ("arm3", "arm4"):
        env = make_env(robot, "reach", T=T)
        d = env.agent_slice.stop - env.agent_slice.start
        out[robot] = {TrajKey(task, m, n): np.cumsum(rng.normal(size=(T, d)), axis=0) * 0.05
                      for task in TASKS for m in env.train_conditions for n in range(demos)}
    return ProxyData(out["arm3"], out["arm4"], "arm3", "arm4")


def time_library(data: ProxyData, cfg: IFSConfig) -> tuple[float, int]:
    """Seconds and Adam steps of ``cfg.epochs`` epochs through ``fit_embedding_logged``."""
    pairing = time_pairing(data, TASKS)
    start = time.perf_counter()
    fit_embedding_logged("ifs", data, pairing, EmbeddingConfig(ifs=cfg), seed=0)
    seconds = time.perf_counter() - start
    return seconds, cfg.epochs * math.ceil(pairing.n_pairs / cfg.batch_size)


def time_reference(data: ProxyData, cfg: IFSConfig) -> float:
    """Seconds of ``cfg.epochs`` epochs of the pre-issue-38 loop on the same nets and pairs."""
    pairing = time_pairing(data, TASKS)
    xs, xt = paired_states(data, pairing)
    zs = torch.as_tensor(Normalizer.fit(data.source_states())(xs), dtype=torch.float32)
    zt = torch.as_tensor(Normalizer.fit(data.target_states())(xt), dtype=torch.float32)
    gen = torch.Generator().manual_seed(0)
    nets = _init_nets(data.source_dim, data.target_dim, cfg, gen)
    sq = lambda a: (a * a).sum(-1).mean()  # noqa: E731
    start = time.perf_counter()
    opt = torch.optim.Adam(nets.parameters(), lr=cfg.lr)
    for _ in range(cfg.epochs):
        order = torch.randperm(len(zs), generator=gen)
        sums: dict[str, float] = {}
        total = 0.0
        for b in range(0, len(zs), cfg.batch_size):
            idx = order[b:b + cfg.batch_size]
            s_S, s_T = zs[idx], zt[idx]
            fs, gt = mlp_forward(*nets.f, s_S), mlp_forward(*nets.g, s_T)
            terms = {"ae_S": sq(s_S - mlp_forward(*nets.dec_S, fs)),
                     "ae_T": sq(s_T - mlp_forward(*nets.dec_T, gt)), "sim": sq(fs - gt)}
            loss = sum(terms.values())
            opt.zero_grad()
            loss.backward()
            opt.step()
            for k, v in terms.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            total += float(loss.detach())
    return time.perf_counter() - start


def _mlp(sizes: list[int]) -> torch.nn.Sequential:
    layers: list[torch.nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [torch.nn.Linear(a, b), torch.nn.ReLU()]
    return torch.nn.Sequential(*layers[:-1])


def time_plain(d_S: int, d_T: int, cfg: IFSConfig, steps: int) -> float:
    """Seconds of ``steps`` Adam steps of a plain ``torch.nn`` f, g, Dec_S, Dec_T."""
    gen = torch.Generator().manual_seed(0)
    f, g = (_mlp([d, *cfg.hidden, cfg.feature_dim]) for d in (d_S, d_T))
    dec_S, dec_T = (_mlp([cfg.feature_dim, *cfg.decoder_hidden, d]) for d in (d_S, d_T))
    params = [p for m in (f, g, dec_S, dec_T) for p in m.parameters()]
    opt = torch.optim.Adam(params, lr=cfg.lr)
    xs, xt = torch.randn(cfg.batch_size, d_S, generator=gen), torch.randn(cfg.batch_size, d_T,
                                                                            generator=gen)
    start = time.perf_counter()
    for _ in range(steps):
        fs, gt = f(xs), g(xt)
        loss = (((dec_S(fs) - xs) ** 2).sum(-1).mean() + ((dec_T(gt) - xt) ** 2).sum(-1).mean()
                + ((fs - gt) ** 2).sum(-1).mean())
        opt.zero_grad()
        loss.backward()
        opt.step()
    return time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--epochs", type=int, default=20, help="epochs timed through the library")
    p.add_argument("--T", type=int, default=100, help="steps per demo")
    p.add_argument("--demos", type=int, default=5, help="demos per task and condition")
    p.add_argument("--repeats", type=int, default=3, help="interleaved repeats (best of)")
    args = p.parse_args()
    data = proxy_data(args.T, args.demos)
    n_pairs = time_pairing(data, TASKS).n_pairs
    cfg = IFSConfig(epochs=args.epochs)
    time_library(data, IFSConfig(epochs=1))          # warm-up: torch's lazy initialisation
    time_plain(data.source_dim, data.target_dim, cfg, 20)
    lib_s = ref_s = plain_s = full_s = math.inf
    steps = 0
    for _ in range(args.repeats):
        lib, steps = time_library(data, cfg)
        lib_s, ref_s = min(lib_s, lib), min(ref_s, time_reference(data, cfg))
        plain_s = min(plain_s, time_plain(data.source_dim, data.target_dim, cfg, steps))
        full_s = min(full_s, time_library(data, IFSConfig(epochs=args.epochs,
                                                          batch_size=n_pairs))[0])
    print(f"ifs embedding, arm3 ({data.source_dim}) -> arm4 ({data.target_dim}), "
          f"{n_pairs} pairs, batch {cfg.batch_size}, {args.epochs} epochs = {steps} Adam steps, "
          f"torch threads {torch.get_num_threads()}, best of {args.repeats}")
    print(f"library (fit_embedding_logged): {1000 * lib_s / steps:.2f} s per 1000 steps "
          f"(whole fit {lib_s:.2f} s, incl. normalisation and logging)")
    print(f"reference (the loop before issue 38): {1000 * ref_s / steps:.2f} s per 1000 steps; "
          f"speed-up {ref_s / lib_s:.2f}x")
    print(f"baseline (plain torch.nn loop): {1000 * plain_s / steps:.2f} s per 1000 steps; "
          f"ratio library / baseline: {lib_s / plain_s:.2f}")
    print(f"full batch ({n_pairs} rows, one step an epoch): {1000 * full_s / args.epochs:.1f} ms "
          f"per epoch against {1000 * lib_s / args.epochs:.1f} ms at batch {cfg.batch_size}")
    print(f"default run ({IFSConfig().epochs} epochs): about "
          f"{lib_s * IFSConfig().epochs / args.epochs:.0f} s of embedding training "
          f"(reference loop: {ref_s * IFSConfig().epochs / args.epochs:.0f} s)")
    stop = IFSConfig(holdout=0.1)
    fit = fit_embedding_logged("ifs", data, time_pairing(data, TASKS),
                               EmbeddingConfig(ifs=stop), seed=0)
    print(f"early stop (holdout {stop.holdout}, every {stop.eval_every} epochs, patience "
          f"{stop.patience}, tol {stop.tol}): stopped after {len(fit.logs)} of {stop.epochs} "
          f"epochs on this random-walk data")


if __name__ == "__main__":
    main()
