"""Compose a robot × task MuJoCo model from the XML fragments in ``assets/``.

The model is ``scene.xml`` + the robot's fragments + the task's fragment, included in one
wrapper (absolute paths, so the working directory never matters); a task tool (the peg) is
attached at the robot's ``ee`` site with :meth:`mujoco.MjSpec.attach`. Each robot's geometry is
written once, in its own file, and each task's once, in its own.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, replace
from pathlib import Path

import mujoco
import numpy as np

import assets
from common.envs.robots import RobotSpec
from common.envs.tasks import Placement, TaskSpec

ANCHOR = "task_anchor"


def tool_file(task: TaskSpec) -> str | None:
    """The XML file of the tool ``task`` attaches to the hand, if it has one."""
    return None if task.tool is None else f"{task.tool}_tool.xml"


def included_files(robot: RobotSpec, task: TaskSpec) -> tuple[str, ...]:
    """The XML files included into the model of ``robot`` doing ``task`` (the tool is
    attached apart: :func:`tool_file`)."""
    return ("scene.xml", *robot.fragments, task.fragment)


def model_files(robot: RobotSpec, task: TaskSpec) -> tuple[str, ...]:
    """The XML files ``robot`` doing ``task`` is made of (asset names or absolute paths)."""
    tool = tool_file(task)
    return (*included_files(robot, task), *(() if tool is None else (tool,)))


def model_digest(robot: RobotSpec, task: TaskSpec) -> str:
    """A hash of everything that makes ``robot`` doing ``task``: both specs and the bytes of
    their XML files, wherever those live (a registered task's may be outside ``assets/`` and
    the code fingerprint), so that a skill cache never serves an edited robot or task. Files
    count by their names and bytes, not their folders: a checkout moved keeps its keys."""
    specs = [asdict(replace(robot, fragments=tuple(Path(f).name for f in robot.fragments))),
             asdict(replace(task, fragment=Path(task.fragment).name))]
    h = hashlib.sha256(json.dumps(specs, sort_keys=True, default=str).encode())
    for name in model_files(robot, task):
        h.update(assets.path(name).read_bytes())
    return h.hexdigest()[:16]


def build_spec(robot: RobotSpec, task: TaskSpec, timestep: float) -> mujoco.MjSpec:
    """The uncompiled model of ``robot`` doing ``task`` with the given physics timestep."""
    includes = "".join(f'<include file="{assets.path(f)}"/>'
                       for f in included_files(robot, task))
    wrapper = f'<mujoco model="{robot.name}_{task.name}">{includes}</mujoco>'
    spec = mujoco.MjSpec.from_string(wrapper)
    tool_xml = tool_file(task)
    if tool_xml is not None:
        tool = mujoco.MjSpec.from_file(str(assets.path(tool_xml)))
        spec.attach(tool, prefix=f"{task.tool}_", site=spec.site("ee"))
    spec.option.timestep = timestep
    return spec


def build_model(robot: RobotSpec, task: TaskSpec, timestep: float) -> mujoco.MjModel:
    """The compiled model of ``robot`` doing ``task``."""
    return build_spec(robot, task, timestep).compile()


def anchor_to_world(placement: Placement, local: np.ndarray) -> np.ndarray:
    """World position of the point ``local`` ``[3]`` of the task anchor's frame."""
    a = math.radians(placement.angle)
    c, s = math.cos(a), math.sin(a)
    x, y, z = local
    return np.array([placement.radius * c + c * x - s * y, placement.radius * s + s * x + c * y, z])


def anchor_pose(placement: Placement) -> tuple[np.ndarray, np.ndarray]:
    """The task anchor's world position ``[3]`` and quaternion ``[4]`` at ``placement``."""
    a = math.radians(placement.angle)
    return (anchor_to_world(placement, np.zeros(3)),
            np.array([math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]))


def place_task(model: mujoco.MjModel, placement: Placement) -> None:
    """Move the task anchor of ``model`` to ``placement`` (in place; kinematics not updated)."""
    body = model.body(ANCHOR)
    body.pos[:], body.quat[:] = anchor_pose(placement)


def joint_dofs(model: mujoco.MjModel, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel addresses of the named 1-dof joints (hinge or slide)."""
    qadr = np.array([model.joint(n).qposadr[0] for n in names], dtype=int)
    dadr = np.array([model.joint(n).dofadr[0] for n in names], dtype=int)
    return qadr, dadr
