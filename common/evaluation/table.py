"""A folder's runs as one table: ``runs.jsonl``, one JSON object per run folder.

    python -m common.evaluation.table docs/results/my-study               # write its runs.jsonl
    python -m common.evaluation.table docs/results/my-study --remove-runs # ... and drop the folders
    python -m common.evaluation.table docs/results/pull --curves /tmp/pull-curves

A sweep writes each run into a folder of its own (``results.json``, ``curve.png``, and once the
run has finished ``config.json``; see :mod:`common.evaluation.execute`). A committed report keeps
those runs as one table instead: every ``results.json`` under the folder, merged with the
``config.json`` beside it and any other JSON file of the run folder, is one row of
``FOLDER/runs.jsonl``; nothing is lost but ``curve.png``, which ``--curves`` draws again from the
row. The readers of run folders (:mod:`common.evaluation.compare`,
:mod:`common.evaluation.variants`, ``--report-only``) read a table where the folders are gone.

A row (``TABLE_VERSION`` 1; docs/results/README.md shows one):

    table_version          1
    run                    the former run folder, relative to the table's folder
                           (``runs/ifs-time/seed0``)
    experiment, method, alignment, seed, success_rate, episodes_per_iteration, wall_s,
    command, extra         results.json's fields, as they were
    results_version        results.json's ``version``
    config                 config.json's ``config`` (options, code hash, versions), or null
                           where the run folder had no config.json
    machine                config.json's ``machine`` (CPU, cores, memory, OS), or null where
                           it had none (runs before 2026-12-20) or no config.json
    files                  every other JSON file of the run folder by name (e.g.
                           ``per_condition.json``), parsed; {} when none

config.json's ``command`` is results.json's in every run the product makes; a config.json whose
command differs keeps it as ``config_command``. Rows are read back only as JSON (never
unpickled) and checked by :func:`validate_row`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path, PurePosixPath
from typing import Any

from common.run.results import RESULTS_VERSION, RunResults, plot_curves

TABLE_VERSION = 1
TABLE_FILE = "runs.jsonl"
RESULTS_FILE, CONFIG_FILE, CURVE_FILE = "results.json", "config.json", "curve.png"

Row = dict[str, Any]

_RESULT_FIELDS = ("experiment", "method", "alignment", "seed", "success_rate",
                  "episodes_per_iteration", "wall_s", "command", "extra")
ROW_KEYS = ("table_version", "run", *_RESULT_FIELDS[:4], "success_rate",
            "episodes_per_iteration", "wall_s", "command", "results_version", "config",
            "machine", "extra", "files")
"""Every row's keys, in the order a row is written (``config_command`` may follow)."""
_OPTIONAL_KEYS = ("config_command",)
_CONFIG_KEYS = {"config", "command", "machine"}


# ----------------------------------------------------------------------------- collecting

def run_folders(folder: Path) -> list[Path]:
    """Every folder under ``folder`` (itself included) that holds a ``results.json``, sorted."""
    return sorted(p.parent for p in Path(folder).rglob(RESULTS_FILE) if p.is_file())


def row_from_folder(run_dir: Path, folder: Path) -> Row:
    """One run folder as a table row; ``run`` is its path relative to ``folder``.

    Raises ValueError when results.json is not a run's results (another version, missing
    fields) or config.json holds more than the product writes."""
    run_dir = Path(run_dir)
    results = _read_json(run_dir / RESULTS_FILE)
    if not isinstance(results, dict) or results.get("version") != RESULTS_VERSION:
        raise ValueError(f"{run_dir / RESULTS_FILE}: not a results.json of version "
                         f"{RESULTS_VERSION}")
    missing = [k for k in _RESULT_FIELDS if k not in results]
    unknown = sorted(set(results) - {*_RESULT_FIELDS, "version"})
    if missing or unknown:
        raise ValueError(f"{run_dir / RESULTS_FILE}: missing {missing}, unknown {unknown}")
    row: Row = {"table_version": TABLE_VERSION,
                "run": run_dir.relative_to(folder).as_posix() if run_dir != folder else ".",
                **{k: results[k] for k in _RESULT_FIELDS},
                "results_version": results["version"], "config": None, "machine": None}
    config_path = run_dir / CONFIG_FILE
    if config_path.is_file():
        record = _read_json(config_path)
        if not isinstance(record, dict) or "config" not in record \
                or set(record) - _CONFIG_KEYS:
            raise ValueError(f"{config_path}: expected the keys config, command and machine, "
                             f"got {sorted(record) if isinstance(record, dict) else record!r}")
        row["config"], row["machine"] = record["config"], record.get("machine")
        if record.get("command", results["command"]) != results["command"]:
            row["config_command"] = record["command"]
    row["files"] = {p.name: _read_json(p) for p in sorted(run_dir.glob("*.json"))
                    if p.name not in (RESULTS_FILE, CONFIG_FILE)}
    validate_row(row, where=str(run_dir))
    return _ordered(row)


