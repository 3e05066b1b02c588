"""What a report must state about where it was made: versions and the machine."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

from common.run.versions import versions

__all__ = ["git_revision", "machine", "machine_lines", "parse_machine_lines", "versions"]

REPO = Path(__file__).resolve().parents[2]


# The vector extensions that decide which kernels OpenBLAS and torch take (so whether two
# machines with one model name give the same last bits: docs/results/amd-cpu/).
_SIMD = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512_vnni",
         "avx512_bf16", "amx_tile")


def _cpuinfo() -> dict[str, str]:
    """The first processor's entries of /proc/cpuinfo (empty where there is none)."""
    out: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if not line.strip():
                break
            key, sep, value = line.partition(":")
            if sep:
                out[key.strip()] = value.strip()
    except OSError:
        pass
    return out


def _cpu(info: dict[str, str]) -> dict[str, str]:
    """Model name, family/model/stepping and vector extensions (where /proc/cpuinfo says)."""
    out = {"cpu": info.get("model name") or platform.processor() or "unknown"}
    if "cpu family" in info:
        out["cpu id"] = (f"family {info['cpu family']} model {info.get('model', '?')} "
                         f"stepping {info.get('stepping', '?')}")
    if "flags" in info:
        flags = set(info["flags"].split())
        out["cpu simd"] = " ".join(f for f in _SIMD if f in flags) or "none listed"
    return out


def _memory_gib() -> str:
    try:
        kib = int(Path("/proc/meminfo").read_text().split()[1])
        return f"{kib / 2**20:.1f} GiB"
    except (OSError, ValueError, IndexError):
        return "unknown"


def machine() -> dict[str, str]:
    """CPU (model name, family/model, vector extensions), usable cores, memory and OS (no
    host name)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {**_cpu(_cpuinfo()), "cores": str(cores), "memory": _memory_gib(),
            "os": platform.platform()}


_MACHINE_PREFIX = "- machine "


def machine_lines(info: dict[str, str] | None = None) -> list[str]:
    """A report's Markdown lines for the machine (default: this one), one per entry:
    ``- machine cpu: …``; :func:`parse_machine_lines` reads them back."""
    return [f"{_MACHINE_PREFIX}{k}: {v}" for k, v in (machine() if info is None else info).items()]


def parse_machine_lines(text: str) -> dict[str, str]:
    """The machine entries of a report's text, as :func:`machine_lines` wrote them."""
    out = {}
    for line in text.splitlines():
        if line.startswith(_MACHINE_PREFIX):
            key, sep, value = line[len(_MACHINE_PREFIX):].partition(": ")
            if sep:
                out[key.strip()] = value.strip()
    return out


def git_revision(repo: Path = REPO) -> str:
    """The checked-out commit, with ``+dirty`` when tracked files are modified."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True,
                              check=False).stdout.strip()
    rev = git("rev-parse", "--short", "HEAD") or "unknown"
    return rev + ("+dirty" if git("status", "--porcelain", "--untracked-files=no") else "")
