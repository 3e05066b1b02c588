"""common.bus.wire: every kind round-trips, every malformed input raises WireError saying why."""

import pickle
from collections.abc import Callable
from typing import Any

import msgpack
import numpy as np
import pytest

from common.bus import wire
from common.bus.wire import (
    Ack,
    EmbeddingWeights,
    Header,
    PairEntry,
    Pairing,
    Progress,
    ProxyTrajectory,
    Results,
    TestTrajectory,
    WireError,
    decode,
    encode,
)

HEADER = Header(run_id="run-1", role="source-agent", robot="3link", seq=7)
RNG = np.random.default_rng(0)


def _samples() -> dict[str, Any]:
    """One valid message of every kind, with arrays of every allowed dtype somewhere."""
    return {
        "proxy_trajectory": ProxyTrajectory(
            HEADER,
            "reach",
            2,
            3,
            "3link-reach-2-3",
            RNG.normal(size=(50, 6)),
            RNG.normal(size=(50, 3)).astype(np.float32),
        ),
        "test_trajectory": TestTrajectory(
            HEADER,
            "press",
            0,
            "opt-0",
            RNG.normal(size=(40, 6)),
            frames=RNG.integers(0, 256, (40, 4, 5, 3), dtype=np.uint8),
        ),
        "embedding_weights": EmbeddingWeights(
            HEADER,
            "3link",
            "4link",
            "ifs",
            4,
            f_params={"w0": RNG.normal(size=(6, 60)), "b0": np.zeros(60, np.float32)},
            g_params={"w0": RNG.normal(size=(8, 60)), "mean": np.ones(8), "scale": np.ones(())},
            meta={"hidden": "60,60", "lr": 1e-3, "layers": 2, "dropout": False},
            pairing_version=3,
        ),
        "pairing": Pairing(
            HEADER,
            "3link",
            "4link",
            3,
            pairs=(
                PairEntry("a", "b", np.array([[0, 0], [1, 2]], np.int32)),
                PairEntry("c", "d", np.zeros((0, 2), np.int64)),
            ),
        ),
        "progress": Progress(HEADER, "4link", "press", "ifs", 3, 0.4, -12.5, 4, 20),
        "results": Results(HEADER, "3to4", "ifs", "dtw", 1, (0.0, 0.2, 1.0), 5, 12.5),
        "ack": Ack(HEADER, "proxy_trajectory", seqs=(1, 2), trajectory_ids=("a", "b")),
    }


