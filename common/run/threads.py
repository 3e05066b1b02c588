"""One BLAS/OpenMP thread per process unless the user says otherwise.

The matrices here are small (a 60-unit MLP, 10×10 dynamics), so extra threads buy little, and
processes that run side by side (the services, two sweeps) oversubscribe the cores: measured,
the distributed run took 2.2× the in-process wall time on 2 cores with default threads. Thread
count also changes floating-point reduction order, so fixing it makes the in-process and the
distributed run give the same curve. Call :func:`limit_threads` before numpy or torch load.
"""

from __future__ import annotations

import os
from pathlib import Path

ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
REPO_ROOT = Path(__file__).resolve().parents[2]


def limit_threads() -> None:
    """Set each of ``ONE_THREAD`` in this process's environment where the user has not."""
    for key, value in ONE_THREAD.items():
        os.environ.setdefault(key, value)


def child_env() -> dict[str, str]:
    """The environment of a child Python process of this checkout (a service, a skill worker):
    ``ONE_THREAD`` where the user has not set otherwise, unbuffered output, and this checkout
    first on ``PYTHONPATH`` (so a child runs the same code, installed or not)."""
    path = os.pathsep.join(p for p in (str(REPO_ROOT), os.environ.get("PYTHONPATH")) if p)
    return {**ONE_THREAD, **os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": path}
