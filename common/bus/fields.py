"""Field codecs of the wire schema: how one field of a message is packed for msgpack and
checked on the way back (type, range, dtype, shape, finiteness, size limits).

:mod:`common.bus.wire` declares each message's fields with these; a field codec knows nothing
of the messages, only of its one field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

FLOAT_DTYPES = ("float32", "float64")
INT_DTYPES = ("int32", "int64")
UINT8_DTYPES = ("uint8",)
ARRAY_DTYPES: Mapping[str, tuple[str, ...]] = {
    "float": FLOAT_DTYPES, "int": INT_DTYPES, "uint8": UINT8_DTYPES}
"""The dtypes an array field of each kind may travel as: its `kind` declares them, the wire
names the one sent, and the decoder refuses any other (no casting on either side)."""
MAX_MESSAGE_BYTES = 256 * 1024 * 1024
MAX_ARRAY_ELEMENTS = 1 << 24
MAX_NDIM = 4
MAX_ITEMS = 100_000
MAX_NAME_CHARS = 256
MAX_TEXT_CHARS = 4096
_INT64_MAX = (1 << 63) - 1


class WireError(ValueError):
    """A message could not be encoded or decoded; the text says where and why."""

Specs = Mapping[type, Mapping[str, Any]]
"""The schema table: each message (or nested struct) class's fields and their codecs."""


def fail(where: str, why: str) -> WireError:
    return WireError(f"{where}: {why}")


def within(value: int | float, lo: int | float, hi: int | float, where: str) -> int | float:
    """``value`` if it lies in [lo, hi], else a WireError."""
    if not lo <= value <= hi:
        raise fail(where, f"{value} outside [{lo}, {hi}]")
    return value


def type_name(value: Any) -> str:
    return type(value).__name__


