"""What a command line must know of the embedding methods before torch loads: their names, the
registry that adds a plugin's method, and the check of the input's velocity weight.

:mod:`common.embedding.factory` fits the methods named here; this module imports no torch, so
``--method`` and friends are checked (and ``--help`` answers) at once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from common.names import check_new_name

METHODS = ("ifs", "random", "cca", "kcca-linear", "kcca-quad", "kcca-rbf", "uma", "direct",
           "none")
"""The built-in methods (the paper's and its baselines); `method_names` adds registered ones."""
CANONICAL_METHODS = ("cca", "kcca-linear", "kcca-quad", "kcca-rbf")
"""The built-in methods whose embedding is canonical directions, and so read the number to
keep (`CCAConfig.feature_dim`); `canonical_method_names` adds those registered so."""

REGISTERED: dict[str, Callable[..., Any]] = {}
"""The fits of the methods registered by plugins (the built-in ones are the factory's)."""
_READS_CCA_DIM: list[str] = list(CANONICAL_METHODS)


def register_method(name: str, fit: Callable[..., Any], *, reads_cca_dim: bool = False) -> None:
    """Make `fit` the method `name` for every command (a plugin's way to a new embedding
    method: docs/extending.md; `fit` as :data:`common.embedding.factory.Fit`). Its embedding
    must be made of the maps of `common.embedding.maps`, so that it travels over the wire as
    plain arrays. With `reads_cca_dim`, the fit reads `config.cca.feature_dim` (a run's
    `--cca-dim`), which then counts for its runs as for CCA's (else a run of it ignores the
    option). Raises ValueError if the name is taken or not of letters, digits, `_` and `-`."""
    check_new_name("method", name, (*method_names(), "shaped"), also="_-")
    REGISTERED[name] = fit
    if reads_cca_dim:
        _READS_CCA_DIM.append(name)


def method_names() -> tuple[str, ...]:
    """Every method `fit_embedding` knows: the built-in ones, then those registered."""
    return (*METHODS, *REGISTERED)


def canonical_method_names() -> tuple[str, ...]:
    """The methods that read the number of canonical directions to keep (`cca`, `kcca-*`,
    and those registered with `reads_cca_dim`)."""
    known = method_names()
    return tuple(m for m in _READS_CCA_DIM if m in known)


def check_velocity_weight(value: float) -> None:
    """The velocities' weight W scales their spread down, so 0 < W ≤ 1 (1: plain)."""
    if not 0.0 < value <= 1.0:
        raise ValueError(f"velocity_weight must be in (0, 1], got {value}")
