"""Wall time of the whole default ``python run_local.py --inproc`` from a cold cache (a fresh
temporary skill cache), and where it goes; the baseline is the same command run again on the
now warm cache, in the same run.

The time is split by the run's own progress lines: the interval before each line goes to that
line's stage (``skill arm3/reach``, ``embedding``, ``target iterations``, ...); the interval
before the first line is start-up (interpreter and imports, plus the first progress step, i.e.
one iteration of the first skill). Stages are read from the in-process runner's lines; with
``--distributed`` lines the parser does not know add to the stage before them.

    python benchmarks/cold_start.py [--distributed] [--no-warm] [--baseline 4650ad31]
                                    [-- run_local options]

``--baseline REV`` runs the same commands in a temporary worktree of REV afterwards (same
machine, same run) and prints the ratios. Targets (issue 38): the default ``python
run_local.py`` cold ≤ 30 s on the Intel 2-core machines (≤ 45 s on the AMD ones), warm ≤ 10 s;
the cold ``--inproc`` run ≥ 3× faster than 4650ad31.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _baseline import REFERENCE, ROOT, baseline_tree

TARGET_COLD_S, TARGET_COLD_AMD_S, TARGET_WARM_S = 30.0, 45.0, 10.0
STARTUP = "start-up (interpreter, imports)"
SKILL = re.compile(r"^(?:\[[^\]]*\] )?(\w+/\w+)(?: iteration|:)")


def stage_of(line: str) -> str | None:
    """The stage a progress line ends, or None for lines that name none (logs, warnings)."""
    if line.startswith("target ") or " target " in line[:40]:
        return "target iterations"
    if "embedding" in line:
        return "embedding"
    if line.startswith("wrote"):
        return "writing results"
    m = SKILL.match(line)
    return f"skill {m.group(1)}" if m else None


def timed_run(cmd: list[str], cwd: Path = ROOT) -> tuple[float, dict[str, float], int]:
    """Run ``cmd`` in ``cwd`` (a tree whose code it runs); returns its wall time, seconds per
    stage, and its exit status."""
    stages: dict[str, float] = {}
    start = last = time.perf_counter()
    stage, first = STARTUP, True
    env = dict(os.environ, PYTHONPATH=str(cwd))
    with subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, bufsize=1) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            now = time.perf_counter()
            known = stage_of(line.strip())
            name = STARTUP if first else known or stage
            stages[name] = stages.get(name, 0.0) + now - last
            stage, first, last = known or stage, False, now
        rc = proc.wait()
    end = time.perf_counter()
    stages["exit"] = end - last
    return end - start, stages, rc


def show(label: str, wall: float, stages: dict[str, float], rc: int) -> None:
    print(f"{label}: {wall:.1f} s (exit status {rc})")
    for name, s in sorted(stages.items(), key=lambda kv: -kv[1]):
        print(f"  {name:34s} {s:7.1f} s  {100 * s / wall:5.1f}%")


def cold_and_warm(tree: Path, args: argparse.Namespace, label: str) -> tuple[float, float]:
    """Time the command in ``tree`` from a fresh cache, then (unless ``--no-warm``) again on
    the now warm one; prints both splits, returns the two walls (warm: NaN if skipped)."""
    with tempfile.TemporaryDirectory(prefix="cold-start-") as tmp:
        cmd = [sys.executable, "run_local.py", *([] if args.distributed else ["--inproc"]),
               "--cache", f"{tmp}/cache", "--out", f"{tmp}/out", *args.extra]
        print(f"{label}: {' '.join(cmd[1:])}", flush=True)
        cold = timed_run(cmd, tree)
        show(f"{label}, cold cache", *cold)
        warm = (float("nan"),)
        if not args.no_warm:
            warm = timed_run(cmd, tree)
            show(f"{label}, warm cache (skills loaded from the cache)", *warm)
    return cold[0], warm[0]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--distributed", action="store_true",
                   help="time the distributed default (router + services) instead of --inproc")
    p.add_argument("--no-warm", action="store_true", help="skip the warm-cache runs")
    p.add_argument("--baseline", metavar="REV", default=None,
                   help=f"also time commit REV (e.g. {REFERENCE}, the code before issue 38) in "
                        "a temporary worktree, in the same run, and print the ratios")
    p.add_argument("extra", nargs="*", help="options passed to run_local.py (after --)")
    args = p.parse_args()
    cold, warm = cold_and_warm(ROOT, args, "this tree")
    if args.baseline:
        with baseline_tree(args.baseline) as tree:
            old_cold, old_warm = cold_and_warm(tree, args, f"at {args.baseline}")
        print(f"ratio (old / new): cold {old_cold / cold:.2f}x, warm {old_warm / warm:.2f}x  "
              f"[target: cold >= 3x]")
    print(f"cold {cold:.1f} s [target <= {TARGET_COLD_S:.0f} s on Intel, "
          f"<= {TARGET_COLD_AMD_S:.0f} s on AMD], warm {warm:.1f} s "
          f"[target <= {TARGET_WARM_S:.0f} s]")


if __name__ == "__main__":
    main()
