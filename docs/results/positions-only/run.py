"""``run_local.py --inproc`` with the embedding learned on the position half of each agent state
only (joint angles, tendon lengths; the velocities dropped from f's and g's input), run from
the repo root::

    python docs/results/positions-only/run.py --experiment pull --seed 100 --iterations 20 \\
        --out runs/positions/seed100 --cache runs/cache_positions

Everything else is the run's own: the same proxy demos (their velocity halves left out), the
same method, pairing, ensemble and training, the same transfer cost, α schedule and source
demonstrations (the velocity weight does not apply: there are no velocities to weigh, so
the fit reads its position halves at ``--velocity-weight 1``, as every run here was made). It
asks what ``velocity_probe.py`` (``../pull-cond7-diagnosis/``) suggests: the
learned space misreads the hand along pull's paths partly because pull's velocities lie outside
the reach demos'; a space that never sees velocities cannot extrapolate in them. A departure
from the paper (whose state includes the velocities), so not an option of the product.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import sys  # noqa: E402
from dataclasses import dataclass, replace  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from common.embedding.data import ProxyData  # noqa: E402
from common.embedding.embedding import FitResult, MappedEmbedding, _numpy_apply  # noqa: E402
from common.run import inproc, pipeline  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.scripts import run_patched  # noqa: E402


@dataclass(frozen=True, eq=False)
class PositionsOnly:
    """An embedding fitted on position halves, applied to whole agent states (positions
    first, as every robot's agent state is laid out): each side reads the first
    ``source_dim`` / ``target_dim`` entries, the sizes ``inner`` was fitted on."""

    inner: MappedEmbedding

    @property
    def method(self) -> str:
        return self.inner.method

    @property
    def feature_dim(self) -> int:
        return self.inner.feature_dim

    @property
    def meta(self) -> dict:
        return {**self.inner.meta, "input": "positions"}

    def f_torch(self, x: torch.Tensor) -> torch.Tensor:
        return self.inner.f_torch(x[..., : self.inner.source_dim])

    def g_torch(self, x: torch.Tensor) -> torch.Tensor:
        return self.inner.g_torch(x[..., : self.inner.target_dim])

    def f(self, s: np.ndarray) -> np.ndarray:
        return _numpy_apply(self.f_torch, s)

    def g(self, s: np.ndarray) -> np.ndarray:
        return _numpy_apply(self.g_torch, s)

    def to_params(self) -> dict:
        raise NotImplementedError("a diagnostic's embedding is not sent anywhere")


def _halves(trajs: dict) -> dict:
    return {k: np.ascontiguousarray(v[:, : v.shape[1] // 2]) for k, v in trajs.items()}


def learn_on_positions(cfg: RunConfig, data: ProxyData, say=lambda _m: None) -> FitResult:
    """The run's own embedding fit, on the position halves of the proxy demos."""
    half = ProxyData(_halves(data.source), _halves(data.target), data.source_robot,
                     data.target_robot)
    fit: FitResult = pipeline.learn_embedding(replace(cfg, velocity_weight=1.0), half, say)
    say(f"embedding input: positions only ({half.source_dim} + {half.target_dim} dims)")
    return replace(fit, embedding=PositionsOnly(fit.embedding))


def _patch(_options) -> None:
    inproc.learn_embedding = learn_on_positions


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch)


if __name__ == "__main__":
    sys.exit(main())
