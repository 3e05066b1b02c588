"""The wire schema: every message that crosses Zenoh, and its msgpack codec.

This is the one module that knows how messages look on the wire, so that a client in any
language can join by reading it (and docs/services.md). Each message kind is a frozen dataclass;
a table of field specs per kind drives both `encode` and `decode`, which validate the same
rules on both sides: the sender learns of a bad message before it leaves, the receiver never
trusts what arrives. How one field is checked (dtypes, shapes, limits) is in
:mod:`common.bus.fields`.

Wire layout of every message (a msgpack map, strings as UTF-8, binaries as bin)::

    {"kind": "proxy_trajectory", "schema_version": SCHEMA_VERSION,
     "header": {"run_id": str, "role": str, "robot": str, "seq": int},
     <the kind's fields>...}

Numpy arrays travel as ``{"dtype": "float64", "shape": [T, d], "data": <little-endian bytes,
C order>}``. Each array field declares its dtypes (float32 or float64 for states, actions and
weights, int32 or int64 for index pairs, uint8 only for camera frames) and the decoder refuses
any other, as it refuses a shape whose byte count is not that of the data. Nothing is ever
pickled. Decoded arrays are read-only views of the received bytes (copy before changing them in
place).

Usage::

    raw = encode(ProxyTrajectory(header=Header("run1", "source-agent", "3link", 0), ...))
    msg = decode(raw, ProxyTrajectory)   # WireError (a ValueError) on anything malformed
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import msgpack
import numpy as np

from common.bus.fields import (  # noqa: F401  (WireError and the limits are part of the wire's API)
    FLOAT_DTYPES,
    INT_DTYPES,
    MAX_ARRAY_ELEMENTS,
    MAX_ITEMS,
    MAX_MESSAGE_BYTES,
    MAX_NAME_CHARS,
    MAX_NDIM,
    MAX_TEXT_CHARS,
    UINT8_DTYPES,
    Array,
    Bool,
    Dict,
    Float,
    Int,
    Scalar,
    Seq,
    Struct,
    Text,
    WireError,
    pack_fields,
    type_name,
    unpack_fields,
)

SCHEMA_VERSION = 3
"""2: TestTrajectory carries the demo's sample index and whether it succeeded.
3: ProxyTrajectory and TestTrajectory may carry the demo's camera frames (uint8 [T, H, W, 3])."""
_VERSION_KEY = "schema_version"
ROLES = ("source-agent", "embedding-learner", "target-agent", "router", "tool")

MAX_FRAME_SIDE = 256
"""Camera frames' height and width are each in [1, MAX_FRAME_SIDE] pixels."""
FRAME_CHANNELS = 3
"""Camera frames are RGB: the last dimension is exactly FRAME_CHANNELS."""
MAX_FRAME_BYTES = 1 << 26
"""At most 64 MiB of pixels (T * H * W * 3, one byte each) per message: 5461 frames of 64x64,
341 of 256x256 (the whole message, states included, is still bounded by MAX_MESSAGE_BYTES)."""


# ----------------------------------------------------------------------------- messages


@dataclass(frozen=True)
class Header:
    """Who sent a message and in which run.

    The schema version travels beside it on the wire (top-level "schema_version"), so a decoded
    message always has `header.schema_version == SCHEMA_VERSION`.
    """

    run_id: str
    role: str
    robot: str
    seq: int

    schema_version: ClassVar[int] = SCHEMA_VERSION


@dataclass(frozen=True, eq=False)
class ProxyTrajectory:
    """One sample of a proxy skill, agent-specific state s_r only (the embedding's input)."""

    header: Header
    task: str
    condition: int
    sample: int
    trajectory_id: str
    states: np.ndarray
    actions: np.ndarray | None = None
    frames: np.ndarray | None = None
    """The camera image at each state, uint8 [T, H, W, 3] (the image experiment), or None."""


@dataclass(frozen=True, eq=False)
class TestTrajectory:
    """The source's optimal trajectory on the test skill, the target's transfer reference."""

    __test__: ClassVar[bool] = False  # not a pytest test class

    header: Header
    task: str
    condition: int
    trajectory_id: str
    states: np.ndarray
    sample: int = 0
    """Index of the demo within its condition (the order the target averages them in)."""
    success: bool = True
    """Whether the demo met the test task's success test (the target prefers those)."""
    frames: np.ndarray | None = None
    """The camera image at each state, uint8 [T, H, W, 3] (the image experiment), or None."""


@dataclass(frozen=True, eq=False)
class EmbeddingWeights:
    """Versioned parameters of f (source) and g (target), normalisation arrays included."""

    header: Header
    source_robot: str
    target_robot: str
    method: str
    version: int
    f_params: dict[str, np.ndarray]
    g_params: dict[str, np.ndarray]
    meta: dict[str, str | int | float | bool]
    pairing_version: int


