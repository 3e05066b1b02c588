"""The canonical correlations of the product's CCA on each seed's proxy data (time pairs),
all six directions, most correlated first; run from the repo root::

    python docs/results/cca-directions/correlations.py --experiment button \\
        --seeds 100 101 102 103 104 105 106 107 108 109 --cache runs/cache \\
        --out docs/results/cca-directions/correlations-button.json

A direction CCA keeps is one where the two robots' normalised states move together; the
ones ``--cca-dim`` leaves out are the less correlated. Prints a Markdown table and writes the
figures as JSON.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.embedding.factory import fit_embedding_logged  # noqa: E402
from common.embedding.pairing import time_pairing  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.pipeline import embedding_config, proxy_data, proxy_skills  # noqa: E402


def correlations(experiment: str, seed: int, cache: Path) -> list[float]:
    """The product CCA's canonical correlations on one seed's proxy data."""
    cfg = RunConfig(experiment=experiment, seed=seed, cache=cache)
    data = proxy_data(cfg, proxy_skills(cfg, cfg.spec.source_robot),
                      proxy_skills(cfg, cfg.spec.target_robot))
    fit = fit_embedding_logged("cca", data, time_pairing(data, cfg.proxy_tasks),
                               embedding_config(cfg), seed)
    return list(fit.info["correlations"])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--experiment", choices=("button", "pull"), default="button")
    p.add_argument("--seeds", type=int, nargs="+", required=True)
    p.add_argument("--cache", type=Path, required=True, help="the known skills' cache")
    p.add_argument("--out", type=Path, required=True, help="JSON file of the figures")
    ns = p.parse_args()
    rows = {s: correlations(ns.experiment, s, ns.cache) for s in ns.seeds}
    mean = np.mean(list(rows.values()), axis=0)
    k = len(mean)
    print("| seed | " + " | ".join(f"ρ{i + 1}" for i in range(k)) + " |")
    print("|---" * (k + 1) + "|")
    for s, r in [*rows.items(), ("mean", mean)]:
        print(f"| {s} | " + " | ".join(f"{v:.3f}" for v in r) + " |")
    ns.out.parent.mkdir(parents=True, exist_ok=True)
    ns.out.write_text(json.dumps({"experiment": ns.experiment, "correlations":
                                  {str(s): r for s, r in rows.items()},
                                  "mean": mean.tolist()}, indent=1) + "\n")


if __name__ == "__main__":
    main()
