"""Positions of named sites and their Jacobians with respect to the state ``x``, recorded step by
step into preallocated buffers and assembled once, vectorised, at the end (a rollout's ``T``
steps, or a single step for :meth:`Env.points`).

Per step there are only three copies (four for tendon3): all site positions, the subtree
centres of mass ``data.subtree_com`` and the dof motion axes ``data.cdof``, plus ``data.ten_J``.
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


class PointRecorder:
    """Buffers for ``T`` steps of ``P`` points of one model and data.

    The state layout is the env's: ``x = [s_pos(na), s_vel(na), q_obj(no), qdot_obj(no)]`` with
    dofs ordered robot first, then objects, one per joint."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, point_ids: np.ndarray,
                 agent: JointState | TendonState, T: int) -> None:
        self.model, self.data, self.agent, self.T = model, data, agent, T
        self._ids = np.asarray(point_ids, dtype=np.intp)
        self._roots = model.body_rootid[model.site_bodyid[self._ids]].astype(np.intp)
        self._chains = dof_chains(model, self._ids)
        self._sites = np.empty((T, *data.site_xpos.shape))  # all sites: one copy per step
        self._com = np.empty((T, *data.subtree_com.shape))
        self._cdof = np.empty((T, *data.cdof.shape))
        self._site_xpos, self._subtree_com, self._data_cdof = (data.site_xpos, data.subtree_com,
                                                               data.cdof)
        self._ten_J = np.empty((T, *data.ten_J.shape)) if isinstance(agent, TendonState) else None

    def record(self, t: int) -> None:
        """Store step ``t`` from the data (position and velocity stages must be current)."""
        self._sites[t] = self._site_xpos
        self._com[t] = self._subtree_com
        self._cdof[t] = self._data_cdof
        if self._ten_J is not None:
            self._ten_J[t] = self.data.ten_J

    def joint_jacobians(self, steps: int | None = None) -> np.ndarray:
        """``[steps, P, 3, nv]``: each point's ``mj_jacSite`` translational Jacobian at each of
        the first ``steps`` (default all) recorded steps."""
        n = self.T if steps is None else steps
        offset = self._sites[:n, self._ids] - self._com[:n, self._roots]  # [n, P, 3]
        cdof = self._cdof[:n, None]  # [n, 1, nv, 6]
        columns = cdof[..., 3:] + cross_last(cdof[..., :3], offset[:, :, None])  # [n, P, nv, 3]
        columns = np.where(self._chains[None, :, :, None], columns, 0.0)
        return np.swapaxes(columns, 2, 3)

    def assemble(self, dX: int, steps: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Fresh arrays of the first ``steps`` (default all) recorded steps: positions
        ``[steps, P, 3]`` and Jacobians w.r.t. ``x`` ``[steps, P, 3, dX]``."""
        n = self.T if steps is None else steps
        na, nv = self.agent.n, self.model.nv
        jacq = self.joint_jacobians(n)
        jac = np.zeros((*jacq.shape[:3], dX))
        jac[..., :na] = jacq[..., :na]
        jac[..., 2 * na : na + nv] = jacq[..., na:]
        if self._ten_J is not None:
            dl_dq = self.agent.robot_columns(self._ten_J[:n])  # [n, na, na]
            jac[..., :na] = jac[..., :na] @ np.linalg.inv(dl_dq)[:, None]
        return self._sites[:n, self._ids], jac
