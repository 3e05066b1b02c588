"""Reading back what the project wrote, without pickle, with one error for a bad file.

A file read back may be truncated (a killed writer, a full disk), garbage, of another format
or of another version of this code. Every reader goes through :func:`read_npz` or
:func:`read_json`, which raise :class:`UnreadableFileError` (a ValueError naming the path) for all
of those, so a caller recovers (relearns, starts over, skips) by catching one error, and
:data:`UNREADABLE` is what a caller that also checks the content catches.

    try:
        arrays = read_npz(path)
    except UNREADABLE as exc:
        log.warning("%s: relearning", exc)
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.lib.npyio import NpzFile

UNREADABLE = (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError, EOFError,
              zipfile.BadZipFile)
"""What reading a bad file raises: missing or unreadable (OSError), garbage or pickled data or
bad JSON (ValueError), truncated (EOFError, zipfile.BadZipFile), content of another shape
(KeyError, TypeError, AttributeError, IndexError)."""


class UnreadableFileError(ValueError):
    """A file that is missing, truncated, garbage or of another format; says its path."""


def read_npz(path: Path) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` at ``path``, read whole and without pickle;
    :class:`UnreadableFileError` if it cannot be (an object array included)."""
    try:
        f = np.load(path, allow_pickle=False)
        if not isinstance(f, NpzFile):
            raise ValueError("a single array, not an .npz archive")
        with f:
            return {k: f[k] for k in f.files}
    except UNREADABLE as exc:
        raise UnreadableFileError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from exc


def read_json(path: Path) -> Any:
    """The JSON value in ``path``; :class:`UnreadableFileError` if it is missing or not JSON."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except UNREADABLE as exc:
        raise UnreadableFileError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from exc
