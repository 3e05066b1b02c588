"""Adding robots and tasks: checked entries in :data:`ROBOTS`, :data:`TASKS` and :data:`PAIRS`.

A plugin (``--plugins``, :mod:`common.run.plugins`) or a script calls these before it makes an
environment; every process of a run must register the same entries (the launcher passes a
run's plugins to its services). docs/extending.md walks through an example.
"""

from __future__ import annotations

from collections.abc import Iterable

import assets
from common.envs.model import tool_file
from common.envs.robots import ROBOTS, RobotSpec
from common.envs.tasks import PAIRS, TASKS, TEST_CONDITIONS, TRAIN_CONDITIONS, TaskSpec
from common.names import check_new_name

ACTUATIONS = ("torque", "tendon")


def register_robot(spec: RobotSpec) -> None:
    """Add ``spec`` to :data:`ROBOTS` (it does no task yet: name it in :func:`register_task`
    or :func:`allow_pair`). Raises ValueError if the name is taken or the spec is inconsistent,
    FileNotFoundError if a fragment is missing."""
    check_new_name("robot", spec.name, ROBOTS)
    if spec.actuation not in ACTUATIONS:
        raise ValueError(f"robot {spec.name!r}: actuation must be one of {ACTUATIONS}, "
                         f"got {spec.actuation!r}")
    if not spec.joints or len(spec.home) != len(spec.joints):
        raise ValueError(f"robot {spec.name!r}: needs one home angle per joint, got "
                         f"{len(spec.home)} for {len(spec.joints)} joints")
    for fragment in spec.fragments:
        assets.path(fragment)
    ROBOTS[spec.name] = spec


def register_task(spec: TaskSpec, robots: Iterable[str]) -> None:
    """Add ``spec`` to :data:`TASKS`, done by each of ``robots``. Raises ValueError if the
    name is taken, a robot is unknown or the task has not one placement per condition,
    FileNotFoundError if its fragment (an asset name or an absolute path) is missing."""
    check_new_name("task", spec.name, TASKS)
    robots = tuple(robots)
    for robot in robots:
        if robot not in ROBOTS:
            raise ValueError(f"task {spec.name!r}: unknown robot {robot!r}; choose one of "
                             f"{sorted(ROBOTS)}")
    conditions = len(TRAIN_CONDITIONS) + len(TEST_CONDITIONS)
    if len(spec.placements) != conditions:
        raise ValueError(f"task {spec.name!r}: needs {conditions} placements (conditions "
                         f"{TRAIN_CONDITIONS} train, {TEST_CONDITIONS} held out), got "
                         f"{len(spec.placements)}")
    assets.path(spec.fragment)
    if (tool := tool_file(spec)) is not None:
        assets.path(tool)
    TASKS[spec.name] = spec
    for robot in robots:
        allow_pair(robot, spec.name)


def allow_pair(robot: str, task: str) -> None:
    """Let ``robot`` do ``task`` (both registered already); nothing if it may already."""
    if robot not in ROBOTS or task not in TASKS:
        raise ValueError(f"unknown robot {robot!r} or task {task!r}")
    if (robot, task) not in PAIRS:
        PAIRS.append((robot, task))
