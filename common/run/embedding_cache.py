"""Learned embeddings kept in the run's cache, as its skills are: a run whose embedding was
already fitted on the same data, by the same code, with the same settings, loads the fit instead
of training again (a rerun, or a study that changes only the target's options).

An entry is ``<cache>/embeddings/<key>.json`` (the pairing, the epoch logs, the fit's numbers
and what the key was made of) and ``<key>.npz`` (f and g, :func:`common.embedding.save_embedding`),
written in that order, each whole (a temporary file renamed), so an entry with its ``.npz`` is
complete. The key hashes everything the fit depends on (:func:`fit_key`); a fit is
deterministic for it, so a loaded fit equals the one training would give on this code and these
package versions. An unreadable entry is said in the log and replaced. Nothing is unpickled.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from common.embedding import FitResult, ProxyData, TrajKey
from common.embedding.pairing import Pairing
from common.embedding.store import load_embedding, save_embedding
from common.embedding.training import EpochLog
from common.files import UNREADABLE
from common.run.fingerprint import RUN_CODE, code_fingerprint
from common.run.plugins import plugins_digest

log = logging.getLogger(__name__)
FORMAT = 1
FOLDER = "embeddings"


def data_digest(data: ProxyData) -> str:
    """A hash of both robots' proxy trajectories, keys and values."""
    h = hashlib.sha256()
    for side, trajs in ((data.source_robot, data.source), (data.target_robot, data.target)):
        h.update(side.encode())
        for key in sorted(trajs, key=lambda k: (k.task, k.condition, k.sample)):
            h.update(f"{key.task}/{key.condition}/{key.sample}".encode())
            h.update(np.ascontiguousarray(trajs[key], dtype=np.float64).tobytes())
    return h.hexdigest()


def fit_key(parts: dict[str, object]) -> str:
    """The entry name of a fit described by ``parts`` (JSON-able: the method and its settings,
    the seed, the data's digest), with the run code's fingerprint and the package versions that
    change the numbers added."""
    import torch

    full = {**parts, "code": code_fingerprint(RUN_CODE), "numpy": np.__version__,
            "torch": torch.__version__, "format": FORMAT}
    return hashlib.sha256(json.dumps(full, sort_keys=True).encode()).hexdigest()[:24]


def cached_fit(cache: Path, parts: dict[str, object], plugins: tuple[str, ...],
               fit: Callable[[], FitResult]) -> tuple[FitResult, bool]:
    """The fit ``parts`` describe: loaded from ``cache`` if an entry holds it, else ``fit()``
    stored there; and whether it was loaded."""
    key = fit_key({**parts, "plugins": plugins_digest(plugins)})
    entry = Path(cache) / FOLDER / key
    loaded = _load(entry)
    if loaded is not None:
        return loaded, True
    result = fit()
    _store(entry, result, parts)
    return result, False


def _pair_key(key: tuple[TrajKey, TrajKey]) -> list[list[object]]:
    return [[k.task, k.condition, k.sample] for k in key]


def _store(entry: Path, result: FitResult, parts: dict[str, object]) -> None:
    """Write the entry (JSON first, the arrays last); a fit that cannot be written whole (an
    embedding without arrays, numbers that are no JSON) is simply not cached."""
    record = {"format": FORMAT, "parts": parts, "pairing_version": result.pairing.version,
              "pairs": [[_pair_key(k), v.tolist()] for k, v in result.pairing.pairs.items()],
              "logs": [[lg.epoch, lg.loss, dict(lg.terms), lg.held_out] for lg in result.logs],
              "info": result.info}
    try:
        text = json.dumps(record)
        entry.parent.mkdir(parents=True, exist_ok=True)
        _write_whole(entry.with_suffix(".json"), lambda p: p.write_text(text))
        _write_whole(entry.with_suffix(".npz"), lambda p: save_embedding(result.embedding, p))
    except (TypeError, ValueError, NotImplementedError, OSError) as exc:
        log.info("embedding fit not cached (%s: %s)", type(exc).__name__, exc)


def _write_whole(path: Path, write: Callable[[Path], object]) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}{path.suffix}")
    write(tmp)
    os.replace(tmp, path)


def _load(entry: Path) -> FitResult | None:
    """The entry's fit; None if there is none, or only an unreadable one (said)."""
    arrays, text = entry.with_suffix(".npz"), entry.with_suffix(".json")
    if not arrays.is_file():
        return None
    try:
        record = json.loads(text.read_text())
        if record.get("format") != FORMAT:
            raise ValueError(f"format {record.get('format')!r}, this code reads {FORMAT}")
        pairs = {tuple(TrajKey(str(t), int(c), int(s)) for t, c, s in key): np.asarray(v)
                 for key, v in record["pairs"]}
        logs = tuple(EpochLog(int(e), float(loss), {k: float(v) for k, v in terms.items()},
                              None if held is None else float(held))
                     for e, loss, terms, held in record["logs"])
        return FitResult(load_embedding(arrays), Pairing(pairs, int(record["pairing_version"])),
                         logs, dict(record["info"]))
    except UNREADABLE as exc:
        log.warning("embedding cache entry %s is unreadable (%s): fitting again", entry, exc)
        return None
