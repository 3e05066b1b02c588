"""``episodes.gif`` for finished sweep runs, which keep only their final policies.

    python -m common.evaluation.episodes runs/eval/pull/runs/ifs-time/seed3 [RUN_DIR ...]

A sweep's run folder (``python -m common.evaluation``) holds ``config.json`` (the run's
options) and ``policies.npz`` (the target's final policies) but no GIF, to keep hundreds of
runs small; this command renders one into each folder named, as ``run_local.py`` does after a
run (:func:`common.animation.save_episodes_gif`). Committed folders do not hold their
``policies.npz``: run the sweep's command (it reuses its finished runs) to have them again.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from common.animation import GIF_FILE, POLICIES_FILE, save_episodes_gif
from common.evaluation.execute import CONFIG_FILE, config_from_record
from common.experiment import RunConfig
from common.threads import limit_threads
from common.trajopt.io import load_policies


def render_run(folder: Path, cache: Path = RunConfig.cache) -> Path:
    """Write ``folder/episodes.gif`` from the run's ``config.json`` and ``policies.npz`` (the
    source's demonstrations from the skill cache ``cache``, if it holds them)."""
    folder = Path(folder)
    for name in (CONFIG_FILE, POLICIES_FILE):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"{folder} holds no {name}: not a finished sweep run folder")
    record = json.loads((folder / CONFIG_FILE).read_text())["config"]
    cfg = config_from_record(record, out=folder, cache=cache)
    return save_episodes_gif(cfg, load_policies(folder / POLICIES_FILE), folder / GIF_FILE)


def main(argv: list[str] | None = None) -> int:
    limit_threads()
    parser = argparse.ArgumentParser(
        prog="python -m common.evaluation.episodes",
        description="Render episodes.gif (the source's demonstration, the target's initial "
                    "and final policy on every test condition) into finished sweep run "
                    "folders.")
    parser.add_argument("folders", nargs="+", type=Path, metavar="RUN_DIR",
                        help="a run folder of a sweep: <out>/runs/<curve>/seed<k>")
    parser.add_argument("--cache", type=Path, default=RunConfig.cache, metavar="DIR",
                        help="the sweep's skill cache, for the source's demonstrations on the "
                             "top row (default %(default)s; without them the GIF has the "
                             "target's two rows)")
    ns = parser.parse_args(argv)
    failed = 0
    for folder in ns.folders:
        try:
            print(f"wrote {render_run(folder, ns.cache)}", flush=True)
        except (OSError, ValueError, KeyError, TypeError, ImportError) as e:  # a bad folder
            print(f"{folder}: {e}", file=sys.stderr, flush=True)
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
