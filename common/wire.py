"""The wire schema: every message that crosses Zenoh, and its msgpack codec.

This is the one module that knows how messages look on the wire, so that a client in any
language can join by reading it (and the README). Each message kind is a frozen dataclass;
a table of field specs per kind drives both `encode` and `decode`, which validate the same
rules on both sides: the sender learns of a bad message before it leaves, the receiver never
trusts what arrives.

Wire layout of every message (a msgpack map, strings as UTF-8, binaries as bin)::

    {"kind": "proxy_trajectory", "schema_version": SCHEMA_VERSION,
     "header": {"run_id": str, "role": str, "robot": str, "seq": int},
     <the kind's fields>...}

Numpy arrays travel as ``{"dtype": "float64", "shape": [T, d], "data": <little-endian bytes,
C order>}`` with dtype one of float32, float64, int32, int64. Nothing is ever pickled.
Decoded arrays are read-only views of the received bytes (copy before changing them in place).

Usage::

    raw = encode(ProxyTrajectory(header=Header("run1", "source-agent", "3link", 0), ...))
    msg = decode(raw, ProxyTrajectory)   # WireError (a ValueError) on anything malformed
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import msgpack
import numpy as np

SCHEMA_VERSION = 2
"""2: TestTrajectory carries the demo's sample index and whether it succeeded."""
_VERSION_KEY = "schema_version"
ROLES = ("source-agent", "embedding-learner", "target-agent", "router", "tool")

FLOAT_DTYPES = ("float32", "float64")
INT_DTYPES = ("int32", "int64")
MAX_MESSAGE_BYTES = 256 * 1024 * 1024
MAX_ARRAY_ELEMENTS = 1 << 24
MAX_NDIM = 4
MAX_ITEMS = 100_000
MAX_NAME_CHARS = 256
MAX_TEXT_CHARS = 4096
_INT64_MAX = (1 << 63) - 1


class WireError(ValueError):
    """A message could not be encoded or decoded; the text says where and why."""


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


# ----------------------------------------------------------------------------- field codecs


def _fail(where: str, why: str) -> WireError:
    return WireError(f"{where}: {why}")


def _within(value: int | float, lo: int | float, hi: int | float, where: str) -> int | float:
    """``value`` if it lies in [lo, hi], else a WireError."""
    if not lo <= value <= hi:
        raise _fail(where, f"{value} outside [{lo}, {hi}]")
    return value


def _type_name(value: Any) -> str:
    return type(value).__name__


