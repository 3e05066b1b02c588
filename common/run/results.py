"""The results of one transfer run: ``results.json`` and ``curve.png`` in an output folder.

The JSON is the contract that the evaluation sweeps read; :func:`load_results` checks it.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

RESULTS_VERSION = 1


@dataclass(frozen=True)
class RunResults:
    """What one run of the target's test-task learning produced.

    Attributes:
        experiment: ``button`` or ``pull``.
        method: the transfer method (``ifs``, ``none``, ``cca``, ...).
        alignment: ``time`` or ``dtw``.
        seed: the run's seed.
        success_rate: one value in [0, 1] per target iteration: the share of that iteration's
            test-task episodes that succeeded.
        episodes_per_iteration: target episodes per iteration (samples × conditions).
        wall_s: wall time of the whole run in seconds.
        command: the command line that made it.
        extra: anything else worth keeping (per-iteration cost, versions, ...).
    """

    experiment: str
    method: str
    alignment: str
    seed: int
    success_rate: list[float]
    episodes_per_iteration: int
    wall_s: float
    command: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        bad = [s for s in self.success_rate if not (0.0 <= s <= 1.0) or math.isnan(s)]
        if bad:
            raise ValueError(f"success rates must lie in [0, 1], got {bad[:3]}")


def save_results(results: RunResults, out_dir: Path) -> Path:
    """Write ``results.json`` and ``curve.png`` into ``out_dir``; returns the JSON path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "results.json"
    payload = {"version": RESULTS_VERSION, **asdict(results)}
    path.write_text(json.dumps(payload, indent=2) + "\n")
    plot_curves({results.method: results.success_rate}, out_dir / "curve.png",
                title=f"{results.experiment}: {results.method} ({results.alignment}), "
                      f"seed {results.seed}")
    return path


def load_results(path: Path) -> RunResults:
    """Read a ``results.json``, refusing other versions or missing fields."""
    payload = json.loads(Path(path).read_text())
    version = payload.pop("version", None)
    if version != RESULTS_VERSION:
        raise ValueError(f"{path}: results version {version!r}, expected {RESULTS_VERSION}")
    return RunResults(**payload)


def pyplot() -> ModuleType:
    """matplotlib's pyplot on the file-only Agg backend (no display needed; imported late, as
    only plotting needs it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Figure, path: Path, title: str | None = None) -> Path:
    """Lay out ``fig`` (under ``title``), write it to ``path`` (folders made) and close it."""
    if title is not None:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    pyplot().close(fig)
    return Path(path)


def plot_curves(curves: dict[str, list[float]], path: Path, title: str = "",
                bands: dict[str, tuple[list[float], list[float]]] | None = None) -> None:
    """Success rate against target iteration, one line per named curve, saved as a PNG;
    ``bands`` (lower, upper) per name shades an interval around a curve."""
    from matplotlib.ticker import MaxNLocator

    plt = pyplot()

    many = len(curves) > 4   # room for a legend beside the axes
    fig, ax = plt.subplots(figsize=(7.5, 4) if many else (5, 3.2), dpi=120)
    for name, ys in curves.items():
        (line,) = ax.plot(range(1, len(ys) + 1), ys, marker="o", markersize=3, label=name)
        if bands and name in bands:
            lo, hi = bands[name]
            ax.fill_between(range(1, len(lo) + 1), lo, hi, color=line.get_color(),
                            alpha=0.1 if many else 0.2)
    ax.set(xlabel="target iteration", ylabel="success rate", ylim=(-0.03, 1.03), title=title)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(alpha=0.3)
    if many:
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    else:
        ax.legend(loc="best", fontsize=8)
    save_figure(fig, path)
