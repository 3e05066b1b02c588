"""``../pull-cond7-diagnosis/task_region_probe.py`` with ``reachvia`` as pull's second proxy (as
``run.py`` registers it), run from the repo root::

    python docs/results/via-proxy/probe.py --seeds 100 101 --cache DIR --out FILE.json

The probe is fitted on the source's reach demos as there; only the embedding's training data
changes (reach and reachvia pairs).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "pull-cond7-diagnosis"))

import task_region_probe  # noqa: E402
from run import register  # noqa: E402

if __name__ == "__main__":
    register()
    task_region_probe.main()
