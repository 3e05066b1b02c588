"""One sweep made by one process against the same sweep with ``--jobs N``, each from a fresh
skill cache and output folder.

    python benchmarks/parallel_sweep.py [--jobs 2] [--full] [--out runs/bench-jobs]

Prints the wall time of each, their ratio, and whether the two made the same runs (success
curve and cost of every run equal). By default a small pull sweep (ifs and none, time pairing,
four seeds, short episodes); ``--full`` uses the real sizes (about 25 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMALL = ["--T", "50", "--samples", "3", "--skill-iterations", "5", "--iterations", "6",
         "--embedding-epochs", "50"]


def sweep(args: list[str], out: Path) -> float:
    """Run ``python -m common.evaluation args`` into ``out``; its wall time in seconds."""
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "common.evaluation", *args, "--out",
                           str(out / "report"), "--cache", str(out / "cache")], cwd=ROOT,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"sweep failed ({proc.returncode}):\n{proc.stdout[-3000:]}"
                         f"{proc.stderr[-3000:]}")
    return time.perf_counter() - t0


def runs(out: Path) -> dict[str, tuple]:
    """Every run's (success curve, cost curve), by its folder."""
    found = {}
    for path in sorted((out / "report").glob("runs/*/seed*/results.json")):
        data = json.loads(path.read_text())
        found[path.parent.name + "/" + path.parent.parent.name] = (
            data["success_rate"], data["extra"]["cost"])
    return found


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--full", action="store_true", help="the real run sizes")
    p.add_argument("--out", type=Path, default=ROOT / "runs" / "bench-jobs")
    ns = p.parse_args()
    args = ["--experiment", "pull", "--methods", "ifs", "none", "--alignments", "time",
            "--seeds", "0", "1", "2", "3", *([] if ns.full else SMALL)]
    one = sweep(args, ns.out / "jobs1")
    many = sweep([*args, "--jobs", str(ns.jobs)], ns.out / f"jobs{ns.jobs}")
    a, b = runs(ns.out / "jobs1"), runs(ns.out / f"jobs{ns.jobs}")
    same = sorted(a) == sorted(b) and all(a[k] == b[k] for k in a)
    print(f"one process: {one:.1f} s; --jobs {ns.jobs}: {many:.1f} s; ratio {many / one:.2f}")
    print(f"{len(a)} runs each; the same curves and costs: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
