"""Compare settings run on the same seeds: a table of success and AUC, paired by seed.

    python -m common.evaluation.variants runs/tune/button --baseline time --at 7 10 15

Reads ``ROOT/<name>/seed<k>/results.json`` (the folders ``run_local.py --inproc --out`` writes;
several roots may be given: a setting's seeds are gathered from all of them, a seed in a later
root replacing the same seed of the same name in an earlier one; a root whose run folders are
committed as a table, ``runs.jsonl``, is read from its rows ``<name>/seed<k>``:
:mod:`common.evaluation.table`) and prints a
Markdown table: per setting, the seeds, the mean success at the given iterations and the AUC
with 95% bootstrap intervals over seeds, and the AUC difference to the baseline paired by seed
(``--paired-at I`` adds the difference in success at iteration I, paired likewise: where a bar
is read at one iteration; ``--window A B`` the mean success over iterations A to B and its
difference, paired: where a setting can change only part of a run); ``--plot PNG`` also draws
the settings' mean curves; ``--seeds`` keeps only the runs of the seeds it names (a block of
fresh seeds, say, beside the whole).
Only the seeds every setting ran are used, so that the rows compare like with like; seeds
missing somewhere are named.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from common.evaluation.stats import (
    Interval,
    Summary,
    bootstrap_ci,
    paired_auc_difference,
    summarize,
)
from common.evaluation.table import runs_matching
from common.run.results import RunResults, load_results, plot_curves


def load_settings(roots: Sequence[Path]) -> dict[str, dict[int, RunResults]]:
    """Every ``<root>/<name>/seed<k>/results.json``, by name then seed; a name's seeds are
    gathered over the roots, a later root's run replacing an earlier one of the same seed. A
    root without such run folders is read from the table that holds it (its rows
    ``<name>/seed<k>``)."""
    out: dict[str, dict[int, RunResults]] = {}
    for root in roots:
        found: dict[str, dict[int, RunResults]] = {}
        folders = sorted(p for p in Path(root).iterdir() if p.is_dir()) \
            if Path(root).is_dir() else []
        for folder in folders:
            runs = {r.seed: r for r in map(load_results, sorted(folder.glob("seed*/results.json")))}
            if runs:
                found[folder.name] = runs
        if not found:
            for run, res in runs_matching(root, depth=2) or []:
                found.setdefault(run.parts[0], {})[res.seed] = res
        for name, runs in sorted(found.items()):
            out.setdefault(name, {}).update(runs)
    return out


def select_seeds(settings: dict[str, dict[int, RunResults]],
                 seeds: Sequence[int]) -> dict[str, dict[int, RunResults]]:
    """Each setting's runs of ``seeds`` only (ValueError naming any seed that no setting ran,
    so that a mistyped seed is not silently left out)."""
    ran = set().union(*(set(runs) for runs in settings.values()))
    if unknown := sorted(set(seeds) - ran):
        raise ValueError(f"no setting ran seeds {unknown}")
    return {name: {s: r for s, r in runs.items() if s in seeds} for name, runs in settings.items()}


def common_seeds(settings: dict[str, dict[int, RunResults]]) -> list[int]:
    """The seeds every setting ran (ValueError if none)."""
    seeds = sorted(set.intersection(*(set(runs) for runs in settings.values())))
    if not seeds:
        raise ValueError("the settings share no seed")
    return seeds


def summaries(settings: dict[str, dict[int, RunResults]]) -> dict[str, Summary]:
    """Each setting's statistics over the seeds common to every setting."""
    seeds = common_seeds(settings)
    return {name: summarize(name, [runs[s] for s in seeds]) for name, runs in settings.items()}


def plot_variants(settings: dict[str, dict[int, RunResults]], path: Path) -> None:
    """Each setting's mean success curve over the common seeds, with its 95% band."""
    sums = summaries(settings)
    title = f"mean success over {len(common_seeds(settings))} seeds (95% CI)"
    plot_curves({n: list(s.curve_mean) for n, s in sums.items()}, path, title=title,
                bands={n: (list(s.curve_lo), list(s.curve_hi)) for n, s in sums.items()})


def _success_at(runs: dict[int, RunResults], seeds: Sequence[int], i: int) -> np.ndarray:
    return np.array([runs[s].success_rate[i - 1] for s in seeds])


def _window_mean(runs: dict[int, RunResults], seeds: Sequence[int],
                 window: tuple[int, int]) -> np.ndarray:
    """Each seed's mean success over iterations ``window[0]`` to ``window[1]`` (1-based)."""
    a, b = window
    return np.array([np.mean(runs[s].success_rate[a - 1:b]) for s in seeds])


