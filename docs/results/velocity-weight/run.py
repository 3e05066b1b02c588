"""``run_local.py --inproc`` with the velocity half of each agent state read at a smaller scale by
the embedding (run from the repo root)::

    python docs/results/velocity-weight/run.py --velocity-weight 0.3 --experiment pull \\
        --seed 100 --iterations 20 --out runs/velocity-weight/w03/seed100 --cache runs/cache

Every option of ``run_local.py`` is taken as is. ``--velocity-weight W`` (0 < W ≤ 1) divides
the normaliser's std of every velocity dimension by W, so that after the per-dimension
normalisation the velocities vary W times as much as the positions (unit variance) instead of
as much: f and g still see the whole state the paper gives them (joint angles or tendon
lengths and their velocities), but the velocities start out W times as loud in the first
layer and weigh W² in the decoders' reconstruction loss. W = 1 is the product; W → 0 tends to
``../positions-only/``'s departure (velocities left out). The normaliser is stored with the
embedding, so the transfer cost reads states the same way. It replaces
``common.embedding.factory.Normalizer`` in this process and changes nothing else; every robot's
agent state is laid out positions first, velocities second, in equal halves.
"""

from __future__ import annotations

from common.threads import limit_threads

limit_threads()

import argparse  # noqa: E402

import numpy as np  # noqa: E402

from common.embedding import factory  # noqa: E402
from common.embedding.normalize import DEFAULT_STD_FLOOR, Normalizer  # noqa: E402
from common.experiment import add_run_args, run_config_from_args  # noqa: E402
from common.scripts import run_script  # noqa: E402


def velocity_weighted(weight: float) -> type:
    """:class:`Normalizer` with a ``fit`` that makes velocities ``weight`` times as loud."""

    class VelocityWeighted(Normalizer):
        @staticmethod
        def fit(states: np.ndarray, std_floor: float = DEFAULT_STD_FLOOR) -> Normalizer:
            norm = Normalizer.fit(states, std_floor)
            half = norm.dim // 2
            std = norm.std.copy()
            std[half:] /= weight
            return Normalizer(norm.mean, std)

    return VelocityWeighted


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--velocity-weight", dest="velocity_weight", type=float, required=True,
                   help="scale of the velocity dimensions after normalisation (1: the product)")
    add_run_args(p)
    ns = p.parse_args()
    if not 0.0 < ns.velocity_weight <= 1.0:
        p.error("--velocity-weight must be in (0, 1]")
    factory.Normalizer = velocity_weighted(ns.velocity_weight)
    run_script(run_config_from_args(ns), __file__)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