def collect(folder: Path) -> list[Row]:
    """Every run under ``folder`` (each ``results.json``, paired with the ``config.json`` and
    the other JSON files of its folder) as table rows, sorted by ``run``."""
    folder = Path(folder)
    return [row_from_folder(d, folder) for d in run_folders(folder)]


def folder_files(row: Row) -> dict[str, Any]:
    """The JSON files of the run folder a row was collected from, by name: ``results.json``,
    ``config.json`` (where it had one) and the others of ``files`` (the inverse of
    :func:`row_from_folder`, but for ``curve.png``)."""
    out: dict[str, Any] = {RESULTS_FILE: {"version": row["results_version"],
                                          **{k: row[k] for k in _RESULT_FIELDS}}}
    if row["config"] is not None:
        record = {"config": row["config"], "command": row.get("config_command", row["command"])}
        if row["machine"] is not None:
            record["machine"] = row["machine"]
        out[CONFIG_FILE] = record
    out.update(row["files"])
    return out


def row_results(row: Row) -> RunResults:
    """The row's run as :class:`~common.run.results.RunResults` (what ``load_results`` gives)."""
    return RunResults(**{k: row[k] for k in _RESULT_FIELDS})


# ----------------------------------------------------------------------------- the file

def validate_row(row: Any, where: str = "row") -> None:
    """Raise ValueError, naming ``where`` and the key, unless ``row`` is a table row of
    ``TABLE_VERSION``: every key of ``ROW_KEYS`` (and no other but ``config_command``), of its
    type; success rates in [0, 1], one per iteration of the config's ``iterations``; ``run`` a
    relative path that does not leave the table's folder."""
    if not isinstance(row, dict):
        raise ValueError(f"{where}: a row must be a JSON object, got {type(row).__name__}")
    if row.get("table_version") != TABLE_VERSION:
        raise ValueError(f"{where}: table_version {row.get('table_version')!r}, expected "
                         f"{TABLE_VERSION}")
    missing = [k for k in ROW_KEYS if k not in row]
    unknown = sorted(set(row) - {*ROW_KEYS, *_OPTIONAL_KEYS})
    if missing or unknown:
        raise ValueError(f"{where}: missing keys {missing}" if missing
                         else f"{where}: unknown keys {unknown}")
    number = (int, float)
    types: dict[str, tuple[type, ...]] = {
        "run": (str,), "experiment": (str,), "method": (str,), "alignment": (str,),
        "seed": (int,), "success_rate": (list,), "episodes_per_iteration": (int,),
        "wall_s": number, "command": (str,), "results_version": (int,),
        "config": (dict, type(None)), "machine": (dict, type(None)), "extra": (dict,),
        "files": (dict,), "config_command": (str,)}
    for key, allowed in types.items():
        if key in row and (not isinstance(row[key], allowed) or isinstance(row[key], bool)):
            raise ValueError(f"{where}: {key} must be "
                             f"{' or '.join(t.__name__ for t in allowed)}, got {row[key]!r:.60}")
    run = PurePosixPath(row["run"])
    if run.is_absolute() or ".." in run.parts or "\\" in row["run"] or not row["run"]:
        raise ValueError(f"{where}: run {row['run']!r} must be a relative path inside the "
                         "table's folder")
    rates = row["success_rate"]
    if not all(isinstance(s, number) and not isinstance(s, bool) for s in rates) \
            or not all(0.0 <= s <= 1.0 and not math.isnan(s) for s in rates):
        raise ValueError(f"{where}: success_rate must be numbers in [0, 1], got {rates!r:.80}")
    iterations = (row["config"] or {}).get("iterations")
    if iterations is not None and len(rates) != iterations:
        raise ValueError(f"{where}: {len(rates)} success rates for a run of {iterations} "
                         "iterations")
    if row["config"] is None and row["machine"] is not None:
        raise ValueError(f"{where}: a machine without a config (config.json holds both)")


