"""Which runs a sweep makes: every (method, alignment, proxies, seed) of one experiment.

Methods that use no embedding (``none``, ``shaped``) run once per seed (their alignment is
irrelevant and recorded as ``time``); the proxy ablation trains ``ifs`` on each single proxy
task with the first alignment (the run on all proxies is the main ``ifs`` run).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from common.run.experiment import ALIGNMENTS, EXPERIMENTS, METHODS, NO_EMBEDDING, RunConfig

DEFAULT_SEEDS = (0, 1, 2, 3, 4)


@dataclass(frozen=True)
class SweepConfig:
    """One evaluation sweep.

    Attributes:
        experiment: ``button`` or ``pull``.
        methods: transfer methods to compare.
        alignments: pairings of the embedding methods.
        ablation: also run the proxy ablation (``ifs`` on each single proxy task).
        seeds: seeds of every run (the interval is over these).
        out: report folder; runs go to ``out/runs/<name>/seed<k>/``.
        base: the options every run shares (sizes, cache); its method, alignment, proxies,
            seed and out are replaced per run.
    """

    experiment: str
    methods: tuple[str, ...] = METHODS
    alignments: tuple[str, ...] = ALIGNMENTS
    ablation: bool = False
    seeds: tuple[int, ...] = DEFAULT_SEEDS
    out: Path = Path("docs/results/button")
    base: RunConfig = RunConfig()

    def __post_init__(self) -> None:
        if self.ablation and len(EXPERIMENTS[self.experiment].proxies) < 2:
            raise ValueError(f"{self.experiment} has a single proxy task: no ablation")
        if not (self.methods and self.alignments and self.seeds):
            raise ValueError("a sweep needs at least one method, alignment and seed")


@dataclass(frozen=True)
class PlannedRun:
    """One run of the sweep: its name (a curve of the report), seed and full configuration."""

    name: str
    cfg: RunConfig
    ablation: bool = False

    @property
    def seed(self) -> int:
        return self.cfg.seed


def run_name(method: str, alignment: str, proxies: tuple[str, ...] | None = None) -> str:
    """``none``, ``ifs-time``, ``ifs-time-reach``: a run's curve label and folder name."""
    if method in NO_EMBEDDING:
        return method
    return "-".join([method, alignment, *(proxies or ())])


def _variants(sweep: SweepConfig) -> list[tuple[str, str, tuple[str, ...] | None, bool]]:
    """(method, alignment, proxies, ablation) of every curve, in report order."""
    out = []
    for method in sweep.methods:
        for a in (sweep.alignments[:1] if method in NO_EMBEDDING else sweep.alignments):
            out.append((method, a if method not in NO_EMBEDDING else "time", None, False))
    if sweep.ablation:
        for proxy in EXPERIMENTS[sweep.experiment].proxies:
            out.append(("ifs", sweep.alignments[0], (proxy,), True))
    return out


def plan_runs(sweep: SweepConfig) -> tuple[PlannedRun, ...]:
    """Every run of the sweep, seed by seed (so a partial sweep has every curve early)."""
    runs = []
    for seed in sweep.seeds:
        for method, alignment, proxies, ablation in _variants(sweep):
            name = run_name(method, alignment, proxies)
            cfg = replace(sweep.base, experiment=sweep.experiment, method=method,
                          alignment=alignment, proxies=proxies, seed=seed,
                          out=sweep.out / "runs" / name / f"seed{seed}")
            runs.append(PlannedRun(name, cfg, ablation))
    return tuple(runs)


def curve_names(runs: tuple[PlannedRun, ...]) -> list[str]:
    """The distinct run names in plan order."""
    return list(dict.fromkeys(r.name for r in runs))
