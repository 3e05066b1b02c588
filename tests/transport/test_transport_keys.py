"""Key expressions, name validation and CLI settings (no network)."""

import argparse
import queue
import time

import pytest
import zenoh

from common.bus import (
    ANY,
    Keys,
    Presence,
    ZenohSettings,
    add_zenoh_args,
    settings_from_args,
    validate_name,
)


def test_every_key_lives_under_the_run() -> None:
    k = Keys("run-7")
    assert k.proxy("3link", "reach") == "ifs/run-7/proxy/3link/reach"
    assert k.test("3link", "press") == "ifs/run-7/test/3link/press"
    assert k.weights("3link", "4link") == "ifs/run-7/weights/3link/4link"
    assert k.pairing("3link", "4link") == "ifs/run-7/pairing/3link/4link"
    assert k.progress("4link") == "ifs/run-7/progress/4link"
    assert k.results("4link") == "ifs/run-7/results/4link"
    assert k.ack("source-agent", "3link") == "ifs/run-7/ack/source-agent/3link"
    assert k.latest_weights("3link", "4link") == "ifs/run-7/latest/weights/3link/4link"
    assert k.latest_pairing("3link", "4link") == "ifs/run-7/latest/pairing/3link/4link"
    assert k.alive("target-agent", "4link", "a1b2") == "ifs/run-7/alive/target-agent/4link/a1b2"
    assert k.alive("target-agent", "4link") == "ifs/run-7/alive/target-agent/4link/*"
    assert k.proxy(ANY, ANY) == "ifs/run-7/proxy/*/*"


def test_parse_alive_round_trips_and_ignores_other_keys() -> None:
    k = Keys("r")
    assert k.parse_alive(k.alive("tool", "viewer", "f00d")) == ("tool", "viewer", "f00d")
    assert k.parse_alive("ifs/other/alive/tool/viewer/f00d") is None
    assert k.parse_alive("ifs/r/alive/tool/viewer") is None
    assert k.parse_alive("ifs/r/alive/admin/x/y") is None  # no such role: not a member


@pytest.mark.parametrize("bad", ["", "a/b", "a*", "$x", "a#", "a?", "@admin", "x" * 65, "a b"])
def test_unsafe_names_are_refused(bad: str) -> None:
    with pytest.raises(ValueError, match="must be 1-64 chars"):
        validate_name(bad)
    with pytest.raises(ValueError):
        Keys("r").proxy(bad, "reach")


def test_unknown_role_is_refused() -> None:
    with pytest.raises(ValueError, match="role"):
        Keys("r").alive("spy", "3link")


def test_safe_defaults() -> None:
    assert ZenohSettings().overrides() == {
        "mode": "peer",
        "listen/endpoints": ["tcp/127.0.0.1:0"],
        "scouting/multicast/enabled": False,
    }
    client = ZenohSettings(mode="client", connect=("tcp/127.0.0.1:7447",)).overrides()
    assert "listen/endpoints" not in client and client["connect/endpoints"]
    assert ZenohSettings(config_file="z.json5").overrides() == {}
    with pytest.raises(ValueError):
        ZenohSettings(mode="mesh")


def test_settings_from_args() -> None:
    parser = argparse.ArgumentParser()
    add_zenoh_args(parser)
    argv = ["--connect", "tcp/127.0.0.1:7447,tcp/127.0.0.1:7448", "--listen", "tcp/127.0.0.1:0"]
    ns = parser.parse_args([*argv, "--zenoh-mode", "client", "--run-id", "exp1"])
    settings = settings_from_args(ns)
    assert settings.connect == ("tcp/127.0.0.1:7447", "tcp/127.0.0.1:7448")
    assert settings.listen == ("tcp/127.0.0.1:0",) and settings.mode == "client"
    assert ns.run_id == "exp1"
    assert settings_from_args(parser.parse_args([])) == ZenohSettings()
    with pytest.raises(SystemExit):
        parser.parse_args(["--run-id", "a/b"])


def test_config_file_is_loaded_and_overridden(tmp_path) -> None:
    path = tmp_path / "zenoh.json5"
    path.write_text('{ mode: "client", connect: { endpoints: ["tcp/127.0.0.1:1"] } }')
    config = ZenohSettings(config_file=str(path), mode="peer").to_config()
    assert config.get_json("mode") == '"peer"'
    assert "tcp/127.0.0.1:1" in config.get_json("connect/endpoints")



class _Token:
    """What Presence reads of a liveliness sample."""

    def __init__(self, key: str, kind: zenoh.SampleKind) -> None:
        self.key_expr, self.kind = key, kind


def test_presence_counts_a_token_seen_twice_once() -> None:
    """watch_alive feeds both the subscriber's history and a query's replies to Presence."""
    keys, seen = Keys("r"), queue.Queue()
    presence = Presence(keys, seen.put)
    key = keys.alive("source-agent", "arm3", "z1")
    for kind in (zenoh.SampleKind.PUT, zenoh.SampleKind.PUT, zenoh.SampleKind.DELETE,
                 zenoh.SampleKind.DELETE):
        presence.on_sample(_Token(key, kind))
    events = [seen.get(timeout=5.0) for _ in range(2)]
    presence.stop()
    assert [(e.joined, e.count) for e in events] == [(True, 1), (False, 0)]
    assert seen.empty() and presence.members == frozenset()


def test_presence_reconciles_with_the_current_tokens() -> None:
    """A token the subscriber missed joins from a query's answer; a member absent from two
    answers in a row leaves; an answer older than an event does not undo it."""
    keys, seen = Keys("r"), queue.Queue()
    presence = Presence(keys, seen.put)
    learner, source = keys.alive("embedding-learner", "x", "z1"), keys.alive("source-agent",
                                                                             "arm3", "z2")
    before = time.monotonic()
    presence.reconcile([learner], before)                       # missed by the subscriber
    assert presence.members == frozenset({("embedding-learner", "x")})
    presence.on_sample(_Token(source, zenoh.SampleKind.PUT))     # joins after `before`
    presence.reconcile([learner], before)                        # stale: not a miss
    presence.reconcile([], time.monotonic())                     # one miss each: still up
    assert presence.count("embedding-learner", "x") == 1
    presence.reconcile([source], time.monotonic())               # the learner's second miss
    assert presence.members == frozenset({("source-agent", "arm3")})
    presence.on_sample(_Token(source, zenoh.SampleKind.DELETE))
    presence.reconcile([source], before)                         # older than the leave
    events = [seen.get(timeout=5.0) for _ in range(4)]
    presence.stop()
    assert [(e.role, e.joined) for e in events] == [
        ("embedding-learner", True), ("source-agent", True), ("embedding-learner", False),
        ("source-agent", False)]
    assert seen.empty() and presence.members == frozenset()