def write_table(folder: Path, rows: Iterable[Row]) -> Path:
    """Write ``rows`` (checked, sorted by ``run``; a run at most once) to
    ``folder/runs.jsonl``, one compact JSON object per line; returns its path."""
    rows = sorted(rows, key=lambda r: r.get("run", "") if isinstance(r, dict) else "")
    seen: set[str] = set()
    for k, row in enumerate(rows, 1):
        validate_row(row, where=f"row {k}")
        if row["run"] in seen:
            raise ValueError(f"row {k}: run {row['run']!r} twice")
        seen.add(row["run"])
    path = Path(folder) / TABLE_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "".join(json.dumps(_ordered(r), ensure_ascii=False, separators=(",", ":")) + "\n"
                   for r in rows)
    path.write_text(text, encoding="utf-8")
    return path


def read_table(path: Path) -> list[Row]:
    """The rows of a ``runs.jsonl``, each checked by :func:`validate_row` (ValueError naming
    the file and line of the first bad one, or a run given twice)."""
    path = Path(path)
    rows, seen = [], set()
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        where = f"{path}:{n}"
        try:
            row = json.loads(line)
        except json.JSONDecodeError as e:
            raise ValueError(f"{where}: not JSON ({e.msg})") from None
        validate_row(row, where)
        if row["run"] in seen:
            raise ValueError(f"{where}: run {row['run']!r} twice")
        seen.add(row["run"])
        rows.append(row)
    return rows


def find_table(folder: Path) -> Path | None:
    """The ``runs.jsonl`` that holds ``folder``'s runs: in ``folder`` or the nearest folder
    above it (a study's one table holds the runs of its sub-folders too); None if none does."""
    here = Path(folder).resolve()
    for candidate in (here, *here.parents):
        if (candidate / TABLE_FILE).is_file():
            return candidate / TABLE_FILE
    return None


def rows_under(folder: Path) -> list[Row] | None:
    """The table rows of the runs under ``folder``, each ``run`` made relative to ``folder``
    (``docs/results/amd-cpu/button`` gives ``amd-cpu/runs.jsonl``'s ``button/...`` rows as
    ``runs/...``; the row of ``folder`` itself, if it was a run folder, as ``.``); None when no
    table holds ``folder``."""
    table = find_table(folder)
    if table is None:
        return None
    prefix = Path(folder).resolve().relative_to(table.parent).as_posix()
    out = []
    for row in read_table(table):
        run = row["run"]
        if prefix == ".":
            out.append(row)
        elif run == prefix:
            out.append({**row, "run": "."})
        elif run.startswith(prefix + "/"):
            out.append({**row, "run": run[len(prefix) + 1:]})
    return out


def tabled_run(run_dir: Path) -> Row | None:
    """The table row of the run folder ``run_dir`` (gone since its runs were tabled), or None
    when no table holds it."""
    rows = rows_under(run_dir)
    return next((r for r in rows or () if r["run"] == "."), None)


def runs_matching(folder: Path, depth: int, first: str | None = None
                  ) -> list[tuple[PurePosixPath, RunResults]] | None:
    """``(run path, results)`` of the table rows under ``folder`` whose run path (relative to
    ``folder``) has ``depth`` parts, the last ``seed<k>`` and the first ``first`` if given: the
    table's stand-in for a glob such as ``runs/*/seed*/results.json`` (``depth=3,
    first="runs"``). None when no table holds ``folder``."""
    rows = rows_under(folder)
    if rows is None:
        return None
    out = []
    for row in rows:
        run = PurePosixPath(row["run"])
        if len(run.parts) == depth and run.name.startswith("seed") \
                and (first is None or run.parts[0] == first):
            out.append((run, row_results(row)))
    return out


