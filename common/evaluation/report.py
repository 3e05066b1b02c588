"""The report folder of a sweep: figures, a Markdown and a CSV table, strips, ``report.md``.

    <out>/report.md             command, versions, machine, table, per-seed table, figures,
                                paper's claims
    <out>/table.md, table.csv   one row per curve (method, alignment, proxies) over its seeds
    <out>/figure_<a>.png        success vs target iteration per alignment a, mean + 95% band
    <out>/figure_ablation.png   ifs on each proxy task (with --ablation)
    <out>/strips.png            a target episode before and after transfer
"""

from __future__ import annotations

import csv
import datetime as dt
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

from common.evaluation import environment
from common.evaluation.execute import Outcome
from common.evaluation.plan import PlannedRun, SweepConfig, curve_names
from common.evaluation.stats import (
    AT_ITERATIONS,
    BOOTSTRAP_DRAWS,
    BOOTSTRAP_SEED,
    LEVELS,
    Interval,
    Summary,
    area_under_curve,
    paired_auc_difference,
    summarize,
)
from common.evaluation.strips import STRIP_METHODS, save_strips, strip_rows
from common.run.experiment import NO_EMBEDDING, AlphaSchedule
from common.run.results import RunResults, plot_curves
from common.run.views.animation import POLICIES_FILE

PAPER = {   # the paper's §5 statements each report compares against
    "button": "near-perfect success in 7 iterations (ifs); CCA needs about 4x more experience "
              "to reach 60%; no transfer at best 0.0% in 75 iterations",
    "pull": "ifs succeeds; KCCA-quad competitive; CCA and direct slower; random and UMA poor; "
            "no transfer at best 4.2% in 75 iterations",
    "push-image": "from pixels, ifs learns to push the block; random projections and linear "
                  "kernel CCA have some success; no transfer at best 7.1% in 75 iterations",
}


BAR_ITERATION = {"button": 7, "pull": 15}
"""The target iteration (1-based) where the issue's bar reads each experiment's success; an
experiment of a plugin (docs/extending.md) has none, and its reports read the last."""


def bar_iteration(experiment: str, iterations: int) -> int:
    """Where the per-seed table reads success: the bar's iteration, else the last."""
    return BAR_ITERATION.get(experiment, iterations)


def finished(runs: Sequence[PlannedRun], outcomes: Sequence[Outcome]
             ) -> dict[str, list[RunResults]]:
    """The finished runs' results per curve name, curves in the plan's order."""
    done: dict[str, list[RunResults]] = {}
    for o in outcomes:
        if o.results is not None:
            done.setdefault(o.run.name, []).append(o.results)
    return {n: done[n] for n in curve_names(tuple(runs)) if n in done}


def per_seed_table(bar: int, done: dict[str, list[RunResults]]) -> str:
    """Each curve's success at iteration ``bar`` (1-based; a shorter run's last) and its AUC,
    seed by seed (``—``: no run): the spread that the means and intervals of the main table
    summarise."""
    seeds = sorted({r.seed for rs in done.values() for r in rs})
    lines = ["| curve | " + " | ".join(f"seed {s}" for s in seeds) + " |",
             "|---|" + "---|" * len(seeds)]
    for name, rs in done.items():
        by_seed = {r.seed: r.success_rate for r in rs}
        cells = [_seed_cell(by_seed[s], bar) if s in by_seed else "—" for s in seeds]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _seed_cell(curve: Sequence[float], bar: int) -> str:
    return f"{curve[min(bar, len(curve)) - 1]:.2f} · {area_under_curve(curve):.2f}"


def _first_cfg(runs: Sequence[PlannedRun]) -> dict[str, PlannedRun]:
    out: dict[str, PlannedRun] = {}
    for r in runs:
        out.setdefault(r.name, r)
    return out


def _pct(level: float) -> str:
    return f"{level * 100:.0f}"


