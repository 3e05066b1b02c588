"""Resumable execution of a sweep: each run in its own folder, reused when finished.

A run folder holds what :func:`common.run.inproc.run_inproc` writes (``results.json``,
``curve.png``), the run's configuration (``config.json``, written only once the run has
finished, so an interrupted run is never mistaken for a finished one), the target's final
policies (``policies.npz``, for the report's image strips), the learned f and g
(``embedding.npz``) and ``error.txt`` if it failed.
``config.json`` also names the machine (CPU, cores, memory, OS) beside the configuration, not in
it: a run is reused on any machine, but only the same kind of CPU repeats it bit for bit.
"""

from __future__ import annotations

import json
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from common.embedding.store import EMBEDDING_FILE
from common.evaluation import environment
from common.evaluation.plan import PlannedRun
from common.evaluation.table import row_results, tabled_run
from common.run.experiment import RunConfig
from common.run.fingerprint import RUN_CODE, code_fingerprint
from common.run.inproc import run_inproc
from common.run.plugins import load_plugins, plugins_digest
from common.run.results import RunResults, load_results
from common.run.versions import RESULT_PACKAGES, package_versions
from common.run.views.animation import GIF_FILE, POLICIES_FILE, final_outputs_hook
from common.run.views.files import TRACKING_FILE

Say = Callable[[str], None]
CONFIG_FILE, RESULTS_FILE, ERROR_FILE = "config.json", "results.json", "error.txt"


@dataclass(frozen=True)
class Outcome:
    """What became of one planned run: ``ran``, ``reused``, ``failed`` or ``missing``."""

    run: PlannedRun
    status: str
    results: RunResults | None = None


def config_record(cfg: RunConfig) -> dict:
    """The options that change a run's result (not where it writes or caches), a hash of the
    models and code the run depends on, and the versions of the packages that change its
    numbers (a run made under another MuJoCo is not the same run), as JSON data."""
    record = asdict(cfg)
    record.pop("out"), record.pop("cache")
    record["proxies"] = list(cfg.proxy_tasks)
    record["embedding_members"] = cfg.members
    record["velocity_weight"] = cfg.velocities
    record["cca_dim"] = cfg.canonical_directions
    if cfg.keep_solved_from is None:  # an option that is off keeps the record it had before it
        record.pop("keep_solved_from")
    if cfg.embedding_holdout == 0:  # likewise
        record.pop("embedding_holdout")
    record.pop("init_policy"), record.pop("init_gain"), record.pop("dynamics_prior")
    if cfg.target_init != "pd":  # likewise: only a decoded start is said, with its gain
        record["init_policy"], record["init_gain"] = cfg.target_init, cfg.tracking_gain
    if cfg.target_prior != "fresh":  # and only a pre-filled prior
        record["dynamics_prior"] = cfg.target_prior
    plugins = record.pop("plugins")
    if plugins:  # a run without plugins keeps the record it had before they existed
        record["plugins"] = list(plugins)
        record["plugins_code"] = plugins_digest(plugins)
    record["code"] = code_fingerprint(RUN_CODE)
    record["versions"] = package_versions(RESULT_PACKAGES)
    return record


def config_from_record(record: dict, out: Path, cache: Path = RunConfig.cache) -> RunConfig:
    """The run :func:`config_record` describes, writing into ``out`` (the inverse: its record
    is ``record`` again under the same code and versions). Plugins it names are loaded."""
    names = {f.name for f in fields(RunConfig)}
    kwargs = {k: v for k, v in record.items() if k in names}
    for name in ("proxies", "plugins"):
        if name in kwargs:
            kwargs[name] = tuple(kwargs[name])
    load_plugins(kwargs.get("plugins", ()))
    return RunConfig(**kwargs, out=Path(out), cache=Path(cache))


def finished_results(cfg: RunConfig) -> RunResults | None:
    """The run's results if its folder holds a finished run of the very same configuration (or,
    where the folder is gone, the row of a table that holds it: :mod:`common.evaluation.table`;
    so ``--report-only`` reports a committed table's runs)."""
    folder = Path(cfg.out)
    try:
        recorded = json.loads((folder / CONFIG_FILE).read_text())["config"]
        results = load_results(folder / RESULTS_FILE)
    except (OSError, ValueError, KeyError, TypeError):
        row = None if folder.exists() else tabled_run(folder)  # a committed report's runs.jsonl
        if row is None:
            return None
        recorded, results = row["config"], row_results(row)
    if recorded != config_record(cfg) or len(results.success_rate) != cfg.iterations:
        return None
    return results


def run_one(run: PlannedRun, command: str, say: Say) -> Outcome:
    """Run one planned run from scratch in its folder (clearing a stale or partial one)."""
    folder = Path(run.cfg.out)
    folder.mkdir(parents=True, exist_ok=True)
    for name in (CONFIG_FILE, RESULTS_FILE, POLICIES_FILE, EMBEDDING_FILE, GIF_FILE,
                 TRACKING_FILE, ERROR_FILE):   # an older run's, views made of it included
        (folder / name).unlink(missing_ok=True)
    try:
        results = run_inproc(run.cfg, say=lambda msg: say(f"[{run.name} seed {run.seed}] {msg}"),
                             command=command, on_iteration=final_outputs_hook(run.cfg, gif=False))
    except Exception:  # a failed run must not stop the sweep; the report lists it
        (folder / ERROR_FILE).write_text(traceback.format_exc())
        say(f"[{run.name} seed {run.seed}] FAILED, see {folder / ERROR_FILE}")
        return Outcome(run, "failed")
    record = {"config": config_record(run.cfg), "command": command,
              "machine": environment.machine()}
    (folder / CONFIG_FILE).write_text(json.dumps(record, indent=2) + "\n")
    return Outcome(run, "ran", results)


def run_sweep(runs: tuple[PlannedRun, ...], command: str, say: Say = print,
              execute: bool = True) -> list[Outcome]:
    """Every planned run, reusing finished ones; with ``execute=False`` only collect them
    (``missing``, or ``failed`` where the run's folder holds its error)."""
    outcomes = []
    for k, run in enumerate(runs, 1):
        results = finished_results(run.cfg)
        if results is not None:
            outcomes.append(Outcome(run, "reused", results))
        elif not execute:   # a run that failed when it was made (its error.txt) is failed
            failed = (Path(run.cfg.out) / ERROR_FILE).is_file()
            outcomes.append(Outcome(run, "failed" if failed else "missing"))
        else:
            say(f"run {k}/{len(runs)}: {run.name} seed {run.seed} -> {run.cfg.out}")
            outcomes.append(run_one(run, command, say))
    return outcomes