@dataclass(frozen=True)
class PairEntry:
    """Time-step correspondences between one source and one target trajectory: rows (i, j)."""

    source_trajectory_id: str
    target_trajectory_id: str
    index_pairs: np.ndarray = dataclasses.field(compare=False)


@dataclass(frozen=True, eq=False)
class Pairing:
    """A versioned set of trajectory pairings (e.g. from DTW on the current features)."""

    header: Header
    source_robot: str
    target_robot: str
    version: int
    pairs: tuple[PairEntry, ...]


@dataclass(frozen=True, eq=False)
class Progress:
    """One RL iteration's outcome on one robot, for live monitoring."""

    header: Header
    robot: str
    task: str
    method: str
    iteration: int
    success_rate: float
    mean_cost: float
    weights_version: int
    episodes: int


@dataclass(frozen=True, eq=False)
class Results:
    """The final summary of one run: success rate per iteration."""

    header: Header
    experiment: str
    method: str
    alignment: str
    seed: int
    success_rate: tuple[float, ...]
    episodes_per_iteration: int
    wall_s: float


@dataclass(frozen=True, eq=False)
class Ack:
    """Application-level acknowledgement of messages of one kind, by sequence number and/or
    trajectory id (Zenoh's BLOCK does not survive a publisher closing right after `put`)."""

    header: Header
    acked_kind: str
    seqs: tuple[int, ...] = ()
    trajectory_ids: tuple[str, ...] = ()


Message = ProxyTrajectory | TestTrajectory | EmbeddingWeights | Pairing | Progress | Results | Ack


# ----------------------------------------------------------------------------- the schema table

_SPECS: dict[type, dict[str, Any]] = {}  # filled below; nested structs refer to it
_NAME = Text()
_HEADER = Struct(Header, _SPECS)
_STATES = Array("float", ndim=2)
_FRAMES = Array("uint8", ndim=4, optional=True, max_elements=MAX_FRAME_BYTES,
                dims=(None, (1, MAX_FRAME_SIDE), (1, MAX_FRAME_SIDE),
                      (FRAME_CHANNELS, FRAME_CHANNELS)))

_SPECS.update({
    Header: {"run_id": _NAME, "role": Text(choices=ROLES), "robot": _NAME, "seq": Int()},
    PairEntry: {
        "source_trajectory_id": _NAME,
        "target_trajectory_id": _NAME,
        "index_pairs": Array("int", ndim=2, cols=2, min_rows=0, nonneg=True),
    },
    ProxyTrajectory: {
        "header": _HEADER,
        "task": _NAME,
        "condition": Int(),
        "sample": Int(),
        "trajectory_id": _NAME,
        "states": _STATES,
        "actions": Array("float", ndim=2, optional=True),
        "frames": _FRAMES,
    },
    TestTrajectory: {
        "header": _HEADER,
        "task": _NAME,
        "condition": Int(),
        "trajectory_id": _NAME,
        "states": _STATES,
        "sample": Int(),
        "success": Bool(),
        "frames": _FRAMES,
    },
    EmbeddingWeights: {
        "header": _HEADER,
        "source_robot": _NAME,
        "target_robot": _NAME,
        "method": _NAME,
        "version": Int(),
        "f_params": Dict(Array("float", ndim=None, min_rows=0)),
        "g_params": Dict(Array("float", ndim=None, min_rows=0)),
        "meta": Dict(Scalar()),
        "pairing_version": Int(lo=-1),
    },
    Pairing: {
        "header": _HEADER,
        "source_robot": _NAME,
        "target_robot": _NAME,
        "version": Int(),
        "pairs": Seq(Struct(PairEntry, _SPECS)),
    },
    Progress: {
        "header": _HEADER,
        "robot": _NAME,
        "task": _NAME,
        "method": _NAME,
        "iteration": Int(),
        "success_rate": Float(0.0, 1.0),
        "mean_cost": Float(),
        "weights_version": Int(lo=-1),
        "episodes": Int(),
    },
    Results: {
        "header": _HEADER,
        "experiment": _NAME,
        "method": _NAME,
        "alignment": _NAME,
        "seed": Int(),
        "success_rate": Seq(Float(0.0, 1.0)),
        "episodes_per_iteration": Int(),
        "wall_s": Float(lo=0.0),
    },
    Ack: {
        "header": _HEADER,
        "acked_kind": _NAME,
        "seqs": Seq(Int()),
        "trajectory_ids": Seq(_NAME),
    },
})

KINDS: dict[str, type] = {
    "proxy_trajectory": ProxyTrajectory,
    "test_trajectory": TestTrajectory,
    "embedding_weights": EmbeddingWeights,
    "pairing": Pairing,
    "progress": Progress,
    "results": Results,
    "ack": Ack,
}
_KIND_OF: dict[type, str] = {cls: name for name, cls in KINDS.items()}