def _fields_equal(a: Any, b: Any) -> bool:
    """Deep equality that compares arrays by dtype, shape and values."""
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_fields_equal(a[k], b[k]) for k in a)
    if isinstance(a, tuple):
        return len(a) == len(b) and all(map(_fields_equal, a, b))
    if hasattr(a, "__dataclass_fields__"):
        return type(a) is type(b) and all(
            _fields_equal(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__
        )
    return type(a) is type(b) and a == b


def test_samples_cover_every_kind() -> None:
    assert set(_samples()) == set(wire.KINDS)


@pytest.mark.parametrize("kind", sorted(wire.KINDS))
def test_round_trip(kind: str) -> None:
    msg = _samples()[kind]
    raw = encode(msg)
    back = decode(raw, type(msg))
    assert _fields_equal(msg, back)
    assert encode(back) == raw
    assert back.header.schema_version == wire.SCHEMA_VERSION


def test_optional_actions_and_big_endian_input() -> None:
    states = np.arange(12, dtype=">f8").reshape(4, 3)
    msg = ProxyTrajectory(HEADER, "reach", 0, 0, "t", states)
    back = decode(encode(msg))
    assert back.actions is None
    assert back.states.dtype == np.float64 and np.array_equal(back.states, states)


def _tampered(kind: str, change: Callable[[dict], None]) -> bytes:
    """A valid message of `kind`, unpacked, altered by `change`, and packed again."""
    obj = msgpack.unpackb(encode(_samples()[kind]), raw=False)
    change(obj)
    return msgpack.packb(obj, use_bin_type=True)


def _set(path: str, value: Any) -> Callable[[dict], None]:
    """A change that sets obj[a][b]... = value for path 'a.b...' (ints index lists)."""

    def change(obj: dict) -> None:
        *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in parents:
            obj = obj[p]
        obj[last] = value

    return change


def _array(dtype: str, shape: list[int], data: bytes) -> dict[str, Any]:
    return {"dtype": dtype, "shape": shape, "data": data}


def _float_cell(value: float) -> dict[str, Any]:
    return _array("float64", [1, 1], np.array([[value]], "<f8").tobytes())


GOOD = encode(_samples()["proxy_trajectory"])

REJECTS = {
    "garbage": (b"\xc1\x00\xff garbage", "not a valid msgpack"),
    "truncated": (GOOD[:-5], "incomplete"),
    "extra data": (GOOD + b"\x00", "extra data"),
    "empty": (b"", "not a valid msgpack"),
    "not a map": (msgpack.packb([1, 2, 3]), "map at top level"),
    "pickle": (pickle.dumps({"kind": "ack"}), "not a valid msgpack"),
    "int map key": (b"\x81\x01\x02", "not a valid msgpack"),
    "wrong version": (_tampered("ack", _set("schema_version", 99)), "99 received"),
    "version 2": (
        _tampered("test_trajectory", _set("schema_version", 2)),
        "schema version 2 received, this build speaks version 3",
    ),
    "no version": (_tampered("ack", lambda o: o.pop("schema_version")), "schema_version"),
    "unknown kind": (_tampered("ack", _set("kind", "teleport")), "unknown kind 'teleport'"),
    "missing field": (_tampered("progress", lambda o: o.pop("episodes")), "missing fields"),
    "unknown field": (_tampered("progress", _set("colour", "red")), "unknown fields"),
    "str for int": (_tampered("progress", _set("iteration", "3")), "iteration: expected int"),
    "bool for int": (_tampered("progress", _set("iteration", True)), "expected int"),
    "int for bool": (_tampered("test_trajectory", _set("success", 1)), "success: expected bool"),
    "negative int": (_tampered("progress", _set("episodes", -1)), "episodes: -1 outside"),
    "str for float": (_tampered("progress", _set("mean_cost", "x")), "expected float"),
    "nan float": (_tampered("progress", _set("mean_cost", float("nan"))), "not finite"),
    "rate > 1": (_tampered("progress", _set("success_rate", 1.5)), "1.5 outside"),
    "rate in list": (_tampered("results", _set("success_rate.1", -0.1)), "success_rate[1]"),
    "bad role": (_tampered("ack", _set("header.role", "spy")), "header.role"),
    "int run id": (_tampered("ack", _set("header.run_id", 5)), "run_id: expected str"),
    "wrong dtype": (
        _tampered("test_trajectory", _set("states", _array("float16", [1, 1], b"\x00\x00"))),
        "float16",
    ),
    "object dtype": (
        _tampered("test_trajectory", _set("states.dtype", "object")),
        "'object' is not one of",
    ),
    "int for float array": (
        _tampered("test_trajectory", _set("states", _array("int64", [1, 1], bytes(8)))),
        "int64",
    ),
    "data/shape mismatch": (
        _tampered("test_trajectory", _set("states.shape", [40, 7])),
        "do not match shape",
    ),
    "absurd shape": (
        _tampered("test_trajectory", _set("states.shape", [1 << 20, 1 << 20])),
        "exceeds",
    ),
    "negative shape": (
        _tampered("test_trajectory", _set("states.shape", [-1, 6])),
        "outside",
    ),
    "str data": (_tampered("test_trajectory", _set("states.data", "abc")), "expected bin"),
    "nan in array": (
        _tampered("test_trajectory", _set("states", _float_cell(np.nan))),
        "NaN or inf",
    ),
    "inf in array": (
        _tampered("test_trajectory", _set("states", _float_cell(-np.inf))),
        "NaN or inf",
    ),
    "states 1-D": (
        _tampered("test_trajectory", _set("states", _array("float64", [2], bytes(16)))),
        "expected 2-D",
    ),
    "pairs [K,3]": (
        _tampered("pairing", _set("pairs.0.index_pairs", _array("int64", [1, 3], bytes(24)))),
        "must end in 2",
    ),
    "negative index": (
        _tampered(
            "pairing",
            _set(
                "pairs.0.index_pairs", _array("int64", [1, 2], np.array([[0, -1]], "<i8").tobytes())
            ),
        ),
        "negative",
    ),
    "actions rows": (
        _tampered("proxy_trajectory", _set("actions", _array("float64", [2, 3], bytes(48)))),
        "actions has 2 rows",
    ),
    "acked kind": (_tampered("ack", _set("acked_kind", "nonsense")), "acked_kind"),
    "meta list": (_tampered("embedding_weights", _set("meta.hidden", [60, 60])), "meta['hidden']"),
    "params key": (_tampered("embedding_weights", _set("f_params", {"": None})), "f_params key"),
    "pairs not list": (_tampered("pairing", _set("pairs", {"a": 1})), "expected a list"),
}


@pytest.mark.parametrize("name", list(REJECTS))
def test_rejects(name: str) -> None:
    raw, reason = REJECTS[name]
    with pytest.raises(WireError) as info:
        decode(raw)
    assert reason.lower() in str(info.value).lower(), str(info.value)


def test_expected_kind_mismatch() -> None:
    with pytest.raises(WireError, match="expected progress, got ack"):
        decode(encode(_samples()["ack"]), Progress)


def test_wire_error_is_value_error_and_non_bytes_rejected() -> None:
    assert issubclass(WireError, ValueError)
    with pytest.raises(WireError, match="expected bytes"):
        decode("text")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "msg, reason",
    [
        (ProxyTrajectory(HEADER, "reach", 0, 0, "t", np.full((2, 2), np.nan)), "NaN"),
        (ProxyTrajectory(HEADER, "reach", 0, 0, "t", np.zeros((2, 2), np.float16)), "float16"),
        (ProxyTrajectory(HEADER, "reach", 0, 0, "t", [[0.0]]), "expected numpy array"),
        (Progress(HEADER, "r", "t", "m", 0, 2.0, 0.0, -1, 0), "success_rate"),
        (Header("r", "tool", "x", 0), "not a wire message"),
    ],
)
def test_encode_validates(msg: Any, reason: str) -> None:
    with pytest.raises(WireError, match=reason):
        encode(msg)


def test_decode_never_unpickles(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_args: Any, **_kw: Any) -> None:
        raise AssertionError("pickle used")

    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(np, "load", refuse)
    for msg in _samples().values():
        decode(encode(msg))
    with pytest.raises(WireError):
        decode(pickle.dumps(object))
    assert not hasattr(wire, "pickle")