def _columns() -> list[str]:
    cols = ["name", "method", "alignment", "proxies", "n_seeds", "seeds",
            "episodes_per_iteration", "iterations"]
    for key in [*(f"it{k}" for k in AT_ITERATIONS), "last"]:
        cols += [f"success_{key}", f"success_{key}_lo", f"success_{key}_hi"]
    for lv in LEVELS:
        cols += [f"iterations_to_{_pct(lv)}", f"episodes_to_{_pct(lv)}"]
    return [*cols, "auc", "auc_lo", "auc_hi", "wall_s_mean"]


CSV_COLUMNS = _columns()


def table_rows(sums: dict[str, Summary], runs: Sequence[PlannedRun]) -> list[dict]:
    """The CSV table's rows (missing values empty)."""
    first, rows = _first_cfg(runs), []
    for name, s in sums.items():
        cfg = first[name].cfg
        row = {"name": name, "method": cfg.method, "alignment": cfg.alignment,
               "proxies": "" if cfg.method in NO_EMBEDDING else "+".join(cfg.proxy_tasks),
               "n_seeds": len(s.seeds),
               "seeds": " ".join(map(str, s.seeds)),
               "episodes_per_iteration": s.episodes_per_iteration,
               "iterations": len(s.curve_mean)}
        for k in [*AT_ITERATIONS, -1]:
            key = "last" if k == -1 else f"it{k}"
            iv = s.at.get(k)
            for suffix, v in (("", "mean"), ("_lo", "lo"), ("_hi", "hi")):
                row[f"success_{key}{suffix}"] = "" if iv is None else round(getattr(iv, v), 4)
        for lv in LEVELS:
            it, ep = s.to_level[lv], s.episodes_to(lv)
            row[f"iterations_to_{_pct(lv)}"] = "" if it is None else it
            row[f"episodes_to_{_pct(lv)}"] = "" if ep is None else ep
        row.update(auc=round(s.auc.mean, 4), auc_lo=round(s.auc.lo, 4),
                   auc_hi=round(s.auc.hi, 4), wall_s_mean=round(s.wall_s, 1))
        rows.append(row)
    return rows


def write_csv(rows: list[dict], path: Path) -> Path:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _iv(iv: Interval | None) -> str:
    return "—" if iv is None else iv.text()


def _n(v: int | None) -> str:
    return "never" if v is None else str(v)


