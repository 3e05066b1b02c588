"""The tasks: their XML, the named points costs use, conditions, costs and success tests.

Every task XML has a body ``task_anchor`` holding the task's objects in a local frame whose x
axis points away from the robot. A condition places that anchor at ``(angle, radius)`` around
the robot's base (rotated by ``angle`` about z). Conditions 0-3 are the training placements
(proxy data, embedding), 4-7 held-out placements between and beside them (the test-task
experiments run there). Objects start at rest at their joints' zero in every condition.

Costs are sums of terms over the classes of :mod:`common.costs`: a *point term* pulls a named
point (a site that moves with the robot or an object) to a *marker* (a fixed site of the task,
located per condition), a *joint term* pulls an object's joint to a goal value, an *offset
term* holds the segment between two robot points parallel and equal to the one between two
markers (the peg along the slot's axis). A term may act
in a time window only (a via point the arm should pass first). Proxy tasks (reach, push, peg)
have a single cost, so their ``"sparse"`` cost is their ``"shaped"`` one; test tasks (button,
pull, blockpush) have a sparse cost that only sees the object: its joint, or (blockpush) the
block's distance to the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

PROXY_TASKS = ("reach", "push", "peg")
TEST_TASKS = ("button", "pull", "blockpush")
COST_KINDS = ("shaped", "sparse")

TRAIN_CONDITIONS = (0, 1, 2, 3)
TEST_CONDITIONS = (4, 5, 6, 7)


@dataclass(frozen=True)
class Placement:
    """Where a condition puts the task anchor: ``angle`` (degrees, 0 = straight ahead along
    +x, positive counter-clockwise) and ``radius`` (m) from the robot's base."""

    angle: float
    radius: float


@dataclass(frozen=True)
class PointTerm:
    """l1+l2 penalty on ``point − marker`` (both site names), over ``window`` (fractions of
    the episode, start inclusive, end exclusive).

    ``marker`` is a fixed site located per condition at x0, unless ``moving``: then it is a
    recorded point (in ``TaskSpec.points``) that moves with an object, and the residual is the
    offset between the two points (its Jacobian holds the object's columns too). ``final``
    multiplies the term at the episode's last step (GPS's final-step multiplier), if the window
    reaches it."""

    point: str
    marker: str
    weight: float = 1.0
    window: tuple[float, float] = (0.0, 1.0)
    moving: bool = False
    final: float = 1.0


@dataclass(frozen=True)
class JointTerm:
    """l1+l2 penalty on ``q_joint − goal`` for an object's joint (metres for slides) over
    ``window``; ``final`` multiplies it at the last step."""

    joint: str
    goal: float
    weight: float = 1.0
    final: float = 1.0
    window: tuple[float, float] = (0.0, 1.0)


@dataclass(frozen=True)
class OffsetTerm:
    """l1+l2 penalty on ``(point − base) − (marker − marker_base)`` over ``window``: the segment
    between two points that move with the robot should equal the segment between two markers,
    in direction and length (peg: the peg held along the slot's axis, so that it cannot enter
    tilted and wedge). ``final`` multiplies it at the last step."""

    point: str
    base: str
    marker: str
    marker_base: str
    weight: float = 1.0
    window: tuple[float, float] = (0.0, 1.0)
    final: float = 1.0


Term = PointTerm | JointTerm | OffsetTerm
"""One term of a task's cost."""


@dataclass(frozen=True)
class PointSuccess:
    """Success if ``‖point − marker‖ < tol`` at the episode's last state."""

    point: str
    marker: str
    tol: float


@dataclass(frozen=True)
class JointSuccess:
    """Success if ``|q_joint − goal| < tol`` at the episode's last state."""

    joint: str
    goal: float
    tol: float


@dataclass(frozen=True)
class TaskSpec:
    """One task.

    Attributes:
        name: the task's name in :data:`TASKS`.
        fragment: the asset XML holding the task's objects.
        tool: an asset XML attached at the robot's ``ee`` site (names prefixed ``<tool>_``),
            or ``None``.
        object_joints: the task's joints, whose positions and velocities form ``s_env``.
        points: names of the sites recorded as the trajectory's points.
        placements: one per condition (8).
        shaped: the terms of the shaped cost.
        sparse: the terms of the sparse cost (``None``: same as shaped).
        success: the success test.
    """

    name: str
    fragment: str
    tool: str | None
    object_joints: tuple[str, ...]
    points: tuple[str, ...]
    placements: tuple[Placement, ...]
    shaped: tuple[Term, ...]
    sparse: tuple[Term, ...] | None
    success: PointSuccess | JointSuccess

    @property
    def is_test(self) -> bool:
        return self.name in TEST_TASKS

    def terms(self, kind: str) -> tuple[Term, ...]:
        """The terms of the ``"shaped"`` or ``"sparse"`` cost."""
        if kind not in COST_KINDS:
            raise ValueError(f"unknown cost kind {kind!r}; choose one of {COST_KINDS}")
        if kind == "sparse" and self.sparse is not None:
            return self.sparse
        return self.shaped


