"""An embedding as flat named arrays and plain metadata: what the weights message carries
(``services.messages``) and what a run keeps on disk (``embedding.npz``), so f and g of every run
can be loaded again without pickle.

    save_embedding(emb, out / "embedding.npz")
    emb = load_embedding(out / "embedding.npz")      # emb.f(s_S), emb.g(s_T)
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from common.embedding.embedding import Embedding, embedding_from_params
from common.files import UnreadableFileError, read_npz

F_PARTS = ("norm_S", "map_S")
"""f's parameters: the source's normaliser and map."""
G_PARTS = ("norm_T", "map_T")
"""g's parameters: the target's normaliser and map."""
FILE_FORMAT = 1
EMBEDDING_FILE = "embedding.npz"
"""A run folder's f and g (every method that learns an embedding; :func:`load_embedding`)."""
_META = "__meta__"
_FORMAT = "__format__"


def flat_params(params: Mapping[str, Mapping[str, np.ndarray]], parts: tuple[str, ...]
                ) -> dict[str, np.ndarray]:
    """The arrays of ``parts`` of ``to_params()``, named ``<part>.<array>``, as float64."""
    return {f"{part}.{name}": np.asarray(value, dtype=np.float64)
            for part in parts for name, value in params[part].items()}


def nested_params(flat: Mapping[str, np.ndarray]) -> dict[str, dict[str, np.ndarray]]:
    """The inverse of :func:`flat_params` (writable copies of the arrays)."""
    out: dict[str, dict[str, np.ndarray]] = {}
    for full, value in flat.items():
        part, sep, name = full.partition(".")
        if not sep:
            raise ValueError(f"parameter {full!r} is not named <part>.<name>")
        out.setdefault(part, {})[name] = np.array(value)
    return out


def embedding_from_flat(flat: Mapping[str, np.ndarray], meta: Mapping[str, object],
                        what: str) -> Embedding:
    """The embedding that flat arrays of every part and its metadata describe; ValueError
    naming ``what`` (e.g. ``weights v3``) if parts are missing or it cannot be rebuilt."""
    params = nested_params(flat)
    missing = sorted(set(F_PARTS + G_PARTS) - set(params))
    if missing:
        raise ValueError(f"{what} lack the parts {missing}")
    try:
        return embedding_from_params(params, dict(meta))
    except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as exc:
        raise ValueError(f"{what} do not rebuild: {exc!r}") from exc


def save_embedding(emb: Embedding, path: Path) -> Path:
    """Write f and g (``to_params()`` and ``meta``) as an npz of float arrays plus its metadata
    as JSON text; returns the path."""
    flat = flat_params(emb.to_params(), F_PARTS + G_PARTS)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **flat, **{_META: np.array(json.dumps(dict(emb.meta))),
                              _FORMAT: np.array(FILE_FORMAT)})
    return path


def load_embedding(path: Path) -> Embedding:
    """The embedding :func:`save_embedding` wrote (read without pickle); ValueError
    (``common.files.UnreadableFileError``) if the file is missing, truncated, not one, or of
    another format."""
    try:
        arrays = read_npz(path)
    except UnreadableFileError as exc:
        raise UnreadableFileError(f"{path}: not an embedding file ({exc.__cause__})") from exc
    if _META not in arrays or _FORMAT not in arrays:
        raise UnreadableFileError(f"{path}: not an embedding file (no {_META} or {_FORMAT})")
    try:
        version, meta = int(arrays.pop(_FORMAT)), json.loads(str(arrays.pop(_META)))
    except (TypeError, ValueError) as exc:
        raise UnreadableFileError(f"{path}: not an embedding file ({exc})") from exc
    if version != FILE_FORMAT:
        raise UnreadableFileError(f"{path}: embedding file format {version}, this code reads "
                                  f"{FILE_FORMAT}")
    if not isinstance(meta, dict):
        raise UnreadableFileError(f"{path}: not an embedding file (its metadata is no mapping)")
    try:
        return embedding_from_flat(arrays, meta, str(path))
    except ValueError as exc:
        raise UnreadableFileError(str(exc)) from exc