@dataclass(frozen=True)
class Text:
    """A str of bounded length, optionally from a fixed set."""

    max_chars: int = MAX_NAME_CHARS
    choices: tuple[str, ...] | None = None
    nonempty: bool = True

    def pack(self, value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise fail(where, f"expected str, got {type_name(value)}")
        if len(value) > self.max_chars or (self.nonempty and not value):
            raise fail(where, f"length {len(value)} outside [1, {self.max_chars}]")
        if self.choices is not None and value not in self.choices:
            raise fail(where, f"{value!r} is not one of {list(self.choices)}")
        return value

    unpack = pack


@dataclass(frozen=True)
class Int:
    """An int in [lo, hi] (bools are not ints here)."""

    lo: int = 0
    hi: int = _INT64_MAX

    def pack(self, value: Any, where: str) -> int:
        if isinstance(value, np.integer):
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise fail(where, f"expected int, got {type_name(value)}")
        return within(value, self.lo, self.hi, where)

    unpack = pack


@dataclass(frozen=True)
class Bool:
    """A bool (no ints standing in for it)."""

    def pack(self, value: Any, where: str) -> bool:
        if isinstance(value, np.bool_):
            value = bool(value)
        if not isinstance(value, bool):
            raise fail(where, f"expected bool, got {type_name(value)}")
        return value

    unpack = pack


@dataclass(frozen=True)
class Float:
    """A finite float in [lo, hi]; ints are accepted and widened."""

    lo: float = -math.inf
    hi: float = math.inf

    def pack(self, value: Any, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
            raise fail(where, f"expected float, got {type_name(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise fail(where, f"{value} is not finite")
        return within(value, self.lo, self.hi, where)

    unpack = pack


@dataclass(frozen=True)
class Scalar:
    """A small metadata value: str, int, float (finite) or bool."""

    def pack(self, value: Any, where: str) -> str | int | float | bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str):
            return Text(MAX_TEXT_CHARS, nonempty=False).pack(value, where)
        if isinstance(value, int | np.integer):
            return Int(-_INT64_MAX - 1).pack(value, where)
        if not isinstance(value, float | np.floating):
            raise fail(where, f"expected str, int, float or bool, got {type_name(value)}")
        return Float().pack(value, where)

    unpack = pack


@dataclass(frozen=True)
class Array:
    """A numpy array: `kind` one of ARRAY_DTYPES' keys ("float", "int", "uint8"), `ndim`
    (None: 0..MAX_NDIM), `cols` fixes the last dimension, `min_rows` bounds the first, `dims`
    bounds each dimension to an inclusive [lo, hi] (None: that one is free), `nonneg` forbids
    negative entries, `max_elements` caps the element count (a field of small items, such as
    image bytes, may allow more than the default)."""

    kind: str = "float"
    ndim: int | None = 2
    cols: int | None = None
    min_rows: int = 1
    nonneg: bool = False
    optional: bool = False
    dims: tuple[tuple[int, int] | None, ...] | None = None
    max_elements: int = MAX_ARRAY_ELEMENTS

    def __post_init__(self) -> None:
        """Refuse a spec that could not be checked (a mistake in the schema, not on the wire)."""
        if self.kind not in ARRAY_DTYPES:
            raise ValueError(f"array kind {self.kind!r} is not one of {list(ARRAY_DTYPES)}")
        if self.dims is not None and len(self.dims) != self.ndim:
            raise ValueError(f"dims {self.dims} do not give one bound per dimension of {self.ndim}")

    def _dtypes(self) -> tuple[str, ...]:
        return ARRAY_DTYPES[self.kind]

    def pack(self, value: Any, where: str) -> dict[str, Any] | None:
        if value is None and self.optional:
            return None
        if not isinstance(value, np.ndarray):
            raise fail(where, f"expected numpy array, got {type_name(value)}")
        if value.dtype.name not in self._dtypes():
            raise fail(where, f"dtype {value.dtype.name} not in {list(self._dtypes())}")
        self._check(value, where)
        little = value.astype(value.dtype.newbyteorder("<"), copy=False)
        return {"dtype": value.dtype.name, "shape": list(value.shape), "data": little.tobytes()}

    def unpack(self, value: Any, where: str) -> np.ndarray | None:
        if value is None and self.optional:
            return None
        fields = expect_map(value, ("dtype", "shape", "data"), where)
        dtype = Text(choices=self._dtypes()).unpack(fields["dtype"], f"{where}.dtype")
        shape = _unpack_shape(fields["shape"], f"{where}.shape", self.max_elements)
        data = fields["data"]
        if not isinstance(data, bytes):
            raise fail(f"{where}.data", f"expected bin, got {type_name(data)}")
        itemsize = np.dtype(dtype).itemsize
        if len(data) != math.prod(shape) * itemsize:
            raise fail(where, f"{len(data)} data bytes do not match shape {shape} of {dtype}")
        array = np.frombuffer(data, dtype=np.dtype(dtype).newbyteorder("<")).reshape(shape)
        array = array.astype(np.dtype(dtype), copy=False)
        self._check(array, where)
        return array

    def _check(self, array: np.ndarray, where: str) -> None:
        if array.ndim > MAX_NDIM or (self.ndim is not None and array.ndim != self.ndim):
            raise fail(where, f"expected {self.ndim or f'<= {MAX_NDIM}'}-D, got {array.shape}")
        if array.size > self.max_elements:
            raise fail(where, f"{array.size} elements exceed {self.max_elements}")
        if self.ndim and array.shape[0] < self.min_rows:
            raise fail(where, f"shape {array.shape} has fewer than {self.min_rows} rows")
        if self.cols is not None and array.shape[-1] != self.cols:
            raise fail(where, f"shape {array.shape} must end in {self.cols}")
        for axis, bound in enumerate(self.dims or ()):
            if bound is not None and not bound[0] <= array.shape[axis] <= bound[1]:
                raise fail(where, f"shape {array.shape}: dimension {axis} outside "
                                  f"[{bound[0]}, {bound[1]}]")
        if self.kind == "float" and not np.isfinite(array).all():
            raise fail(where, "contains NaN or inf")
        if self.nonneg and array.size and array.min() < 0:
            raise fail(where, "contains negative entries")


def _unpack_shape(value: Any, where: str, max_elements: int = MAX_ARRAY_ELEMENTS) -> list[int]:
    """A shape list, checked for rank and element count before anything is allocated."""
    if not isinstance(value, list) or len(value) > MAX_NDIM:
        raise fail(where, f"expected a list of at most {MAX_NDIM} ints, got {value!r:.80}")
    shape = [Int(0, max_elements).unpack(n, where) for n in value]
    if math.prod(shape) > max_elements:
        raise fail(where, f"shape {shape} exceeds {max_elements} elements")
    return shape


@dataclass(frozen=True)
class Seq:
    """A list of items of one codec, bounded in length; a tuple in Python."""

    item: Any
    max_items: int = MAX_ITEMS

    def _each(self, value: Any, where: str, op: str) -> list[Any]:
        if not isinstance(value, list | tuple):
            raise fail(where, f"expected a list, got {type_name(value)}")
        if len(value) > self.max_items:
            raise fail(where, f"{len(value)} items exceed {self.max_items}")
        return [getattr(self.item, op)(v, f"{where}[{i}]") for i, v in enumerate(value)]

    def pack(self, value: Any, where: str) -> list[Any]:
        return self._each(value, where, "pack")

    def unpack(self, value: Any, where: str) -> tuple[Any, ...]:
        return tuple(self._each(value, where, "unpack"))


@dataclass(frozen=True)
class Dict:
    """A map from names (str) to values of one codec, bounded in size."""

    value: Any
    max_items: int = 1000

    def _each(self, value: Any, where: str, op: str) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise fail(where, f"expected a map, got {type_name(value)}")
        if len(value) > self.max_items:
            raise fail(where, f"{len(value)} entries exceed {self.max_items}")
        out = {}
        for name, item in value.items():
            Text().pack(name, f"{where} key")
            out[name] = getattr(self.value, op)(item, f"{where}[{name!r}]")
        return out

    def pack(self, value: Any, where: str) -> dict[str, Any]:
        return self._each(value, where, "pack")

    def unpack(self, value: Any, where: str) -> dict[str, Any]:
        return self._each(value, where, "unpack")


@dataclass(frozen=True)
class Struct:
    """A nested dataclass (Header, PairEntry) encoded as a map by its own field spec."""

    cls: type
    specs: Specs

    def pack(self, value: Any, where: str) -> dict[str, Any]:
        return pack_fields(value, self.cls, self.specs, where)

    def unpack(self, value: Any, where: str) -> Any:
        return unpack_fields(value, self.cls, self.specs, where)


# ----------------------------------------------------------------------------- generic struct codec


def expect_map(value: Any, names: tuple[str, ...] | Any, where: str) -> dict[str, Any]:
    """`value` as a map with exactly the keys `names`."""
    if not isinstance(value, dict):
        raise fail(where, f"expected a map, got {type_name(value)}")
    missing = [n for n in names if n not in value]
    extra = [k for k in value if k not in names]
    if missing or extra:
        raise fail(where, f"missing fields {missing}, unknown fields {extra!r:.200}")
    return value


def pack_fields(obj: Any, cls: type, specs: Specs, where: str) -> dict[str, Any]:
    if type(obj) is not cls:
        raise fail(where, f"expected {cls.__name__}, got {type_name(obj)}")
    spec = specs[cls]
    return {name: codec.pack(getattr(obj, name), f"{where}.{name}") for name, codec in spec.items()}


def unpack_fields(value: Any, cls: type, specs: Specs, where: str) -> Any:
    spec = specs[cls]
    fields = expect_map(value, tuple(spec), where)
    values = {name: codec.unpack(fields[name], f"{where}.{name}") for name, codec in spec.items()}
    return cls(**values)