def _placements(*pairs: tuple[float, float]) -> tuple[Placement, ...]:
    return tuple(Placement(a, r) for a, r in pairs)


BUTTON_GOAL = 0.05  # the marker is 5 cm behind the button's rest position
PULL_GOAL = -0.15  # the block's goal is 15 cm inward of its outer stop

PUSH_PLACEMENTS = _placements((-35, 0.44), (-10, 0.48), (15, 0.42), (40, 0.46),
                              (-22, 0.46), (2, 0.44), (28, 0.48), (-45, 0.42))
BLOCK_TO_GOAL = PointTerm("block", "goal", 2.0, final=10.0)
"""Push's block term, blockpush's whole sparse cost: the block's centre to the goal."""
PUSH_SHAPED: tuple[Term, ...] = (
    PointTerm("ee", "approach", 1.0, (0.0, 0.25)),
    PointTerm("ee", "push_from", 2.0, (0.25, 1.0), moving=True),
    BLOCK_TO_GOAL,
)
"""Push's cost, also blockpush's shaped one: behind the block, then follow it goalward."""

TASKS: dict[str, TaskSpec] = {
    "reach": TaskSpec(
        "reach", "reach.xml", None, (), ("ee",),
        _placements((-40, 0.50), (-10, 0.65), (20, 0.45), (45, 0.60),
                    (-25, 0.58), (5, 0.52), (35, 0.68), (-50, 0.62)),
        (PointTerm("ee", "target"),), None,
        PointSuccess("ee", "target", 0.05),
    ),
    "push": TaskSpec(
        "push", "push.xml", None, ("block_x", "block_y"), ("ee", "block", "push_from"),
        PUSH_PLACEMENTS, PUSH_SHAPED, None,
        PointSuccess("block", "goal", 0.05),
    ),
    "peg": TaskSpec(
        "peg", "peg.xml", "peg", (), ("ee", "peg_tip"),
        _placements((-35, 0.42), (-10, 0.48), (15, 0.40), (40, 0.45),
                    (-22, 0.46), (2, 0.42), (28, 0.48), (-45, 0.44)),
        (PointTerm("peg_tip", "pre_tip", 1.0, (0.0, 0.35)),
         PointTerm("ee", "pre_ee", 0.3, (0.0, 0.35)),
         PointTerm("peg_tip", "slot_bottom", 1.0, (0.35, 1.0)),
         PointTerm("ee", "slot_mouth", 1.0, (0.35, 1.0)),
         OffsetTerm("peg_tip", "ee", "slot_bottom", "slot_mouth", 2.0, (0.35, 1.0))), None,
        PointSuccess("peg_tip", "slot_bottom", 0.03),
    ),
    "button": TaskSpec(
        "button", "button.xml", None, ("button",), ("ee", "button", "hand", "press_hand"),
        _placements((-35, 0.40), (-10, 0.44), (15, 0.40), (40, 0.42),
                    (-22, 0.42), (2, 0.40), (28, 0.44), (-45, 0.40)),
        (PointTerm("ee", "mouth", 1.0, (0.0, 0.3)),
         PointTerm("hand", "mouth_hand", 0.3, (0.0, 0.3)),
         PointTerm("ee", "button", 1.0, (0.3, 1.0), moving=True),
         PointTerm("hand", "press_hand", 1.0, (0.3, 1.0), moving=True),
         JointTerm("button", BUTTON_GOAL, 20.0, final=10.0)),
        (JointTerm("button", BUTTON_GOAL, 20.0),),
        JointSuccess("button", BUTTON_GOAL, 0.015),
    ),
    "pull": TaskSpec(
        "pull", "pull.xml", None, ("block",), ("ee", "hook"),
        _placements((-30, 0.50), (-5, 0.55), (20, 0.50), (40, 0.52),
                    (-18, 0.52), (8, 0.50), (30, 0.55), (-40, 0.50)),
        (PointTerm("ee", "via", 1.0, (0.0, 0.4)), PointTerm("ee", "hook", 1.0, (0.4, 1.0)),
         JointTerm("block", PULL_GOAL, 10.0)),
        (JointTerm("block", PULL_GOAL, 10.0),),
        JointSuccess("block", PULL_GOAL, 0.03),
    ),
    # the image experiment's test task (paper §5.4): push's block, goal, placements and cost
    # as the shaped one; the sparse cost sees the block alone
    "blockpush": TaskSpec(
        "blockpush", "push.xml", None, ("block_x", "block_y"), ("ee", "block", "push_from"),
        PUSH_PLACEMENTS, PUSH_SHAPED, (BLOCK_TO_GOAL,),
        PointSuccess("block", "goal", 0.05),
    ),
}

PAIRS: list[tuple[str, str]] = [
    *((r, t) for r in ("arm3", "arm4") for t in ("reach", "push", "peg", "button")),
    ("arm3", "pull"), ("tendon3", "reach"), ("tendon3", "pull"),
    ("arm3", "blockpush"), ("arm4", "blockpush"),
]
"""The (robot, task) pairs that make an environment; one list, grown in place by
:mod:`common.envs.registry`."""
