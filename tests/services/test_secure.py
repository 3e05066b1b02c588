"""The secured mode with real processes: the router, not good manners, decides who may put what.

A whole tiny run through ``run_local.py --secure`` while intruders try every run key (no
credentials, a wrong password, the read-only ``tool`` user, one role's certificate with another
role's password) and an insider with the learner's credentials forges weights of version
2**63-1: nothing of the intruders is delivered (a subscriber with legitimate credentials sees
none of it), the forgery is refused and counted by the target, and the curve is the in-process
one. And no shipped config opens a UDP socket (no multicast scouting)."""

from __future__ import annotations

import contextlib
import os
import re
import stat
import threading
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import zenoh

from common.bus import Bus, ZenohSettings, wire
from common.bus.security import USERS, SecureFiles, generate
from common.run.inproc import run_inproc
from common.run.results import load_results
from services import secure as secure_cli
from services.launcher import run_config_argv
from tests.services.test_services_procs import RUN_S, Service
from tests.transport._procs import Child, loopback_endpoint

pytestmark = pytest.mark.slow
FORGED_VERSION = 2**63 - 1
RUN_KEYS = ("proxy/arm3/reach", "proxy/arm4/reach", "test/arm3/button", "weights/arm3/arm4",
            "pairing/arm3/arm4", "progress/arm4", "results/arm4", "ack/source-agent/arm3",
            "ack/target-agent/arm4", "ack/embedding-learner/arm3-arm4")


def _variant(files: SecureFiles, name: str, text: str) -> str:
    path = files.folder / f"intruder-{name}.json5"
    path.write_text(text)
    return str(path)


def _intruder_configs(files: SecureFiles) -> dict[str, str]:
    """Client configs that must not get anything onto the run: each a copy of the tool's."""
    tool = files.client_config("tool").read_text()
    learner_password = re.search(r'password: ("[^"]*")', files.client_config("learner")
                                 .read_text()).group(1)
    tool_password = re.search(r'password: ("[^"]*")', tool).group(1)
    return {
        "no-credentials": _variant(files, "none", re.sub(r"auth: \{.*\}", "auth: {}", tool)),
        "wrong-password": _variant(files, "wrong", tool.replace(tool_password, '"guess"')),
        "tool": str(files.client_config("tool")),
        # the tool's certificate with the learner's user and password: the ACL wants both
        "tool-cert-as-learner": _variant(files, "mixed", tool.replace(
            'user: "tool"', 'user: "learner"').replace(tool_password, learner_password)),
    }