def markdown_table(sums: dict[str, Summary]) -> str:
    """The Markdown table: success with 95% intervals, iterations/episodes to 60/90%, AUC."""
    at = " | ".join(f"success @{k}" for k in AT_ITERATIONS)
    lv = " | ".join(f"it. / ep. to {x:.0%}" for x in LEVELS)
    head = f"| curve | seeds | {at} | success @last | {lv} | AUC | wall s |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for name, s in sums.items():
        cells = [name, str(len(s.seeds)), *(_iv(s.at.get(k)) for k in AT_ITERATIONS),
                 f"{_iv(s.at[-1])} (@{len(s.curve_mean)})",
                 *(f"{_n(s.to_level[x])} / {_n(s.episodes_to(x))}" for x in LEVELS),
                 _iv(s.auc), f"{s.wall_s:.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure_groups(sweep: SweepConfig, runs: Sequence[PlannedRun]) -> dict[str, list[str]]:
    """File stem → curve names: one figure per alignment (with the embedding-free methods),
    and the ablation (ifs on all proxies and on each one)."""
    first = _first_cfg(runs)
    main = [n for n, r in first.items() if not r.ablation]
    groups = {f"figure_{a}": [n for n in main if first[n].cfg.method in NO_EMBEDDING
                              or first[n].cfg.alignment == a] for a in sweep.alignments}
    abl = [n for n, r in first.items() if r.ablation]
    if abl:
        a0 = sweep.alignments[0]
        groups["figure_ablation"] = [n for n in main if n in ("none", f"ifs-{a0}")] + abl
    return groups


def write_figures(sweep: SweepConfig, runs: Sequence[PlannedRun],
                  sums: dict[str, Summary]) -> list[Path]:
    """The success figures (mean over seeds, 95% bootstrap band), via ``plot_curves``."""
    paths = []
    for stem, names in figure_groups(sweep, runs).items():
        names = [n for n in names if n in sums]
        if not names:
            continue
        path = sweep.out / f"{stem}.png"
        plot_curves({n: list(sums[n].curve_mean) for n in names}, path,
                    title=f"{sweep.experiment}: {stem.removeprefix('figure_')} (mean, 95% CI)",
                    bands={n: (list(sums[n].curve_lo), list(sums[n].curve_hi)) for n in names})
        paths.append(path)
    return paths


def write_strips(sweep: SweepConfig, runs: Sequence[PlannedRun]) -> Path | None:
    """Strips of the first seed: the initial policy, then each STRIP_METHODS run's final one.

    If some of those runs' final policies are missing (a fresh clone: ``policies.npz`` is not
    committed) and the folder already has its strips, they are kept rather than redrawn with
    rows missing."""
    seed0 = [r for r in runs if r.seed == sweep.seeds[0] and not r.ablation]
    if not seed0:
        return None
    wanted = {r.name: Path(r.cfg.out) / POLICIES_FILE for r in seed0
              if r.cfg.method in STRIP_METHODS}
    finals = {name: path for name, path in wanted.items() if path.is_file()}
    existing = sweep.out / "strips.png"
    if len(finals) < len(wanted) and existing.is_file():
        return existing
    rows = strip_rows(seed0[0].cfg, finals)
    spec = seed0[0].cfg.spec
    return save_strips(rows, sweep.out / "strips.png",
                       f"{spec.target_robot} on {spec.test_task}, seed {sweep.seeds[0]}")


def _claims(experiment: str, sums: dict[str, Summary]) -> list[str]:
    """Our figures next to the paper's statements (only for curves that ran)."""
    lines = [f"- Paper: {PAPER[experiment]}."] if experiment in PAPER else []
    for name in ("ifs-time", "ifs-dtw"):
        s = sums.get(name)
        if s is not None and len(s.curve_mean) >= 7:
            lines.append(f"- {name}: mean success at iteration 7 = {s.curve_mean[6]:.2f} "
                         f"[{s.curve_lo[6]:.2f}, {s.curve_hi[6]:.2f}].")
    ifs, cca = sums.get("ifs-time"), sums.get("cca-time")
    if ifs is not None and cca is not None:
        a, b = ifs.episodes_to(0.6), cca.episodes_to(0.6)
        ratio = f"{b / a:.1f}x" if a and b else "not defined (a curve never reaches 60%)"
        lines.append(f"- episodes to 60%: ifs-time {_n(a)}, cca-time {_n(b)}; ratio {ratio}.")
    for a, b in (("ifs-time", "ifs-dtw"), ("ifs-time", "cca-time")):
        if a in sums and b in sums and (d := paired_auc_difference(sums[a], sums[b])):
            lines.append(f"- AUC of {b} minus {a}, paired by seed: {d.mean:+.2f} "
                         f"[{d.lo:+.2f}, {d.hi:+.2f}]"
                         + (" (the interval holds 0: no difference shown with these seeds)."
                            if d.lo <= 0.0 <= d.hi else "."))
    if "none" in sums:
        s = sums["none"]
        lines.append(f"- none: best mean success in {len(s.curve_mean)} iterations = "
                     f"{max(s.curve_mean):.1%}.")
    return lines


def describe_schedule(schedule: AlphaSchedule) -> str:
    """The α schedule in words, iterations 1-based as in the table."""
    if schedule.late_alpha is None:
        return f"α = {schedule.alpha:g} throughout"
    return (f"α = {schedule.alpha:g} for iterations 1–{schedule.decay_from}, then "
            f"{schedule.late_alpha:g}")


def report_markdown(sweep: SweepConfig, command: str, sums: dict[str, Summary],
                    done: dict[str, list[RunResults]], outcomes: Sequence[Outcome],
                    figures: list[Path], strips: Path | None) -> str:
    """``report.md``: how it was made, then the tables, the figures and the claims (``sums``
    summarise the finished runs ``done``)."""
    bar = bar_iteration(sweep.experiment, sweep.base.iterations)
    base = ", ".join(f"{k}={v}" for k, v in asdict(sweep.base).items()
                     if k not in ("experiment", "method", "alignment", "proxies", "seed", "out",
                                  "cache", "embedding_members", "velocity_weight", "cca_dim"))
    counts = {s: sum(o.status == s for o in outcomes) for s in ("ran", "reused", "failed",
                                                                  "missing")}
    lines = [f"# Evaluation: {sweep.experiment}", "",
             f"Made {dt.datetime.now().astimezone():%Y-%m-%d %H:%M %Z} at commit "
             f"`{environment.git_revision()}` by", "", "```", command, "```", "",
             "## Environment", "",
             *(f"- {k}: {v}" for k, v in environment.versions().items()),
             *environment.machine_lines(), "",
             "## Sweep", "",
             f"- seeds: {' '.join(map(str, sweep.seeds))}; runs: "
             + ", ".join(f"{v} {k}" for k, v in counts.items()),
             f"- run options: {base}",
             f"- transfer weight: {describe_schedule(sweep.base.alpha_schedule)}",
             f"- embedding members: {sweep.base.members}",
             f"- velocity weight of the embedding's input: {sweep.base.velocities:g}",
             f"- canonical directions of cca and kcca-*: {sweep.base.cca_dim or 'all'}",
             *_kept_solved_line(sweep.base.keep_solved_from, done),
             f"- intervals: 95% percentile bootstrap over seeds ({BOOTSTRAP_DRAWS} draws, "
             f"generator seed {BOOTSTRAP_SEED}); iterations to a level are read off the mean "
             "curve; AUC is the mean success over the iterations (1 = success throughout); wall "
             "s is the mean run time (it includes learning the skills only for the first run "
             "of a seed: later runs load them from the cache).", "",
             "## Table", "", markdown_table(sums),
             "## Per seed", "",
             f"Success at iteration {bar} ("
             + ("where the issue's bar reads it" if sweep.experiment in BAR_ITERATION
                else "the last") + "; the last iteration if a run is shorter) · AUC, of each "
             "seed's run:", "",
             per_seed_table(bar, done),
             "## Figures", "", *(f"![{p.stem}]({p.name})" for p in figures), ""]
    if strips is not None:
        lines += ["## Episodes before and after transfer", "", f"![strips]({strips.name})", ""]
    lines += ["## Against the paper", "", *_claims(sweep.experiment, sums), ""]
    bad = [o for o in outcomes if o.status in ("failed", "missing")]
    if bad:
        lines += ["## Not in this report", "",
                  *(f"- {o.run.name} seed {o.run.seed}: {o.status}" for o in bad), ""]
    return "\n".join(lines)


def _kept_solved_line(first: int | None, done: dict[str, list[RunResults]]) -> list[str]:
    """With ``keep_solved_from``: how often the targets went back to a solved policy."""
    if first is None:
        return []
    counts = [len(r.extra.get("kept_solved", [])) for runs in done.values() for r in runs]
    return [f"- solved conditions kept from iteration {first} (`--keep-solved-from`): "
            f"{sum(counts)} reversions in {sum(c > 0 for c in counts)} of {len(counts)} runs "
            "(each run's `extra.kept_solved`)"]


def write_report(sweep: SweepConfig, runs: Sequence[PlannedRun], outcomes: Sequence[Outcome],
                 command: str) -> Path:
    """Write every file of the report folder; returns ``report.md``'s path."""
    sweep.out.mkdir(parents=True, exist_ok=True)
    done = finished(runs, outcomes)
    sums = {n: summarize(n, rs) for n, rs in done.items()}
    write_csv(table_rows(sums, runs), sweep.out / "table.csv")
    (sweep.out / "table.md").write_text(markdown_table(sums))
    figures = write_figures(sweep, runs, sums)
    strips = write_strips(sweep, runs)
    path = sweep.out / "report.md"
    path.write_text(report_markdown(sweep, command, sums, done, outcomes, figures, strips))
    return path
