"""Positions of named sites and their Jacobians with respect to the state ``x``, recorded step by
step into preallocated buffers and assembled once, vectorised, at the end (a rollout's ``T``
steps, or a single step for :meth:`Env.points`).

Per step there is only one copy: all site positions, the subtree centres of mass
``data.subtree_com`` and the dof motion axes ``data.cdof`` (plus ``data.ten_J`` for tendon3) lie
in one span of MjData's buffer, which :func:`data_window` views and checks once (one copy per
array and step where they do not).
:meth:`PointRecorder.assemble` then computes the joint-space Jacobians for all steps at once
with MuJoCo's own formula (``mj_jac``: column ``i`` of a point's Jacobian is
``cdof_i[3:] + cdof_i[:3] × (p − subtree_com[root])`` on the dof chain above the point's body,
zero elsewhere), the same operations in the same order, so the result equals
:func:`mujoco.mj_jacSite`'s bit for bit (``tests/envs/test_fast_rollout.py`` checks it), at a
fraction of the cost of one ``mj_jacSite`` call per point and step. It then moves the object
columns into place and maps the robot columns to the agent's coordinates (the tendon chain rule).
"""

from __future__ import annotations

import mujoco
import numpy as np

from common.envs.state import JointState, TendonState


def dof_chains(model: mujoco.MjModel, site_ids: np.ndarray) -> np.ndarray:
    """``[P, nv]`` booleans: the dofs that move each site (its body's dof ancestor chain,
    walked as ``mj_jac`` walks it)."""
    chains = np.zeros((len(site_ids), model.nv), dtype=bool)
    for p, sid in enumerate(site_ids):
        body = int(model.site_bodyid[sid])
        while body and not model.body_dofnum[body]:
            body = int(model.body_parentid[body])
        if not body:
            continue
        i = int(model.body_dofadr[body] + model.body_dofnum[body] - 1)
        while i >= 0:
            chains[p, i] = True
            i = int(model.dof_parentid[i])
    return chains


def cross_last(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` over the last axis (length 3), written out as ``mju_cross`` computes it."""
    a, b = np.broadcast_arrays(a, b)
    out = np.empty(a.shape)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


MAX_WINDOW = 1 << 14  # doubles: a wider span of MjData is copied field by field instead


def data_window(sources: dict[str, np.ndarray]) -> tuple[np.ndarray, dict[str, int]] | None:
    """One read-only float64 view of the MjData memory spanning every array of ``sources``
    (MuJoCo allocates them in one buffer), and each array's offset in it; ``None`` when they
    are not float64 arrays that such a view covers exactly, or span more than
    :data:`MAX_WINDOW` doubles. One copy of the view per step then records them all."""
    arrays = {k: v for k, v in sources.items() if v.size}
    if not arrays or any(v.dtype != np.float64 or not v.flags.c_contiguous
                         for v in arrays.values()):
        return None
    addr = {k: v.__array_interface__["data"][0] for k, v in arrays.items()}
    first = min(addr, key=addr.get)
    start, end = addr[first], max(addr[k] + v.nbytes for k, v in arrays.items())
    if (end - start) // 8 > MAX_WINDOW or any((a - start) % 8 for a in addr.values()):
        return None
    window = np.lib.stride_tricks.as_strided(arrays[first], shape=((end - start) // 8,),
                                             strides=(8,), writeable=False)
    offsets = {k: (a - start) // 8 for k, a in addr.items()}
    for k, v in arrays.items():  # the view holds each array, at its offset, value for value
        part = window[offsets[k] : offsets[k] + v.size]
        if part.__array_interface__["data"][0] != addr[k] or not np.array_equal(
                part, v.ravel(), equal_nan=True):
            return None
    return window, offsets


class PointRecorder:
    """Buffers for ``T`` steps of ``P`` points of one model and data.

    The state layout is the env's: ``x = [s_pos(na), s_vel(na), q_obj(no), qdot_obj(no)]`` with
    dofs ordered robot first, then objects, one per joint."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, point_ids: np.ndarray,
                 agent: JointState | TendonState, T: int, *, window: bool = True) -> None:
        """``window=False`` copies array by array even where one MjData span holds them."""
        self.model, self.data, self.agent, self.T = model, data, agent, T
        self._ids = np.asarray(point_ids, dtype=np.intp)
        self._roots = model.body_rootid[model.site_bodyid[self._ids]].astype(np.intp)
        self._pair_point, self._pair_dof = np.nonzero(dof_chains(model, self._ids))
        sources = {"sites": data.site_xpos, "com": data.subtree_com, "cdof": data.cdof}
        if isinstance(agent, TendonState):
            sources["ten_J"] = data.ten_J
        self._tendon = "ten_J" in sources
        window = data_window(sources) if window else None
        if window is not None:  # one copy per step of the MjData span holding them all
            self._window, offsets = window
            self._rows = np.empty((T, self._window.size))
            self._buffers = {k: self._rows[:, offsets[k] : offsets[k] + v.size]
                             .reshape(T, *v.shape) for k, v in sources.items()}
        else:  # one copy per array and step
            self._window = None
            self._buffers = {k: np.empty((T, *v.shape)) for k, v in sources.items()}
            self._pairs = tuple((self._buffers[k], v) for k, v in sources.items())

    def record(self, t: int) -> None:
        """Store step ``t`` from the data (position and velocity stages must be current)."""
        if self._window is not None:
            self._rows[t] = self._window
            return
        for buf, src in self._pairs:
            buf[t] = src

    def _chain_columns(self, n: int) -> np.ndarray:
        """``[n, pairs, 3]``: the Jacobian column of each (point, dof) pair on a dof chain
        (``_pair_point``, ``_pair_dof``) at each of the first ``n`` steps; the other
        columns are zero."""
        b, p, i = self._buffers, self._pair_point, self._pair_dof
        offset = b["sites"][:n, self._ids[p]] - b["com"][:n, self._roots[p]]
        cdof = b["cdof"][:n, i]  # [n, pairs, 6]
        return cdof[..., 3:] + cross_last(cdof[..., :3], offset)

    def joint_jacobians(self, steps: int | None = None) -> np.ndarray:
        """``[steps, P, 3, nv]``: each point's ``mj_jacSite`` translational Jacobian at each of
        the first ``steps`` (default all) recorded steps."""
        n = self.T if steps is None else steps
        jacq = np.zeros((n, len(self._ids), 3, self.model.nv))
        jacq[:, self._pair_point, :, self._pair_dof] = np.swapaxes(self._chain_columns(n), 0, 1)
        return jacq

    def assemble(self, dX: int, steps: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Fresh arrays of the first ``steps`` (default all) recorded steps: positions
        ``[steps, P, 3]`` and Jacobians w.r.t. ``x`` ``[steps, P, 3, dX]``. Robot dof ``i``
        goes to column ``i`` (then the tendon chain rule), object dof ``i`` to ``na + i``."""
        n = self.T if steps is None else steps
        na = self.agent.n
        cols = np.where(self._pair_dof < na, self._pair_dof, na + self._pair_dof)
        jac = np.zeros((n, len(self._ids), 3, dX))
        jac[:, self._pair_point, :, cols] = np.swapaxes(self._chain_columns(n), 0, 1)
        if self._tendon:
            dl_dq = self.agent.robot_columns(self._buffers["ten_J"][:n])  # [n, na, na]
            jac[..., :na] = jac[..., :na] @ np.linalg.inv(dl_dq)[:, None]
        return self._buffers["sites"][:n, self._ids], jac