class Collector:
    """Every payload put on the run's keys, as a subscriber with legitimate credentials sees
    it; also the first genuine weights."""

    def __init__(self, bus: Bus) -> None:
        self.payloads: list[bytes] = []
        self.weights = threading.Event()
        self.first_weights: wire.EmbeddingWeights | None = None
        self._lock = threading.Lock()
        bus.session.declare_subscriber(f"{bus.keys.root}/**", self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        raw = sample.payload.to_bytes()
        with self._lock:
            self.payloads.append(raw)
        if "/weights/" in str(sample.key_expr) and self.first_weights is None:
            with contextlib.suppress(wire.WireError):
                self.first_weights = wire.decode(raw, wire.EmbeddingWeights)
                self.weights.set()


def _intrude(files: SecureFiles, endpoint: str, run_id: str) -> tuple[list[bytes], list[str]]:
    """Each intruder puts a marker on every run key, declares a learner's liveliness token and
    serves forged latest weights; the markers, and the intruders that could not even connect."""
    markers, refused = [], []
    for name, config in _intruder_configs(files).items():
        settings = ZenohSettings(mode="client", connect=(endpoint,), config_file=config)
        try:
            bus = Bus.open(settings, run_id)
        except RuntimeError:
            refused.append(name)
            continue
        with bus:
            marker = f"intruder {name}".encode()
            markers.append(marker)
            bus.session.liveliness().declare_token(
                bus.keys.alive("embedding-learner", "intruder", name.replace("-", "")))
            bus.session.declare_queryable(
                bus.keys.latest_weights("arm3", "arm4"),
                lambda q, m=marker: q.reply(q.key_expr, m))
            for key in RUN_KEYS:
                key = f"{bus.keys.root}/{key}"
                # the tool may know who subscribes (a reader's right), so its puts do leave it
                # and the router drops them; a user matching no subject learns nothing at all
                if name == "tool":
                    assert bus.wait_matched(key, 5.0), f"{name} never saw a subscriber of {key}"
                bus.publish_bytes(key, marker)
    return markers, refused


def _forge_weights(files: SecureFiles, endpoint: str, run_id: str,
                   genuine: wire.EmbeddingWeights) -> None:
    """An insider with the learner's credentials: the genuine weights with one layer
    scrambled and the largest version there is (would shut out every genuine one)."""
    name, array = next(iter(genuine.f_params.items()))
    forged = replace(genuine, version=FORGED_VERSION, f_params={
        **genuine.f_params, name: np.random.default_rng(0).permutation(array.ravel())
        .reshape(array.shape)})
    settings = ZenohSettings(mode="client", connect=(endpoint,),
                             config_file=str(files.client_config("learner")))
    with Bus.open(settings, run_id) as bus:
        key = bus.keys.weights("arm3", "arm4")
        bus.wait_matched(key, 5.0)
        bus.publish(key, forged)


def _decoded(payloads: list[bytes], kind: type) -> list:
    out = []
    for raw in payloads:
        with contextlib.suppress(wire.WireError):
            out.append(wire.decode(raw, kind))
    return out


def test_secured_run_refuses_intruders_and_forged_weights(run_cfg, tmp_path: Path) -> None:
    files = generate(tmp_path / "secure", listen=("tls/127.0.0.1:7447",))
    argv = ["run_local.py", "--secure", str(files.folder), *run_config_argv(run_cfg)]
    with Service(argv) as child:
        first = child.expect_text("router on tls/127.0.0.1:", 30)
        run_id, endpoint = re.search(r"run (\S+): router on (\S+),", first).groups()
        child.expect_text("[up] target-agent arm4", RUN_S)
        tool = ZenohSettings(mode="client", connect=(endpoint,),
                             config_file=str(files.client_config("tool")))
        with Bus.open(tool, run_id) as bus:
            seen = Collector(bus)
            markers, refused = _intrude(files, endpoint, run_id)
            assert seen.weights.wait(RUN_S), child.transcript()
            _forge_weights(files, endpoint, run_id, seen.first_weights)
            replies = [r.ok.payload.to_bytes() for r in bus.session.get(
                bus.keys.latest_weights("arm3", "arm4"), timeout=5.0) if r.ok is not None]
            child.expect_text("done:", RUN_S)
            assert child.wait(30) == 0, child.transcript()
        transcript = child.transcript()
    assert refused == ["no-credentials", "wrong-password"]
    assert len(markers) == 2 and not any(p in markers for p in seen.payloads)
    assert replies and not any(r in markers for r in replies)
    assert "intruder" not in transcript
    # the forgery reached the target (delivered from the learner's user) and was refused there
    assert FORGED_VERSION in {w.version for w in _decoded(seen.payloads, wire.EmbeddingWeights)}
    log = (run_cfg.out / "logs" / run_id / "target-agent.log").read_text()
    assert f"refused weights v{FORGED_VERSION}" in log and "ahead of this clock" in log
    assert int(re.search(r"refused (\d+) messages in all", log).group(1)) >= 1
    assert f"v{FORGED_VERSION}" not in "".join(
        line for line in transcript.splitlines() if "[progress]" in line)
    got = load_results(run_cfg.out / "results.json")
    ref = run_inproc(replace(run_cfg, out=tmp_path / "inproc"), say=lambda _m: None,
                     command="")
    assert got.success_rate == ref.success_rate and got.extra["cost"] == ref.extra["cost"]


def _udp_sockets(pid: int) -> list[str]:
    """The local addresses of the UDP sockets process ``pid`` holds (via its fds' inodes)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with contextlib.suppress(OSError):
            if (m := re.fullmatch(r"socket:\[(\d+)\]", os.readlink(fd))):
                inodes.add(m.group(1))
    found = []
    for table in ("udp", "udp6", "tcp", "tcp6"):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            cols = line.split()
            if cols[9] in inodes:
                found.append(f"{table} {cols[1]}")
    return found


def test_no_shipped_config_opens_a_udp_socket(tmp_path: Path) -> None:
    """The router's and every role's config, and the plain mode's settings, in one process:
    it holds TCP sockets (the check sees sockets) and no UDP one."""
    endpoint = loopback_endpoint().replace("tcp/", "tls/")
    files = generate(tmp_path / "secure", listen=(endpoint,))
    code = """
        import sys, zenoh
        from common.bus import ZenohSettings, open_session
        router = zenoh.open(zenoh.Config.from_file(sys.argv[1]))
        clients = [zenoh.open(zenoh.Config.from_file(f)) for f in sys.argv[2:]]
        plain = open_session(ZenohSettings())
        print("ready", flush=True)
        sys.stdin.readline()
        for s in (plain, *clients, router):
            s.close()
    """
    configs = [str(files.client_config(u)) for u in USERS.values()]
    with Child.python(code, str(files.router_config), *configs) as child:
        child.expect("ready", timeout=30)
        sockets = _udp_sockets(child.proc.pid)
        child.proc.stdin.write("\n")
        child.proc.stdin.flush()
        assert child.wait(20) == 0
    assert [s for s in sockets if s.startswith("udp")] == [], sockets
    assert sum(s.startswith("tcp") for s in sockets) >= 2, sockets


def test_secure_cli_writes_private_files(tmp_path: Path, capsys) -> None:
    assert secure_cli.main([str(tmp_path / "s"), "--listen", "tls/127.0.0.1:7447",
                            "--source-robot", "arm3", "--target-robot", "arm4"]) == 0
    out = capsys.readouterr().out
    assert "python -m services.router --config" in out
    folder = tmp_path / "s"
    for name in ("credentials.txt", "router.json5", "router-key.pem",
                 *(f"{u}.json5" for u in USERS.values())):
        assert stat.S_IMODE((folder / name).stat().st_mode) == 0o600, name
    acl = (folder / "router.json5").read_text()
    assert "ifs/*/weights/arm3/arm4" in acl and "${" not in acl
    assert secure_cli.main([str(tmp_path / "t"), "--listen", "tcp/127.0.0.1:7447"]) == 2
