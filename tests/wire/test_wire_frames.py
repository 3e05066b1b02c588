"""common.bus.wire, schema 3: demos' camera frames (uint8 [T, H, W, 3]) cross bit-identical,
absent frames stay None, and frames of another dtype, T, size or byte count are refused, as
is any message of another schema version."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import msgpack
import numpy as np
import pytest

from common.bus import wire
from common.bus.fields import Array
from common.bus.wire import (
    FRAME_CHANNELS,
    MAX_FRAME_BYTES,
    MAX_FRAME_SIDE,
    Header,
    ProxyTrajectory,
    TestTrajectory,
    WireError,
    decode,
    encode,
)

HEADER = Header(run_id="run-1", role="source-agent", robot="arm3", seq=3)
T = 20


def _frames(t: int = T, h: int = 8, w: int = 6, c: int = FRAME_CHANNELS,
            dtype: Any = np.uint8) -> np.ndarray:
    """Frames of every byte value (so a byte lost or swapped shows)."""
    return (np.arange(t * h * w * c) % 256).astype(dtype).reshape(t, h, w, c)


def _proxy(frames: np.ndarray | None = None, t: int = T) -> ProxyTrajectory:
    states = np.linspace(0.0, 1.0, t * 7).reshape(t, 7)
    return ProxyTrajectory(HEADER, "reach", 0, 1, "arm3/reach/c0/s1", states,
                           np.zeros((t, 3)), frames)


def _test(frames: np.ndarray | None = None, t: int = T) -> TestTrajectory:
    states = np.linspace(0.0, 1.0, t * 7).reshape(t, 7)
    return TestTrajectory(HEADER, "button", 4, "arm3/button/c4/s0", states, 0, True, frames)


MAKERS: dict[str, Callable[..., Any]] = {"proxy": _proxy, "test": _test}


@pytest.mark.parametrize("kind", MAKERS)
def test_frames_round_trip_bit_identical(kind: str) -> None:
    msg = MAKERS[kind](_frames())
    raw = encode(msg)
    back = decode(raw, type(msg))
    assert back.frames.dtype == np.uint8 and back.frames.shape == (T, 8, 6, 3)
    assert back.frames.tobytes() == msg.frames.tobytes()
    assert np.array_equal(back.states, msg.states)
    assert encode(back) == raw


@pytest.mark.parametrize("kind", MAKERS)
def test_no_frames_stays_none_and_old_constructors_still_work(kind: str) -> None:
    assert decode(encode(MAKERS[kind]())).frames is None
    states = np.zeros((T, 7))
    old_proxy = ProxyTrajectory(HEADER, "reach", 0, 0, "t", states)
    old_test = TestTrajectory(HEADER, "button", 4, "t", states, sample=1, success=False)
    assert decode(encode(old_proxy)).frames is None
    assert decode(encode(old_test)).frames is None


@pytest.mark.parametrize("kind", MAKERS)
def test_200_frames_of_64x64_fit(kind: str) -> None:
    frames = np.random.default_rng(0).integers(0, 256, (200, 64, 64, 3), dtype=np.uint8)
    raw = encode(MAKERS[kind](frames, t=200))
    assert len(raw) < 2_500_000 < wire.MAX_MESSAGE_BYTES
    assert decode(raw).frames.tobytes() == frames.tobytes()


def test_non_contiguous_frames_travel_in_c_order() -> None:
    frames = _frames(w=12)[:, ::-1, ::2]          # a strided, reversed view
    back = decode(encode(_proxy(frames)))
    assert np.array_equal(back.frames, frames) and back.frames.flags.c_contiguous


def test_the_limits_allow_the_largest_side_and_say_the_budget() -> None:
    side = _frames(t=2, h=MAX_FRAME_SIDE, w=MAX_FRAME_SIDE)
    assert decode(encode(_proxy(side, t=2))).frames.shape == (2, 256, 256, 3)
    assert MAX_FRAME_BYTES // (64 * 64 * 3) == 5461 and MAX_FRAME_BYTES // (256 * 256 * 3) == 341


ENCODE_REFUSALS = {
    "float32 frames": (_frames(dtype=np.float32), "dtype float32 not in ['uint8']"),
    "float64 frames": (_frames(dtype=np.float64) / 255.0, "dtype float64 not in ['uint8']"),
    "int16 frames": (_frames(dtype=np.int16), "dtype int16 not in ['uint8']"),
    "bool frames": (_frames(dtype=bool), "dtype bool not in ['uint8']"),
    "a list": (_frames().tolist(), "expected numpy array"),
    "T differs": (_frames(t=T - 1), f"frames has {T - 1} frames, states {T} rows"),
    "4 channels": (_frames(c=4), "dimension 3 outside [3, 3]"),
    "1 channel": (_frames(c=1), "dimension 3 outside [3, 3]"),
    "H over": (_frames(h=MAX_FRAME_SIDE + 1), "dimension 1 outside [1, 256]"),
    "W over": (_frames(w=MAX_FRAME_SIDE + 1), "dimension 2 outside [1, 256]"),
    "H zero": (_frames(h=0), "dimension 1 outside [1, 256]"),
    "3-D": (_frames()[..., 0], "expected 4-D"),
}


@pytest.mark.parametrize("kind", MAKERS)
@pytest.mark.parametrize("name", ENCODE_REFUSALS)
def test_encode_refuses_bad_frames(kind: str, name: str) -> None:
    frames, reason = ENCODE_REFUSALS[name]
    with pytest.raises(WireError) as info:
        encode(MAKERS[kind](frames))
    assert reason in str(info.value) and "frames" in str(info.value), str(info.value)


def _tampered(msg: Any, change: Callable[[dict], None]) -> bytes:
    """`msg` encoded, unpacked, altered by `change` and packed again (what a forger sends)."""
    obj = msgpack.unpackb(encode(msg), raw=False)
    change(obj)
    return msgpack.packb(obj, use_bin_type=True)


def _frames_field(dtype: str, shape: list[int], data: bytes) -> Callable[[dict], None]:
    def change(obj: dict) -> None:
        obj["frames"] = {"dtype": dtype, "shape": shape, "data": data}

    return change


def _with(key: str, value: Any) -> Callable[[dict], None]:
    def change(obj: dict) -> None:
        obj["frames"][key] = value

    return change


FULL = _frames().tobytes()
SHAPE = [T, 8, 6, 3]

DECODE_REFUSALS: dict[str, tuple[Callable[[dict], None], str]] = {
    "float32 declared": (
        _frames_field("float32", SHAPE, _frames(dtype="<f4").tobytes()),
        "frames.dtype: 'float32' is not one of ['uint8']",
    ),
    "int16 declared": (
        _frames_field("int16", SHAPE, _frames(dtype="<i2").tobytes()),
        "'int16' is not one of ['uint8']",
    ),
    "float bytes sent as uint8": (
        _frames_field("uint8", SHAPE, _frames(dtype="<f4").tobytes()),
        "do not match shape",
    ),
    "truncated data": (_with("data", FULL[:-1]), f"{len(FULL) - 1} data bytes do not match"),
    "empty data": (_with("data", b""), "0 data bytes do not match"),
    "extra data": (_with("data", FULL + b"\x00"), "do not match shape"),
    "forged shape": (_with("shape", [T, 6, 8, 4]), "do not match shape"),
    "forged T, bytes kept": (_with("shape", [T * 2, 4, 6, 3]), f"frames has {2 * T} frames"),
    "forged channels, bytes kept": (_with("shape", [T, 8, 2, 9]), "dimension 3 outside [3, 3]"),
    "T differs": (
        _frames_field("uint8", [T - 1, 8, 6, 3], _frames(t=T - 1).tobytes()),
        f"frames has {T - 1} frames, states {T} rows",
    ),
    "4 channels": (
        _frames_field("uint8", [T, 8, 6, 4], _frames(c=4).tobytes()),
        "dimension 3 outside [3, 3]",
    ),
    "H over": (
        _frames_field("uint8", [T, 257, 1, 3], bytes(T * 257 * 3)),
        "dimension 1 outside [1, 256]",
    ),
    "W over": (
        _frames_field("uint8", [T, 1, 257, 3], bytes(T * 257 * 3)),
        "dimension 2 outside [1, 256]",
    ),
    "negative dim": (_with("shape", [T, -8, 6, 3]), "-8 outside"),
    "beyond the pixel budget": (_with("shape", [342, 256, 256, 3]), "exceeds 67108864"),
    "huge dim": (_with("shape", [1 << 40, 1, 1, 3]), "outside [0, 67108864]"),
    "5-D": (_with("shape", [T, 8, 6, 3, 1]), "at most 4 ints"),
    "3-D": (_frames_field("uint8", [T, 8, 18], FULL), "expected 4-D"),
    "str data": (_with("data", "pixels"), "frames.data: expected bin"),
    "not a map": (lambda o: o.__setitem__("frames", [1, 2, 3]), "frames: expected a map"),
    "missing dtype": (lambda o: o["frames"].pop("dtype"), "missing fields ['dtype']"),
    "no frames key": (lambda o: o.pop("frames"), "missing fields ['frames']"),
}


@pytest.mark.parametrize("kind", MAKERS)
@pytest.mark.parametrize("name", DECODE_REFUSALS)
def test_decode_refuses_forged_frames(kind: str, name: str) -> None:
    change, reason = DECODE_REFUSALS[name]
    raw = _tampered(MAKERS[kind](_frames()), change)
    with pytest.raises(WireError) as info:
        decode(raw)
    assert reason in str(info.value), str(info.value)


def test_the_pixel_budget_is_the_bound_not_something_smaller() -> None:
    """[341, 256, 256, 3] is within MAX_FRAME_BYTES: refused for its missing bytes only."""
    raw = _tampered(_proxy(_frames()), _with("shape", [341, 256, 256, 3]))
    with pytest.raises(WireError, match="do not match shape"):
        decode(raw)


@pytest.mark.parametrize("kind", MAKERS)
def test_truncated_message_with_frames_refused(kind: str) -> None:
    raw = encode(MAKERS[kind](_frames()))
    for cut in (1, 100, len(raw) // 2):
        with pytest.raises(WireError, match="not a valid msgpack"):
            decode(raw[:-cut])


@pytest.mark.parametrize("kind", MAKERS)
@pytest.mark.parametrize("frames", [None, "frames"])
def test_schema_version_2_refused_naming_both_versions(kind: str, frames: str | None) -> None:
    assert wire.SCHEMA_VERSION == 3
    msg = MAKERS[kind](_frames() if frames else None)

    def as_version_2(obj: dict) -> None:
        obj["schema_version"] = 2
        if frames is None:
            obj.pop("frames")      # what a version-2 sender puts on the wire

    with pytest.raises(WireError) as info:
        decode(_tampered(msg, as_version_2))
    text = str(info.value)
    assert "schema version 2 received" in text and "speaks version 3" in text, text


def test_encode_refuses_what_no_receiver_would_take(monkeypatch: pytest.MonkeyPatch) -> None:
    """A message over MAX_MESSAGE_BYTES (here lowered) is refused before it leaves."""
    raw = encode(_proxy(_frames()))
    monkeypatch.setattr(wire, "MAX_MESSAGE_BYTES", len(raw) - 1)
    with pytest.raises(WireError, match=f"proxy_trajectory: message of {len(raw)} bytes exceeds"):
        encode(_proxy(_frames()))
    with pytest.raises(WireError, match=f"message of {len(raw)} bytes exceeds"):
        decode(raw)


def test_array_spec_refuses_an_unknown_kind_or_mismatched_dims() -> None:
    with pytest.raises(ValueError, match="array kind 'uint16'"):
        Array("uint16")
    with pytest.raises(ValueError, match="one bound per dimension"):
        Array("uint8", ndim=4, dims=((1, 2),))
