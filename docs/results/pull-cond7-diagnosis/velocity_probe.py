"""Is it the velocities? Where pull's learned space misreads the hand along pull's paths
(``task_region_probe.py``: 7-10 cm through g against 1.3 cm on reach), are the pull states off
the reach states in their positions (joint angles, tendon lengths) or in their velocities?
Per tuning seed and held-out pull condition (run from the repo root)::

    python docs/results/pull-cond7-diagnosis/velocity_probe.py \\
        --seeds 100 101 102 103 105 106 107 108 109 [--positions-only] --cache DIR --out FILE.json
    python docs/results/pull-cond7-diagnosis/velocity_probe.py --summarize FILE.json ... \\
        [--outcomes docs/results/pull-cond7-diagnosis/f5d53b3]

The embedding, the ridge probe (fitted on f's features of the source's reach demos) and the
pull states (the source's pull demos through f, the tendon arm's shaped-cost pull episodes
through g) are ``task_region_probe.py``'s. For each pull state it also measures how far the
state is from the reach demos the embedding was trained on, in the position half and in the
velocity half of the agent state separately (the distance to the nearest reach demo state, each
dimension scaled by the reach demos' spread), and reads the probe again on two edited states:

- ``vel_swap``: the velocity half replaced by that of the reach demo state nearest in position
  (a pose of the pull path moving as the reach demos move there);
- ``vel_zero``: the velocity half set to zero (the pose held still; reach episodes end still).

The same edits on held-out reach episodes (``reach_*``) are the control: there the velocities
are those the embedding was trained on, so what an edit costs on reach is what it costs
without any extrapolation. A diagnostic, not an option of the product: it changes nothing.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from task_region_probe import (  # noqa: E402  (the script beside this one)
    against_outcomes,
    demo_ee,
    probe_rmse,
    pull_paths,
    reach_probe_data,
)

from common.run.experiment import RunConfig  # noqa: E402
from common.run.pipeline import agent_states, learn_embedding, proxy_data, proxy_skills  # noqa: E402
from common.run.skills import heldout_rollouts  # noqa: E402
from common.run.views.embedding_quality import _agent, _demo_inputs, _ee  # noqa: E402

EDITS = ("base", "vel_swap", "vel_zero")


class ReachStates:
    """The reach demo states of one robot, split into their position and velocity halves and
    scaled per dimension by the demos' spread, for nearest-neighbour look-ups."""

    def __init__(self, states: np.ndarray) -> None:
        self.half = states.shape[1] // 2
        self.sd = np.maximum(states.std(0), 1e-9)
        self.pos, self.vel = states[:, :self.half], states[:, self.half:]

    def _nearest(self, query: np.ndarray, ref: np.ndarray, sd: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        d = np.linalg.norm((query[:, None] - ref[None]) / sd, axis=-1)
        i = d.argmin(1)
        return i, d[np.arange(len(d)), i]

    def distances(self, states: np.ndarray) -> tuple[float, float]:
        """Mean scaled distance of ``states`` to the nearest reach state, position half and
        velocity half separately."""
        h = self.half
        _, dp = self._nearest(states[:, :h], self.pos, self.sd[:h])
        _, dv = self._nearest(states[:, h:], self.vel, self.sd[h:])
        return float(dp.mean()), float(dv.mean())

    def edit(self, states: np.ndarray, how: str) -> np.ndarray:
        """``states`` with the velocity half edited as ``how`` (one of ``EDITS``) says."""
        if how == "base":
            return states
        out = states.copy()
        if how == "vel_zero":
            out[:, self.half:] = 0.0
        else:
            i, _ = self._nearest(states[:, :self.half], self.pos, self.sd[:self.half])
            out[:, self.half:] = self.vel[i]
        return out


def _figures(prefix: str, apply, reach: ReachStates, fit, states: np.ndarray,
             ee: np.ndarray) -> dict[str, float]:
    """Probe errors of ``states`` [n, d] (true hand ``ee`` [n, 2]) under each edit, and their
    distances to the reach demos."""
    row = {f"{prefix}{how}": probe_rmse(fit, apply(reach.edit(states, how)), ee)
           for how in EDITS}
    row[f"{prefix}d_pos"], row[f"{prefix}d_vel"] = reach.distances(states)
    return row


def _heldout(skill, n: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Agent states and hands of ``n`` held-out reach episodes per condition, stacked."""
    trajs = heldout_rollouts(skill, n)
    return (np.concatenate(list(_agent(trajs, skill, None).values())),
            np.concatenate(list(_ee(trajs).values())))


def _positions_only_fit():
    """``../positions-only/run.py``'s fit on the position halves (imported by path)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "positions-only"))
    from run import learn_on_positions
    return learn_on_positions


def seed_rows(seed: int, cache: Path, positions_only: bool = False) -> list[dict]:
    """The figures of one seed, one row per held-out pull condition (printed as they come);
    ``positions_only``: the embedding of ``../positions-only/`` instead of pull's own."""
    cfg = RunConfig(experiment="pull", method="ifs", seed=seed, cache=cache)
    source, target = proxy_skills(cfg, "arm3"), proxy_skills(cfg, "tendon3")
    learn = _positions_only_fit() if positions_only else learn_embedding
    emb = learn(cfg, proxy_data(cfg, source, target)).embedding
    fit = reach_probe_data(emb, source["reach"])
    reach_s = ReachStates(_demo_inputs(source["reach"], None))
    reach_t = ReachStates(_demo_inputs(target["reach"], None))
    control = {**_figures("reach_f_", emb.f, reach_s, fit, *_heldout(source["reach"])),
               **_figures("reach_g_", emb.g, reach_t, fit, *_heldout(target["reach"]))}
    src, tendon = pull_paths(cfg, cache)
    src_ee, tendon_ee = demo_ee(src), demo_ee(tendon)
    rows = []
    for m in src.spec.conditions:
        s, t = agent_states(src, m), agent_states(tendon, m)
        rows.append({"seed": seed, "condition": m,
                     **_figures("f_", emb.f, reach_s, fit, s.reshape(-1, s.shape[-1]),
                                src_ee[m].reshape(-1, 2)),
                     **_figures("g_", emb.g, reach_t, fit, t.reshape(-1, t.shape[-1]),
                                tendon_ee[m].reshape(-1, 2)),
                     **control})
        print(" ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                       for k, v in rows[-1].items()), flush=True)
    return rows


def _ci(x: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
    """Mean and 95% bootstrap interval of ``x`` (over its cells)."""
    boots = rng.choice(x, size=(10000, len(x))).mean(1)
    return float(x.mean()), *np.percentile(boots, [2.5, 97.5])


def summarize(files: list[Path], outcomes: Path | None) -> None:
    """The cells of all ``files`` pooled: each figure's mean, each edit's change of the probe
    error against ``base`` with a bootstrap interval over the cells, and, given ``outcomes``,
    g's figures against the ``ifs`` target's outcome per cell (``task_region_probe.py``)."""
    rng = np.random.default_rng(0)
    rows = [r for path in files for r in json.loads(path.read_text())]
    print(f"{len(rows)} cells (seed x condition) from {len(files)} file(s)")
    for side in ("f_", "g_", "reach_f_", "reach_g_"):
        # the reach control is one figure per seed, repeated on its rows
        cells = list({r["seed"]: r for r in rows}.values()) if side.startswith("reach") \
            else rows
        base = np.array([r[f"{side}base"] for r in cells])
        parts = [f"base {base.mean():.3f} m",
                 f"d_pos {np.mean([r[side + 'd_pos'] for r in cells]):.2f}",
                 f"d_vel {np.mean([r[side + 'd_vel'] for r in cells]):.2f}"]
        for how in EDITS[1:]:
            mean, lo, hi = _ci(np.array([r[f"{side}{how}"] for r in cells]) - base, rng)
            parts.append(f"{how} {mean:+.3f} [{lo:+.3f}, {hi:+.3f}]")
        print(f"  {side[:-1]:8s} ({len(cells)}): " + ", ".join(parts))
    if outcomes is not None:
        against_outcomes(rows, ("g_base", "g_vel_swap", "g_vel_zero", "g_d_pos", "g_d_vel"),
                         outcomes)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103, 105])
    p.add_argument("--cache", type=Path)
    p.add_argument("--out", type=Path)
    p.add_argument("--positions-only", action="store_true",
                   help="probe ../positions-only/'s embedding (fitted on positions alone; "
                        "its edits then change nothing)")
    p.add_argument("--summarize", type=Path, nargs="+", metavar="FILE",
                   help="print the figures of these --out files (pooled) instead of running")
    p.add_argument("--outcomes", type=Path,
                   help="with --summarize: per_condition.py's folder of the same seeds and "
                        "embedding (docs/results/pull-cond7-diagnosis/f5d53b3)")
    args = p.parse_args()
    if args.summarize:
        summarize(args.summarize, args.outcomes)
        return
    if args.cache is None or args.out is None:
        p.error("--cache and --out are required unless --summarize is given")
    rows = [row for seed in args.seeds
            for row in seed_rows(seed, args.cache, args.positions_only)]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