def _check_frames(msg: ProxyTrajectory | TestTrajectory) -> None:
    """One frame per state: frames' T must be the states' T."""
    if msg.frames is not None and msg.frames.shape[0] != msg.states.shape[0]:
        raise WireError(
            f"frames has {msg.frames.shape[0]} frames, states {msg.states.shape[0]} rows")


def _check_proxy(msg: ProxyTrajectory) -> None:
    if msg.actions is not None and msg.actions.shape[0] != msg.states.shape[0]:
        raise WireError(f"actions has {msg.actions.shape[0]} rows, states {msg.states.shape[0]}")
    _check_frames(msg)


def _check_ack(msg: Ack) -> None:
    if msg.acked_kind not in KINDS:
        raise WireError(f"acked_kind {msg.acked_kind!r} is not one of {list(KINDS)}")


_CROSS_CHECKS: dict[type, Callable[[Any], None]] = {
    ProxyTrajectory: _check_proxy, TestTrajectory: _check_frames, Ack: _check_ack}


def kind_of(cls_or_msg: type | Message) -> str:
    """The wire name of a message class or instance (e.g. "proxy_trajectory")."""
    cls = cls_or_msg if isinstance(cls_or_msg, type) else type(cls_or_msg)
    try:
        return _KIND_OF[cls]
    except KeyError:
        raise WireError(f"{cls.__name__} is not a wire message") from None


def _cross_check(msg: Any) -> None:
    check = _CROSS_CHECKS.get(type(msg))
    try:
        if check is not None:
            check(msg)
    except WireError as exc:
        raise WireError(f"{kind_of(msg)}: {exc}") from None


# ----------------------------------------------------------------------------- public codec


def encode(msg: Message) -> bytes:
    """Validate `msg` by its kind's spec and serialise it to msgpack bytes."""
    kind = kind_of(msg)
    body = pack_fields(msg, type(msg), _SPECS, kind)
    _cross_check(msg)
    try:
        raw = msgpack.packb(
            {"kind": kind, _VERSION_KEY: SCHEMA_VERSION, **body}, use_bin_type=True
        )
    except (TypeError, ValueError, OverflowError) as exc:
        raise WireError(f"{kind}: cannot pack: {exc}") from exc
    if len(raw) > MAX_MESSAGE_BYTES:  # every receiver would refuse it: say so before it leaves
        raise WireError(f"{kind}: message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    return raw


def _unpack_raw(raw: bytes) -> Any:
    if not isinstance(raw, bytes | bytearray | memoryview):
        raise WireError(f"expected bytes, got {type_name(raw)}")
    if len(raw) > MAX_MESSAGE_BYTES:
        raise WireError(f"message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        return msgpack.unpackb(raw, raw=False, strict_map_key=True, use_list=True)
    except (ValueError, TypeError, msgpack.UnpackException) as exc:
        raise WireError(f"not a valid msgpack message ({type(exc).__name__}: {exc})") from exc


def _kind_from(obj: Any) -> type:
    """The message class named by a decoded map, after the version check."""
    if not isinstance(obj, dict):
        raise WireError(f"expected a msgpack map at top level, got {type_name(obj)}")
    if "kind" not in obj or _VERSION_KEY not in obj:
        raise WireError(f"message lacks 'kind' or {_VERSION_KEY!r}")
    version = obj[_VERSION_KEY]
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise WireError(
            f"schema version {version!r:.40} received, this build speaks version {SCHEMA_VERSION}"
        )
    kind = obj["kind"]
    if not isinstance(kind, str) or kind not in KINDS:
        raise WireError(f"unknown kind {kind!r:.60} (known: {list(KINDS)})")
    return KINDS[kind]


def decode(raw: bytes, expected_kind: type | None = None) -> Message:
    """Parse and fully validate one message; `expected_kind` rejects any other kind."""
    obj = _unpack_raw(raw)
    cls = _kind_from(obj)
    if expected_kind is not None and cls is not expected_kind:
        raise WireError(f"expected {kind_of(expected_kind)}, got {_KIND_OF[cls]}")
    body = {k: v for k, v in obj.items() if k not in ("kind", _VERSION_KEY)}
    msg = unpack_fields(body, cls, _SPECS, _KIND_OF[cls])
    _cross_check(msg)
    return msg


def _assert_specs_match_dataclasses() -> None:
    for cls, spec in _SPECS.items():
        names = [f.name for f in dataclasses.fields(cls)]
        assert names == list(spec), f"{cls.__name__}: spec {list(spec)} != fields {names}"


_assert_specs_match_dataclasses()
