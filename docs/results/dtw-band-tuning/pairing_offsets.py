"""How far the EM-DTW re-pairing moves button's proxy pairs off the time diagonal (run from the
repo root)::

    python docs/results/dtw-band-tuning/pairing_offsets.py --seeds 100 101 --cache DIR

Learns (or loads) the proxy skills of the seed, fits the embedding with ``--alignment dtw`` as a
run does, and prints, per proxy task, the number of pairs and how far apart in time the paired
steps are (|i − j| of each pair).
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.run.experiment import RunConfig  # noqa: E402
from common.run.pipeline import learn_embedding, proxy_data, proxy_skills  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[100, 101])
    p.add_argument("--cache", type=Path, required=True)
    args = p.parse_args()
    for seed in args.seeds:
        cfg = RunConfig(experiment="button", method="ifs", alignment="dtw", seed=seed,
                        cache=args.cache)
        data = proxy_data(cfg, proxy_skills(cfg, "arm3"), proxy_skills(cfg, "arm4"))
        offsets: dict[str, list[np.ndarray]] = {}
        for (source_key, _), idx in learn_embedding(cfg, data).pairing.pairs.items():
            offsets.setdefault(source_key.task, []).append(np.abs(idx[:, 0] - idx[:, 1]))
        for task, parts in offsets.items():
            d = np.concatenate(parts)
            print(f"seed {seed} {task}: {len(d)} pairs, |i - j| mean {d.mean():.1f}, "
                  f"90th percentile {np.percentile(d, 90):.0f}, off the diagonal "
                  f"{np.mean(d > 0):.2f}, more than 5 steps off {np.mean(d > 5):.2f}")


if __name__ == "__main__":
    main()
