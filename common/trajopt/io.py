"""Saving and loading of policies and optimiser checkpoints as ``.npz`` (no pickle, versioned).

A checkpoint holds what a restart needs to continue exactly where it stopped: every condition's
policy, ``η`` and step multiplier, the last iteration's policy, dynamics and cost model (for the
step adaptation), the policy that solved it in the last iteration (``keep_solved_from``), the
iteration index, and optionally the dynamics prior's sample buffer and mixture. Files are read
with ``np.load(allow_pickle=False)`` (``common.files.read_npz``); a file that is missing,
truncated, garbage, of another kind or version, or lacks an array raises
``common.files.UnreadableFileError`` (a ValueError) naming its path.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.files import UNREADABLE, UnreadableFileError, read_npz
from common.trajopt.algorithm import ILQG, ConditionState, ILQGConfig, PreviousUpdate
from common.trajopt.dynamics import LinearDynamics
from common.trajopt.gmm import GMM
from common.trajopt.lqr import QuadraticCost
from common.trajopt.policy import LinearGaussianPolicy
from common.trajopt.sampling import Env

FORMAT_VERSION = 1
_POLICY = ("K", "k", "pol_covar", "chol_pol_covar", "inv_pol_covar")
_DYN = ("F", "f", "dyn_covar", "x0mu", "x0sigma")
_COST = ("Cm", "cv", "cc")
_GMM = ("mu", "sigma", "logmass", "N")


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: ``states`` per condition, the next ``iteration``, and the prior's
    buffer and mixture when saved (else ``None``)."""

    iteration: int
    conditions: tuple[int, ...]
    states: dict[int, ConditionState]
    prior_X: np.ndarray | None = None
    prior_U: np.ndarray | None = None
    prior_conditions: np.ndarray | None = None
    gmm: GMM | None = None


def _put(out: dict, prefix: str, obj: object, names: tuple[str, ...]) -> None:
    for n in names:
        out[f"{prefix}.{n}"] = np.asarray(getattr(obj, n))


def _get(data: Mapping[str, np.ndarray], prefix: str, names: tuple[str, ...]) -> list[np.ndarray]:
    return [data[f"{prefix}.{n}"] for n in names]


def _header(kind: str) -> dict[str, np.ndarray]:
    return {"format_version": np.array(FORMAT_VERSION), "kind": np.array(kind)}


def _open(path: Path, kind: str) -> dict[str, np.ndarray]:
    data = read_npz(path)
    version = int(data["format_version"]) if "format_version" in data else None
    if version != FORMAT_VERSION:
        raise UnreadableFileError(f"{path}: trajopt file format version {version}, this code "
                                  f"reads version {FORMAT_VERSION}")
    if str(data.get("kind")) != kind:
        raise UnreadableFileError(f"{path}: holds {str(data.get('kind'))!r}, expected {kind!r}")
    return data


def _read(path: Path, kind: str, build: Callable[[dict[str, np.ndarray]], object]) -> object:
    """``build`` of the arrays of ``path``; an array missing or of the wrong shape is
    :class:`UnreadableFileError` too."""
    data = _open(Path(path), kind)
    try:
        return build(data)
    except UNREADABLE as exc:
        raise UnreadableFileError(f"{path}: not a whole {kind} file ({type(exc).__name__}: "
                                  f"{exc})") from exc


def save_policies(path: Path, policies: Mapping[int, LinearGaussianPolicy]) -> None:
    """Write one policy per condition."""
    out = _header("policies")
    out["conditions"] = np.array(sorted(policies), dtype=int)
    for m, pol in policies.items():
        _put(out, f"c{m}", pol, _POLICY)
    np.savez(path, **out)


def load_policies(path: Path) -> dict[int, LinearGaussianPolicy]:
    """Read what :func:`save_policies` wrote."""
    return _read(path, "policies", lambda data: {
        int(m): LinearGaussianPolicy(*_get(data, f"c{m}", _POLICY)) for m in data["conditions"]})


def save_checkpoint(path: Path, opt: ILQG, include_prior: bool = True) -> None:
    """Write everything :func:`resume` needs to continue ``opt``."""
    out = _header("ilqg-checkpoint")
    out["iteration"] = np.array(opt.iteration)
    out["conditions"] = np.array(opt.conditions, dtype=int)
    for m, s in opt.states.items():
        _put(out, f"c{m}", s.policy, _POLICY)
        out[f"c{m}.eta"], out[f"c{m}.step_mult"] = np.array(s.eta), np.array(s.step_mult)
        if s.previous is not None:
            _put(out, f"c{m}.prev", s.previous.policy, _POLICY)
            _put(out, f"c{m}.prev", s.previous.dynamics, _DYN)
            _put(out, f"c{m}.prev", s.previous.cost, _COST)
        if s.solved is not None:
            _put(out, f"c{m}.solved", s.solved, _POLICY)
    prior = opt.prior
    if include_prior and prior is not None and prior.X is not None:
        out["prior.X"], out["prior.U"] = prior.X, prior.U
        out["prior.conditions"] = prior.conditions
        if prior.gmm is not None:
            _put(out, "prior.gmm", prior.gmm, _GMM)
    np.savez(path, **out)


def _state(data: Mapping[str, np.ndarray], m: int) -> ConditionState:
    prev = None
    if f"c{m}.prev.K" in data:
        prev = PreviousUpdate(LinearGaussianPolicy(*_get(data, f"c{m}.prev", _POLICY)),
                              LinearDynamics(*_get(data, f"c{m}.prev", _DYN)),
                              QuadraticCost(*_get(data, f"c{m}.prev", _COST)))
    solved = (LinearGaussianPolicy(*_get(data, f"c{m}.solved", _POLICY))
              if f"c{m}.solved.K" in data else None)
    return ConditionState(LinearGaussianPolicy(*_get(data, f"c{m}", _POLICY)),
                          float(data[f"c{m}.eta"]), float(data[f"c{m}.step_mult"]), prev, solved)


def load_checkpoint(path: Path) -> Checkpoint:
    """Read what :func:`save_checkpoint` wrote."""
    return _read(path, "ilqg-checkpoint", _checkpoint)


def _checkpoint(data: Mapping[str, np.ndarray]) -> Checkpoint:
    conditions = tuple(int(m) for m in data["conditions"])
    gmm = None
    if "prior.gmm.mu" in data:
        mu, sigma, logmass, N = _get(data, "prior.gmm", _GMM)
        gmm = GMM(mu, sigma, logmass, int(N))
    return Checkpoint(int(data["iteration"]), conditions, {m: _state(data, m) for m in conditions},
                      data.get("prior.X"), data.get("prior.U"), data.get("prior.conditions"), gmm)


def resume(env: Env, config: ILQGConfig, path: Path) -> ILQG:
    """An :class:`ILQG` that continues from a checkpoint (a fresh prior if none was saved)."""
    ck = load_checkpoint(path)
    opt = ILQG(env, ck.conditions, config, ck.states, ck.iteration)
    if opt.prior is not None and ck.prior_X is not None:
        opt.prior.restore(ck.prior_X, ck.prior_U, ck.prior_conditions, ck.gmm)
    return opt
