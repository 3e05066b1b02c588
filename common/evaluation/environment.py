"""What a report must state about where it was made: versions and the machine."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

from common.versions import versions

__all__ = ["git_revision", "machine", "versions"]

REPO = Path(__file__).resolve().parents[2]


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _memory_gib() -> str:
    try:
        kib = int(Path("/proc/meminfo").read_text().split()[1])
        return f"{kib / 2**20:.1f} GiB"
    except (OSError, ValueError, IndexError):
        return "unknown"


def machine() -> dict[str, str]:
    """CPU, usable cores, memory and OS (no host name)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": _cpu_model(), "cores": str(cores), "memory": _memory_gib(),
            "os": platform.platform()}


def git_revision(repo: Path = REPO) -> str:
    """The checked-out commit, with ``+dirty`` when tracked files are modified."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True,
                              check=False).stdout.strip()
    rev = git("rev-parse", "--short", "HEAD") or "unknown"
    return rev + ("+dirty" if git("status", "--porcelain", "--untracked-files=no") else "")