def variants_table(settings: dict[str, dict[int, RunResults]], baseline: str,
                   at: Sequence[int], paired_at: Sequence[int] = (), digits: int = 2,
                   window: tuple[int, int] | None = None) -> str:
    """The Markdown table over the seeds common to every setting; ``paired_at``: iterations
    whose success difference to the baseline, paired by seed, gets a column after AUC's;
    ``window``: iterations (first, last; 1-based) whose mean success, and its difference to the
    baseline paired by seed, get two columns at the end; ``digits``: decimal places of every
    figure."""
    if baseline not in settings:
        raise ValueError(f"no setting {baseline!r}; have {', '.join(settings)}")
    seeds = common_seeds(settings)
    shortest = min(len(runs[s].success_rate) for runs in settings.values() for s in seeds)
    if bad := [i for i in (*at, *paired_at, *(window or ())) if not 1 <= i <= shortest]:
        raise ValueError(f"iterations {bad} outside 1..{shortest} (the shortest run)")
    if window is not None and window[0] > window[1]:
        raise ValueError(f"the window {window[0]}..{window[1]} is empty")
    sums = summaries(settings)
    head = ["setting", "seeds", *(f"success @{i}" for i in at), "AUC",
            f"AUC minus {baseline}, paired", *(f"@{i} minus {baseline}, paired" for i in paired_at),
            *((f"mean @{window[0]}–{window[1]}", f"mean @{window[0]}–{window[1]} minus "
               f"{baseline}, paired") if window else ())]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, runs in settings.items():
        cells = [name, f"{len(seeds)}"]
        for i in at:
            ci = Interval(*map(float, bootstrap_ci(_success_at(runs, seeds, i))))
            cells.append(ci.text(digits=digits))
        cells.append(sums[name].auc.text(digits=digits))
        diff = paired_auc_difference(sums[baseline], sums[name]) if name != baseline else None
        cells.append(diff.text("+", digits) if diff else "—")
        for i in paired_at:
            d = _success_at(runs, seeds, i) - _success_at(settings[baseline], seeds, i)
            cells.append(Interval(*map(float, bootstrap_ci(d))).text("+", digits)
                         if name != baseline else "—")
        if window is not None:
            mine = _window_mean(runs, seeds, window)
            cells.append(Interval(*map(float, bootstrap_ci(mine))).text(digits=digits))
            d = mine - _window_mean(settings[baseline], seeds, window)
            cells.append(Interval(*map(float, bootstrap_ci(d))).text("+", digits)
                         if name != baseline else "—")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _missing(settings: dict[str, dict[int, RunResults]]) -> list[str]:
    every = set.union(*(set(runs) for runs in settings.values()))
    return [f"{name} lacks seeds {sorted(every - set(runs))}"
            for name, runs in settings.items() if every - set(runs)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m common.evaluation.variants",
                                description=__doc__.splitlines()[0])
    p.add_argument("roots", nargs="+", type=Path, help="folders of <setting>/seed<k>/results.json")
    p.add_argument("--baseline", required=True, help="the setting the others are paired with")
    p.add_argument("--at", nargs="+", type=int, default=[10, 15],
                   help="iterations (1-based) whose mean success is shown (default 10 15)")
    p.add_argument("--paired-at", nargs="+", type=int, default=[], metavar="I",
                   help="iterations (1-based) whose success minus the baseline's, paired by "
                        "seed, gets a column (default none)")
    p.add_argument("--window", nargs=2, type=int, default=None, metavar=("A", "B"),
                   help="also the mean success over iterations A to B (1-based, inclusive) and "
                        "its difference to the baseline, paired by seed (default none)")
    p.add_argument("--digits", type=int, default=2, choices=range(1, 5), metavar="N",
                   help="decimal places of the figures, 1 to 4 (default 2; 3 where a rule's "
                        "threshold sits at the second place)")
    p.add_argument("--only", nargs="+", default=None,
                   help="the settings to show, in this order (default: every one found)")
    p.add_argument("--seeds", nargs="+", type=int, default=None,
                   help="use only the runs of these seeds (default: every seed found)")
    p.add_argument("--plot", type=Path, default=None, metavar="PNG",
                   help="also draw the settings' mean success curves (95%% bands) into PNG")
    a = p.parse_args(argv)
    settings = load_settings(a.roots)
    if unknown := sorted(set(a.only or ()) - set(settings)):
        print(f"error: no setting {', '.join(unknown)}", file=sys.stderr)
        return 2
    if a.only:
        settings = {name: settings[name] for name in a.only}
    try:
        if a.seeds:
            settings = select_seeds(settings, a.seeds)
        window = tuple(a.window) if a.window else None
        print(variants_table(settings, a.baseline, a.at, a.paired_at, a.digits, window), end="")
        if a.plot is not None:
            plot_variants(settings, a.plot)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for line in _missing(settings):
        print(f"note: {line}; left out of every row")
    return 0


if __name__ == "__main__":
    sys.exit(main())
