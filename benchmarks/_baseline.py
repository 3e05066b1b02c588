"""An older commit of this repository checked out beside the working tree, so that a benchmark
can time the old code and the new in the same run, on the same machine (the 2-core machines
lent differ by up to 3× from one another, so only same-run ratios mean anything).

``baseline_tree("4650ad31")`` is a context manager yielding a temporary ``git worktree`` of
that commit (removed afterwards); ``run_json(tree, argv)`` runs a script with that tree's
``common`` first on the path and returns the JSON object it prints last.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = "4650ad31"
"""The commit issue 38's ratios are stated against (the code before the speed work)."""


@contextlib.contextmanager
def baseline_tree(rev: str) -> Iterator[Path]:
    """A detached worktree of ``rev`` in a temporary folder, removed on exit."""
    with tempfile.TemporaryDirectory(prefix="baseline-") as tmp:
        tree = Path(tmp) / rev
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(tree),
                        rev], check=True)
        try:
            yield tree
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           check=False)


def tree_env(tree: Path) -> dict[str, str]:
    """The environment of a child that should import ``tree``'s code (one thread, as the
    benchmarks' own process)."""
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def run_json(tree: Path, argv: Sequence[str]) -> dict:
    """Run ``python argv`` in ``tree`` with its code first on the path; the last line of its
    output parsed as JSON (the child prints its figures as one JSON object)."""
    out = subprocess.run([sys.executable, *argv], cwd=tree, env=tree_env(tree),
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} in {tree} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])
