"""One BLAS/OpenMP thread per process unless the user says otherwise.

The matrices here are small (a 60-unit MLP, 10×10 dynamics), so extra threads buy little, and
processes that run side by side (the services, two sweeps) oversubscribe the cores: measured,
the distributed run took 2.2× the in-process wall time on 2 cores with default threads. Thread
count also changes floating-point reduction order, so fixing it makes the in-process and the
distributed run give the same curve. Call :func:`limit_threads` before numpy or torch load.
"""

from __future__ import annotations

import os

ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def limit_threads() -> None:
    """Set each of ``ONE_THREAD`` in this process's environment where the user has not."""
    for key, value in ONE_THREAD.items():
        os.environ.setdefault(key, value)
