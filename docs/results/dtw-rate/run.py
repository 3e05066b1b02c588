"""``run_local.py --inproc`` with the target robot's proxy demonstrations run at another rate
(run from the repo root)::

    python docs/results/dtw-rate/run.py --gamma 1.5 [--gamma-spread 1.5] --experiment button \\
        --alignment dtw --seed 100 --iterations 15 --out runs/dtw-rate/button/dtw/seed100 \\
        --cache runs/cache

Every option of ``run_local.py`` is taken as is. The paper's reason for EM-DTW (§3.2.2) is that
time pairing "may not be very robust if the agents are performing the task at somewhat different
rates". In both experiments the two robots' demos share T and start together, so time pairing
is close to right and DTW has little to correct. Here every proxy demonstration of the target
robot is re-timed before the embedding sees it: the state at step t is the demo's at time w(t),
positions interpolated linearly, velocities interpolated and multiplied by w'(t) (so that they
stay the derivative of the positions), with u = t / (T − 1)

    w = (T − 1)·u^γ              for γ >= 1 (the target starts slower, ends faster),
    w = (T − 1)·(1 − (1 − u)^(1/γ))  for γ < 1 (starts faster, ends slower).

The true partner of source step i is the target step j with w(j) = i. With ``--gamma-spread S``
each target demo has its own exponent γ·S^u, u uniform in [−1, 1] (drawn from the run's seed):
the demos then differ in pace from each other as well as from the source's. The source's demos,
the held-out episodes of the embedding checks and the target's own test task are left as they
are.

``results.json``'s ``extra`` gains ``rate_gamma``, ``rate_gamma_spread``,
``alignment_error_steps`` (mean |target step − true partner| over the final pairing's pairs) and
``time_pairing_error_steps`` (the same for the time pairing). It relies on every robot's agent
state being positions (joint angles or tendon lengths) then their velocities, of equal widths.
The product has no such option.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable, Iterable, Mapping  # noqa: E402

import numpy as np  # noqa: E402

from common.embedding.data import ProxyData, TrajKey  # noqa: E402
from common.embedding.pairing import Pairing, alignment_error, time_pairing  # noqa: E402
from common.run import inproc  # noqa: E402
from common.run.experiment import add_run_args, run_config_from_args  # noqa: E402
from common.run.results import save_results  # noqa: E402
from common.run.scripts import run_script  # noqa: E402


def warp_times(T: int, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """w(t) and w'(t) (per step) for t = 0 … T − 1: (T − 1)·u^γ for γ >= 1 (slow start),
    (T − 1)·(1 − (1 − u)^(1/γ)) for γ < 1 (fast start), u = t / (T − 1)."""
    u = np.arange(T) / (T - 1)
    if gamma >= 1:
        return (T - 1) * u ** gamma, gamma * u ** (gamma - 1)
    return (T - 1) * (1 - (1 - u) ** (1 / gamma)), (1 - u) ** (1 / gamma - 1) / gamma


def retime(states: np.ndarray, gamma: float) -> np.ndarray:
    """A trajectory [T, 2n] of positions and velocities as it would be visited at rate w."""
    T, d = states.shape
    if d % 2:
        raise ValueError(f"need positions and velocities of equal widths, got width {d}")
    w, dw = warp_times(T, gamma)
    steps = np.arange(T)
    out = np.stack([np.interp(w, steps, col) for col in states.T], axis=1)
    out[:, d // 2:] *= dw[:, None]
    return out


def true_partner(T: int, gamma: float) -> Callable[[np.ndarray], np.ndarray]:
    """Source step i -> the (fractional) target step j that shows the source's time i,
    w(j) = i."""
    def partner(i):
        v = np.asarray(i) / (T - 1)
        u = v ** (1.0 / gamma) if gamma >= 1 else 1 - (1 - v) ** gamma
        return (T - 1) * u
    return partner


def demo_gammas(keys: Iterable[TrajKey], gamma: float, spread: float, seed: int
                ) -> dict[TrajKey, float]:
    """Each target demo's exponent: γ·S^u, u uniform in [−1, 1] (all γ when S = 1)."""
    keys = sorted(keys)
    u = np.random.default_rng([seed, 7]).uniform(-1.0, 1.0, len(keys))
    return {k: float(gamma * spread ** x) for k, x in zip(keys, u, strict=True)}


def retimed_data(data: ProxyData, gammas: Mapping[TrajKey, float]) -> ProxyData:
    """``data`` with every target trajectory re-timed by its exponent."""
    target = {k: retime(v, gammas[k]) for k, v in data.target.items()}
    return ProxyData(data.source, target, data.source_robot, data.target_robot)


def pairing_error(pairing: Pairing, data: ProxyData, gammas: Mapping[TrajKey, float]) -> float:
    """Mean |target step − true partner| over ``pairing``'s pairs."""
    truth = {k: true_partner(len(data.target[k[1]]), gammas[k[1]]) for k in pairing.pairs}
    return alignment_error(pairing, truth)


def install(gamma: float, spread: float, record: dict) -> None:
    """Replace the in-process runner's proxy data and embedding steps in this process."""
    product_data, product_learn = inproc.proxy_data, inproc.learn_embedding
    gammas: dict[TrajKey, float] = {}

    def proxy_data(run_cfg, source, target):
        data = product_data(run_cfg, source, target)
        gammas.update(demo_gammas(data.target, gamma, spread, run_cfg.seed))
        return retimed_data(data, gammas)

    def learn_embedding(run_cfg, data, say):
        fit = product_learn(run_cfg, data, say)
        record["alignment_error_steps"] = pairing_error(fit.pairing, data, gammas)
        record["time_pairing_error_steps"] = pairing_error(
            time_pairing(data, run_cfg.proxy_tasks), data, gammas)
        say("pairing error against the true re-timing (steps): time {:.2f}, this run's {:.2f}"
            .format(record["time_pairing_error_steps"], record["alignment_error_steps"]))
        return fit

    inproc.proxy_data, inproc.learn_embedding = proxy_data, learn_embedding


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--gamma", type=float, default=1.5,
                   help="exponent of the target demos' re-timing w(t) (1: unchanged)")
    p.add_argument("--gamma-spread", dest="gamma_spread", type=float, default=1.0,
                   help="each target demo's exponent is gamma·S^u, u uniform in [-1, 1] "
                        "(1: all gamma)")
    add_run_args(p)
    ns = p.parse_args()
    if ns.gamma <= 0 or ns.gamma_spread < 1:
        p.error("--gamma must be > 0 and --gamma-spread >= 1")
    cfg = run_config_from_args(ns)
    record: dict = {"rate_gamma": ns.gamma, "rate_gamma_spread": ns.gamma_spread}
    install(ns.gamma, ns.gamma_spread, record)
    results = run_script(cfg, __file__)
    results.extra.update(record)
    save_results(results, cfg.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
