"""How much DTW's first re-pairing lowers each trajectory pair's summed feature distance below
the time pairing's, after ifs's first round (run from the repo root)::

    python docs/results/dtw-min-gain/gains.py --experiment button --seed 100 --cache runs/cache

For one seed: the proxy data of a run of ``--experiment`` (skills learned or loaded from
``--cache``), as they are and re-timed as ``../dtw-rate/run.py`` re-times them (every target
demo at one rate, ``--gamma``; each demo its own pace, exponents ``1.5^u``, u uniform in
[−1, 1], drawn from the seed), f and g fitted on the time pairs as a run fits its first round
(``--members`` fits side by side, the space the product's EM re-pairs in; default one: the
``gains-*.md`` beside this script were made so, pull's at its velocity weight then, 0.3), then
per trajectory pair the gain 1 − cost(DTW's path) / cost(time pairs), the quantity
``--dtw-min-gain`` is compared with. Printed per setting and proxy task: quantiles of the gain
over the trajectory pairs and the share above 0.05, 0.1 and 0.2.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "dtw-rate"))
from run import demo_gammas, retimed_data  # noqa: E402

from common.embedding.dtw import dtw, feature_costs, path_gain  # noqa: E402
from common.run.experiment import EXPERIMENTS, RunConfig  # noqa: E402
from common.run.pipeline import learn_embedding, proxy_data, proxy_skills  # noqa: E402

QUANTILES = (0.0, 0.5, 0.9, 1.0)
SHARES = (0.05, 0.1, 0.2)


def gains(cfg: RunConfig, data) -> dict[str, np.ndarray]:
    """Per proxy task, the first re-pairing's gain of every trajectory pair."""
    fit = learn_embedding(cfg, data)   # time pairing: the first round of a DTW run
    out: dict[str, list[float]] = {}
    for (ks, kt), pairs in fit.pairing.pairs.items():
        cost = feature_costs(fit.embedding.f(data.source[ks]), fit.embedding.g(data.target[kt]))
        out.setdefault(ks.task, []).append(path_gain(cost, dtw(cost), pairs))
    return {task: np.array(v) for task, v in out.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--experiment", choices=sorted(EXPERIMENTS), default="button")
    p.add_argument("--seed", type=int, default=100)
    p.add_argument("--gamma", type=float, default=1.5)
    p.add_argument("--cache", type=Path, required=True)
    p.add_argument("--members", type=int, default=1,
                   help="fits of the embedding side by side (pull's runs use 3)")
    p.add_argument("--velocity-weight", type=float, default=None,
                   help="the embedding input's velocity weight (default: the experiment's)")
    p.add_argument("--as-they-are", action="store_true",
                   help="only the demos as they are (no re-timed settings)")
    a = p.parse_args()
    cfg = RunConfig(experiment=a.experiment, seed=a.seed, cache=a.cache,
                    embedding_members=a.members, velocity_weight=a.velocity_weight)
    data = proxy_data(cfg, proxy_skills(cfg, cfg.spec.source_robot),
                      proxy_skills(cfg, cfg.spec.target_robot))
    settings = {"as they are": data} if a.as_they_are else {
                "as they are": data,
                f"one rate {a.gamma:g}": retimed_data(
                    data, demo_gammas(data.target, a.gamma, 1.0, a.seed)),
                "own paces": retimed_data(data, demo_gammas(data.target, 1.0, 1.5, a.seed))}
    q = " | ".join(f"q{int(100 * x)}" for x in QUANTILES)
    s = " | ".join(f"> {x:g}" for x in SHARES)
    print(f"| seed | demos | proxy | pairs | gain {q} | {s} |\n" + "|---" * 11 + "|")
    for name, d in settings.items():
        for task, g in gains(cfg, d).items():
            print(f"| {a.seed} | {name} | {task} | {len(g)} | "
                  + " | ".join(f"{x:.3f}" for x in np.quantile(g, QUANTILES)) + " | "
                  + " | ".join(f"{(g > x).mean():.2f}" for x in SHARES) + " |", flush=True)


if __name__ == "__main__":
    main()