@dataclass(frozen=True)
class _Text:
    """A str of bounded length, optionally from a fixed set."""

    max_chars: int = MAX_NAME_CHARS
    choices: tuple[str, ...] | None = None
    nonempty: bool = True

    def pack(self, value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise _fail(where, f"expected str, got {_type_name(value)}")
        if len(value) > self.max_chars or (self.nonempty and not value):
            raise _fail(where, f"length {len(value)} outside [1, {self.max_chars}]")
        if self.choices is not None and value not in self.choices:
            raise _fail(where, f"{value!r} is not one of {list(self.choices)}")
        return value

    unpack = pack


@dataclass(frozen=True)
class _Int:
    """An int in [lo, hi] (bools are not ints here)."""

    lo: int = 0
    hi: int = _INT64_MAX

    def pack(self, value: Any, where: str) -> int:
        if isinstance(value, np.integer):
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise _fail(where, f"expected int, got {_type_name(value)}")
        return _within(value, self.lo, self.hi, where)

    unpack = pack


@dataclass(frozen=True)
class _Bool:
    """A bool (no ints standing in for it)."""

    def pack(self, value: Any, where: str) -> bool:
        if isinstance(value, np.bool_):
            value = bool(value)
        if not isinstance(value, bool):
            raise _fail(where, f"expected bool, got {_type_name(value)}")
        return value

    unpack = pack


@dataclass(frozen=True)
class _Float:
    """A finite float in [lo, hi]; ints are accepted and widened."""

    lo: float = -math.inf
    hi: float = math.inf

    def pack(self, value: Any, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
            raise _fail(where, f"expected float, got {_type_name(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise _fail(where, f"{value} is not finite")
        return _within(value, self.lo, self.hi, where)

    unpack = pack


@dataclass(frozen=True)
class _Scalar:
    """A small metadata value: str, int, float (finite) or bool."""

    def pack(self, value: Any, where: str) -> str | int | float | bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str):
            return _Text(MAX_TEXT_CHARS, nonempty=False).pack(value, where)
        if isinstance(value, int | np.integer):
            return _Int(-_INT64_MAX - 1).pack(value, where)
        if not isinstance(value, float | np.floating):
            raise _fail(where, f"expected str, int, float or bool, got {_type_name(value)}")
        return _Float().pack(value, where)

    unpack = pack


@dataclass(frozen=True)
class _Array:
    """A numpy array: `kind` "float" or "int", `ndim` (None: 0..MAX_NDIM), `cols` fixes the
    last dimension, `min_rows` bounds the first, `nonneg` forbids negative entries."""

    kind: str = "float"
    ndim: int | None = 2
    cols: int | None = None
    min_rows: int = 1
    nonneg: bool = False
    optional: bool = False

    def _dtypes(self) -> tuple[str, ...]:
        return FLOAT_DTYPES if self.kind == "float" else INT_DTYPES

    def pack(self, value: Any, where: str) -> dict[str, Any] | None:
        if value is None and self.optional:
            return None
        if not isinstance(value, np.ndarray):
            raise _fail(where, f"expected numpy array, got {_type_name(value)}")
        if value.dtype.name not in self._dtypes():
            raise _fail(where, f"dtype {value.dtype.name} not in {list(self._dtypes())}")
        self._check(value, where)
        little = value.astype(value.dtype.newbyteorder("<"), copy=False)
        return {"dtype": value.dtype.name, "shape": list(value.shape), "data": little.tobytes()}

    def unpack(self, value: Any, where: str) -> np.ndarray | None:
        if value is None and self.optional:
            return None
        fields = _expect_map(value, ("dtype", "shape", "data"), where)
        dtype = _Text(choices=self._dtypes()).unpack(fields["dtype"], f"{where}.dtype")
        shape = _unpack_shape(fields["shape"], f"{where}.shape")
        data = fields["data"]
        if not isinstance(data, bytes):
            raise _fail(f"{where}.data", f"expected bin, got {_type_name(data)}")
        itemsize = np.dtype(dtype).itemsize
        if len(data) != math.prod(shape) * itemsize:
            raise _fail(where, f"{len(data)} data bytes do not match shape {shape} of {dtype}")
        array = np.frombuffer(data, dtype=np.dtype(dtype).newbyteorder("<")).reshape(shape)
        array = array.astype(np.dtype(dtype), copy=False)
        self._check(array, where)
        return array

    def _check(self, array: np.ndarray, where: str) -> None:
        if array.ndim > MAX_NDIM or (self.ndim is not None and array.ndim != self.ndim):
            raise _fail(where, f"expected {self.ndim or f'<= {MAX_NDIM}'}-D, got {array.shape}")
        if array.size > MAX_ARRAY_ELEMENTS:
            raise _fail(where, f"{array.size} elements exceed {MAX_ARRAY_ELEMENTS}")
        if self.ndim and array.shape[0] < self.min_rows:
            raise _fail(where, f"shape {array.shape} has fewer than {self.min_rows} rows")
        if self.cols is not None and array.shape[-1] != self.cols:
            raise _fail(where, f"shape {array.shape} must end in {self.cols}")
        if self.kind == "float" and not np.isfinite(array).all():
            raise _fail(where, "contains NaN or inf")
        if self.nonneg and array.size and array.min() < 0:
            raise _fail(where, "contains negative entries")


def _unpack_shape(value: Any, where: str) -> list[int]:
    """A shape list, checked for rank and element count before anything is allocated."""
    if not isinstance(value, list) or len(value) > MAX_NDIM:
        raise _fail(where, f"expected a list of at most {MAX_NDIM} ints, got {value!r:.80}")
    shape = [_Int(0, MAX_ARRAY_ELEMENTS).unpack(n, where) for n in value]
    if math.prod(shape) > MAX_ARRAY_ELEMENTS:
        raise _fail(where, f"shape {shape} exceeds {MAX_ARRAY_ELEMENTS} elements")
    return shape


@dataclass(frozen=True)
class _Seq:
    """A list of items of one codec, bounded in length; a tuple in Python."""

    item: Any
    max_items: int = MAX_ITEMS

    def _each(self, value: Any, where: str, op: str) -> list[Any]:
        if not isinstance(value, list | tuple):
            raise _fail(where, f"expected a list, got {_type_name(value)}")
        if len(value) > self.max_items:
            raise _fail(where, f"{len(value)} items exceed {self.max_items}")
        return [getattr(self.item, op)(v, f"{where}[{i}]") for i, v in enumerate(value)]

    def pack(self, value: Any, where: str) -> list[Any]:
        return self._each(value, where, "pack")

    def unpack(self, value: Any, where: str) -> tuple[Any, ...]:
        return tuple(self._each(value, where, "unpack"))


@dataclass(frozen=True)
class _Dict:
    """A map from names (str) to values of one codec, bounded in size."""

    value: Any
    max_items: int = 1000

    def _each(self, value: Any, where: str, op: str) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise _fail(where, f"expected a map, got {_type_name(value)}")
        if len(value) > self.max_items:
            raise _fail(where, f"{len(value)} entries exceed {self.max_items}")
        out = {}
        for name, item in value.items():
            _Text().pack(name, f"{where} key")
            out[name] = getattr(self.value, op)(item, f"{where}[{name!r}]")
        return out

    def pack(self, value: Any, where: str) -> dict[str, Any]:
        return self._each(value, where, "pack")

    def unpack(self, value: Any, where: str) -> dict[str, Any]:
        return self._each(value, where, "unpack")


@dataclass(frozen=True)
class _Struct:
    """A nested dataclass (Header, PairEntry) encoded as a map by its own field spec."""

    cls: type

    def pack(self, value: Any, where: str) -> dict[str, Any]:
        return _pack_fields(value, self.cls, where)

    def unpack(self, value: Any, where: str) -> Any:
        return _unpack_fields(value, self.cls, where)


# ----------------------------------------------------------------------------- the schema table

_NAME = _Text()
_HEADER = _Struct(Header)
_STATES = _Array("float", ndim=2)

_SPECS: dict[type, dict[str, Any]] = {
    Header: {"run_id": _NAME, "role": _Text(choices=ROLES), "robot": _NAME, "seq": _Int()},
    PairEntry: {
        "source_trajectory_id": _NAME,
        "target_trajectory_id": _NAME,
        "index_pairs": _Array("int", ndim=2, cols=2, min_rows=0, nonneg=True),
    },
    ProxyTrajectory: {
        "header": _HEADER,
        "task": _NAME,
        "condition": _Int(),
        "sample": _Int(),
        "trajectory_id": _NAME,
        "states": _STATES,
        "actions": _Array("float", ndim=2, optional=True),
    },
    TestTrajectory: {
        "header": _HEADER,
        "task": _NAME,
        "condition": _Int(),
        "trajectory_id": _NAME,
        "states": _STATES,
        "sample": _Int(),
        "success": _Bool(),
    },
    EmbeddingWeights: {
        "header": _HEADER,
        "source_robot": _NAME,
        "target_robot": _NAME,
        "method": _NAME,
        "version": _Int(),
        "f_params": _Dict(_Array("float", ndim=None, min_rows=0)),
        "g_params": _Dict(_Array("float", ndim=None, min_rows=0)),
        "meta": _Dict(_Scalar()),
        "pairing_version": _Int(lo=-1),
    },
    Pairing: {
        "header": _HEADER,
        "source_robot": _NAME,
        "target_robot": _NAME,
        "version": _Int(),
        "pairs": _Seq(_Struct(PairEntry)),
    },
    Progress: {
        "header": _HEADER,
        "robot": _NAME,
        "task": _NAME,
        "method": _NAME,
        "iteration": _Int(),
        "success_rate": _Float(0.0, 1.0),
        "mean_cost": _Float(),
        "weights_version": _Int(lo=-1),
        "episodes": _Int(),
    },
    Results: {
        "header": _HEADER,
        "experiment": _NAME,
        "method": _NAME,
        "alignment": _NAME,
        "seed": _Int(),
        "success_rate": _Seq(_Float(0.0, 1.0)),
        "episodes_per_iteration": _Int(),
        "wall_s": _Float(lo=0.0),
    },
    Ack: {
        "header": _HEADER,
        "acked_kind": _NAME,
        "seqs": _Seq(_Int()),
        "trajectory_ids": _Seq(_NAME),
    },
}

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


def _check_proxy(msg: ProxyTrajectory) -> None:
    if msg.actions is not None and msg.actions.shape[0] != msg.states.shape[0]:
        raise WireError(f"actions has {msg.actions.shape[0]} rows, states {msg.states.shape[0]}")


def _check_ack(msg: Ack) -> None:
    if msg.acked_kind not in KINDS:
        raise WireError(f"acked_kind {msg.acked_kind!r} is not one of {list(KINDS)}")


_CROSS_CHECKS: dict[type, Callable[[Any], None]] = {ProxyTrajectory: _check_proxy, Ack: _check_ack}


def kind_of(cls_or_msg: type | Message) -> str:
    """The wire name of a message class or instance (e.g. "proxy_trajectory")."""
    cls = cls_or_msg if isinstance(cls_or_msg, type) else type(cls_or_msg)
    try:
        return _KIND_OF[cls]
    except KeyError:
        raise WireError(f"{cls.__name__} is not a wire message") from None


# ----------------------------------------------------------------------------- generic struct codec


def _expect_map(value: Any, names: tuple[str, ...] | Any, where: str) -> dict[str, Any]:
    """`value` as a map with exactly the keys `names`."""
    if not isinstance(value, dict):
        raise _fail(where, f"expected a map, got {_type_name(value)}")
    missing = [n for n in names if n not in value]
    extra = [k for k in value if k not in names]
    if missing or extra:
        raise _fail(where, f"missing fields {missing}, unknown fields {extra!r:.200}")
    return value


def _pack_fields(obj: Any, cls: type, where: str) -> dict[str, Any]:
    if type(obj) is not cls:
        raise _fail(where, f"expected {cls.__name__}, got {_type_name(obj)}")
    spec = _SPECS[cls]
    return {name: codec.pack(getattr(obj, name), f"{where}.{name}") for name, codec in spec.items()}


def _unpack_fields(value: Any, cls: type, where: str) -> Any:
    spec = _SPECS[cls]
    fields = _expect_map(value, tuple(spec), where)
    values = {name: codec.unpack(fields[name], f"{where}.{name}") for name, codec in spec.items()}
    return cls(**values)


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
    body = _pack_fields(msg, type(msg), kind)
    _cross_check(msg)
    try:
        return msgpack.packb(
            {"kind": kind, _VERSION_KEY: SCHEMA_VERSION, **body}, use_bin_type=True
        )
    except (TypeError, ValueError, OverflowError) as exc:
        raise WireError(f"{kind}: cannot pack: {exc}") from exc


def _unpack_raw(raw: bytes) -> Any:
    if not isinstance(raw, bytes | bytearray | memoryview):
        raise WireError(f"expected bytes, got {_type_name(raw)}")
    if len(raw) > MAX_MESSAGE_BYTES:
        raise WireError(f"message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        return msgpack.unpackb(raw, raw=False, strict_map_key=True, use_list=True)
    except (ValueError, TypeError, msgpack.UnpackException) as exc:
        raise WireError(f"not a valid msgpack message ({type(exc).__name__}: {exc})") from exc


def _kind_from(obj: Any) -> type:
    """The message class named by a decoded map, after the version check."""
    if not isinstance(obj, dict):
        raise WireError(f"expected a msgpack map at top level, got {_type_name(obj)}")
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
    msg = _unpack_fields(body, cls, _KIND_OF[cls])
    _cross_check(msg)
    return msg


def _assert_specs_match_dataclasses() -> None:
    for cls, spec in _SPECS.items():
        names = [f.name for f in dataclasses.fields(cls)]
        assert names == list(spec), f"{cls.__name__}: spec {list(spec)} != fields {names}"


_assert_specs_match_dataclasses()