# ----------------------------------------------------------------------------- commands

def write_curves(rows: Sequence[Row], out_dir: Path) -> list[Path]:
    """Each row's ``curve.png`` as the run drew it (``common.run.results.save_results``'s plot and
    title), at ``out_dir/<run>/curve.png``; returns the paths."""
    paths = []
    for row in rows:
        path = Path(out_dir) / row["run"] / CURVE_FILE
        plot_curves({row["method"]: row["success_rate"]}, path,
                    title=f"{row['experiment']}: {row['method']} ({row['alignment']}), "
                          f"seed {row['seed']}")
        paths.append(path)
    return paths


def remove_run_files(folder: Path, rows: Sequence[Row]) -> list[Path]:
    """Delete what the rows hold from their run folders under ``folder`` (the JSON files and
    ``curve.png``), then the folders left empty; anything else (``policies.npz``, a GIF) stays.
    Returns the files that stayed."""
    folder = Path(folder)
    kept = []
    for row in rows:
        run_dir = folder / row["run"]
        for name in (*folder_files(row), CURVE_FILE):
            (run_dir / name).unlink(missing_ok=True)
        kept += sorted(p for p in run_dir.iterdir() if p.is_file()) if run_dir.is_dir() else []
        d = run_dir
        while d != folder and d.is_dir() and not any(d.iterdir()):
            d.rmdir()
            d = d.parent
    return kept


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m common.evaluation.table",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Write FOLDER/runs.jsonl from the run folders under FOLDER (every "
                    "results.json with its config.json and other JSON files; rows of runs "
                    "already in the table but not on disk are kept, a run on disk replaces "
                    "its row), or with --curves draw each run's curve.png from the table.",
        epilog="examples:\n"
               "  python -m common.evaluation.table runs/my-sweep              # write the table\n"
               "  python -m common.evaluation.table docs/results/x --remove-runs\n"
               "  python -m common.evaluation.table docs/results/pull --curves /tmp/curves\n"
               "The row schema: docs/results/README.md and this module's docstring.")
    p.add_argument("folder", type=Path, metavar="FOLDER",
                   help="a report or study folder holding run folders (or its runs.jsonl)")
    p.add_argument("--remove-runs", action="store_true",
                   help="after writing the table, delete what it holds from the run folders "
                        "(results.json, config.json, the other JSON files, curve.png) and "
                        "the folders left empty; other files (policies.npz, ...) stay")
    p.add_argument("--curves", type=Path, metavar="OUT_DIR", default=None,
                   help="write nothing to FOLDER: draw every run's curve.png from the table "
                        "that holds FOLDER into OUT_DIR/<run>/curve.png")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    ns = parse_args(argv)
    try:
        if ns.curves is not None:
            rows = rows_under(ns.folder)
            if not rows:
                print(f"error: no table holds runs of {ns.folder}", file=sys.stderr)
                return 2
            paths = write_curves(rows, ns.curves)
            print(f"wrote {len(paths)} curves under {ns.curves}")
            return 0
        fresh = collect(ns.folder)
        table = Path(ns.folder) / TABLE_FILE
        old = read_table(table) if table.is_file() else []
        on_disk = {r["run"] for r in fresh}
        rows = [r for r in old if r["run"] not in on_disk] + fresh
        if not rows:
            print(f"error: no results.json under {ns.folder}", file=sys.stderr)
            return 2
        path = write_table(ns.folder, rows)
        print(f"wrote {path}: {len(rows)} runs ({len(fresh)} from run folders, "
              f"{len(rows) - len(fresh)} kept from the table)")
        if ns.remove_runs:
            kept = remove_run_files(ns.folder, fresh)
            print(f"removed {len(fresh)} run folders' tabled files"
                  + (f"; {len(kept)} other files stay, e.g. {kept[0]}" if kept else ""))
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def _read_json(path: Path) -> Any:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not JSON ({e.msg})") from None


def _ordered(row: Row) -> Row:
    keys = [*ROW_KEYS[:-2], *(k for k in _OPTIONAL_KEYS if k in row), *ROW_KEYS[-2:]]
    return {k: row[k] for k in keys if k in row}


if __name__ == "__main__":
    raise SystemExit(main())
