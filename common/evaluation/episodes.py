"""``episodes.gif`` and ``tracking.png`` for finished sweep runs, which keep only their data.

    python -m common.evaluation.episodes docs/results/pull/runs/ifs-time/seed3 [RUN_DIR ...]

A sweep's run folder (``python -m common.evaluation``) holds ``config.json`` (the run's
options), ``policies.npz`` (the target's final policies) and ``embedding.npz`` (f and g) but no
views, to keep hundreds of runs small; this command makes them in each folder named, as
``run_local.py`` does after a run (:func:`common.run.views.animation.save_views`). Committed
folders do not hold their ``.npz`` files: run the sweep's command (it reuses its finished runs,
but not their ``.npz`` files: those come only with a run made again) to have them.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from common.evaluation.execute import CONFIG_FILE, config_from_record
from common.run.experiment import RunConfig
from common.run.threads import limit_threads
from common.run.views.animation import POLICIES_FILE, save_views
from common.trajopt.io import load_policies


def render_run(folder: Path, cache: Path = RunConfig.cache,
               say: Callable[[str], None] = print) -> list[Path]:
    """Write ``episodes.gif`` and ``tracking.png`` into ``folder`` from the run's
    ``config.json``, ``policies.npz`` and ``embedding.npz`` (the source's demonstrations from
    the skill cache ``cache``, if it holds them); returns the files written."""
    folder = Path(folder)
    for name in (CONFIG_FILE, POLICIES_FILE):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"{folder} holds no {name}: not a finished sweep run folder")
    record = json.loads((folder / CONFIG_FILE).read_text())["config"]
    cfg = config_from_record(record, out=folder, cache=cache)
    return save_views(cfg, load_policies(folder / POLICIES_FILE), say)


def main(argv: list[str] | None = None) -> int:
    limit_threads()
    parser = argparse.ArgumentParser(
        prog="python -m common.evaluation.episodes",
        description="Make episodes.gif (the source's demonstration, the target's initial "
                    "and final policy on every test condition) and tracking.png (their "
                    "distance to the source's feature path) in finished sweep run folders.")
    parser.add_argument("folders", nargs="+", type=Path, metavar="RUN_DIR",
                        help="a run folder of a sweep: <out>/runs/<curve>/seed<k>")
    parser.add_argument("--cache", type=Path, default=RunConfig.cache, metavar="DIR",
                        help="the sweep's skill cache, for the source's demonstrations "
                             "(default %(default)s; without them the GIF has the target's two "
                             "rows and there is no tracking.png)")
    ns = parser.parse_args(argv)
    failed = 0
    for folder in ns.folders:
        try:
            written = render_run(folder, ns.cache, say=lambda msg: print(msg, file=sys.stderr))
            print(f"wrote {', '.join(map(str, written))}", flush=True)
            failed += not written
        except (OSError, ValueError, KeyError, TypeError, ImportError) as e:  # a bad folder
            print(f"{folder}: {e}", file=sys.stderr, flush=True)
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
