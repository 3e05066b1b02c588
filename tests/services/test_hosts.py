"""The services apart: each process in a network namespace of its own ("a host"), reaching its
router across a veth link, in plain ``tcp/`` and in the secured mode (``tls/``, a certificate
and credentials per role), and two routers peered so that each site's services need only their
local router. Every run must end with the in-process run's curve, cost for cost.

The namespaced tests skip, with the reason, where namespaces cannot be made (not root, no
``ip``, EPERM); the loopback two-router test runs everywhere.
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from common.bus.security import SecureFiles
from common.run.experiment import RunConfig
from common.run.inproc import run_inproc
from common.run.results import RunResults, load_results
from services import secure as secure_cli
from tests.services._netns import Netns, netns_unavailable
from tests.services.conftest import service_args
from tests.transport._procs import Child, loopback_endpoint

pytestmark = pytest.mark.slow
START_S = 60.0  # a cold interpreter importing torch and MuJoCo on 2 busy cores
RUN_S = 120.0
PORT = 7447  # inside a namespace of our own every port is free

Place = Callable[[str, list[str]], list[str]]
"""Where a process runs: (its local name, its python arguments) -> Child's argv."""


def _on_this_host(_name: str, args: list[str]) -> list[str]:
    return args


@pytest.fixture(scope="module")
def reference(tiny_cfg: RunConfig, tmp_path_factory: pytest.TempPathFactory) -> RunResults:
    """The tiny run in one process: the curve every distributed variant must give."""
    cfg = replace(tiny_cfg, out=tmp_path_factory.mktemp("inproc") / "out")
    return run_inproc(cfg, say=lambda _m: None, command="")


@pytest.fixture(scope="session")
def netns_ok() -> None:
    """Skips the test if network namespaces cannot be made here, with the reason; asked once,
    and before the tiny run is learned, so that a skip costs nothing."""
    why = netns_unavailable()
    if why:
        pytest.skip(why)


@pytest.fixture
def netns(netns_ok: None) -> Iterator[Netns]:
    """Namespaces for this test, all deleted afterwards (pass or fail)."""
    with Netns() as net:
        yield net


def _router(stack: contextlib.ExitStack, place: Place, name: str, listen: list[str],
            connect: list[str] = (), config: list[str] = ()) -> Child:
    args = ["-m", "services.router", *(f"--listen={e}" for e in listen),
            *(f"--connect={e}" for e in connect), *config]
    child = stack.enter_context(Child(place(name, args)))
    child.expect("router up", START_S)
    return child


def _distributed_run(stack: contextlib.ExitStack, cfg: RunConfig, run_id: str, place: Place,
                     routers: dict[str, str], late_target: bool = False,
                     flags: Callable[[str], list[str]] = lambda _name: []) -> RunResults:
    """Learner, source and target, each placed by ``place`` and a client of
    ``routers[its name]`` (with ``flags(its name)`` added); returns the target's results once
    it is done, after stopping the other two cleanly. With ``late_target``, a second target
    started (where the first ran) after the first is done must get the learner's latest
    weights by query, at once."""
    def start(name: str, module: str, *extra: str, run: RunConfig = cfg) -> Child:
        args = ["-m", module, *service_args(run, routers[name], run_id), *flags(name), *extra]
        return stack.enter_context(Child(place(name, args)))

    learner = start("learner", "services.embedding_learner", "--data-dir",
                    str(cfg.out.parent / "learner"))
    source = start("source", "services.source_agent")
    target = start("target", "services.target_agent")
    target.expect("target-agent done", START_S + RUN_S)
    assert target.wait(20) == 0, target.transcript()
    if late_target:
        version = target.transcript().split("target-agent weights v")[1].split()[0]
        late = start("target", "services.target_agent",
                     run=replace(cfg, out=cfg.out.parent / "late"))
        late.expect("target-agent up", START_S)
        assert late.expect("target-agent weights v", 10).endswith(f"v{version}")
        late.signal(signal.SIGTERM)
        assert late.wait(20) == 0, late.transcript()
    for child in (learner, source):
        child.signal(signal.SIGTERM)
    for child in (learner, source):
        assert child.wait(20) == 0, child.transcript()
    return load_results(cfg.out / "results.json")


def _same_curve(got: RunResults, ref: RunResults) -> None:
    assert got.extra["mode"] == "distributed"
    assert got.success_rate == ref.success_rate
    assert got.extra["cost"] == ref.extra["cost"]  # same seed, same weights: the same run


def _stop(*routers: Child) -> None:
    for child in routers:
        child.signal(signal.SIGTERM)
    for child in routers:
        assert child.wait(20) == 0, child.transcript()


def test_each_service_on_its_own_host_through_one_router(netns: Netns, run_cfg, run_id,
                                                         reference) -> None:
    """A LAN (a bridge) with four hosts: the router on 10.77.0.1, a service on each other."""
    netns.lan("lan")
    for i, name in enumerate(("router", "source", "learner", "target"), start=1):
        netns.host(name, "lan", f"10.77.0.{i}/24")
    endpoint = f"tcp/10.77.0.1:{PORT}"
    with contextlib.ExitStack() as stack:
        router = _router(stack, netns.argv, "router", [endpoint])
        got = _distributed_run(stack, run_cfg, run_id, netns.argv,
                               dict.fromkeys(("source", "learner", "target"), endpoint))
        _stop(router)
    _same_curve(got, reference)


_TOOL = """
import sys, threading
from common.bus import Bus, ZenohSettings
config, endpoint, run_id, marker = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].encode()
settings = ZenohSettings(mode="client", connect=(endpoint,), config_file=config)
seen, genuine = [], threading.Event()
def on_sample(sample):
    seen.append(sample.payload.to_bytes())
    genuine.set()
with Bus.open(settings, run_id) as reader, Bus.open(settings, run_id) as writer:
    reader.session.declare_subscriber(f"{reader.keys.root}/**", on_sample)
    print("tool up", flush=True)
    assert genuine.wait(180), "the tool saw nothing of the run"
    for key in ("proxy/arm4/reach", "weights/arm3/arm4", "results/arm4"):
        key = f"{writer.keys.root}/{key}"
        assert writer.wait_matched(key, 10.0), f"no subscriber seen for {key}"
        writer.publish_bytes(key, marker)
    print("tool put", flush=True)
    sys.stdin.readline()
    print(f"tool saw {len(seen)} markers {seen.count(marker)}", flush=True)
"""
"""A client with the ``tool`` role, on a host of its own: it subscribes to the whole run (a
reader's right), then, once it has seen the run's traffic, puts a marker on three run keys
from a second session; at a line on stdin it says how many payloads it saw and how many were
the marker (0 if the router dropped its puts)."""


def test_secured_each_service_on_its_own_host(netns: Netns, run_cfg, run_id, reference,
                                              tmp_path: Path) -> None:
    """The LAN of the first test in the secured mode: ``python -m services.secure`` makes the
    files for the router's address (its certificate names 10.77.0.1, the address the clients
    dial), the router listens on ``tls/10.77.0.1`` with its config, each service connects
    across the bridge with its role's config; a ``tool`` client on a fifth host reads the run
    but its puts are dropped by the router."""
    netns.lan("lan")
    for i, name in enumerate(("router", "source", "learner", "target", "tool"), start=1):
        netns.host(name, "lan", f"10.77.0.{i}/24")
    endpoint = f"tls/10.77.0.1:{PORT}"
    folder = tmp_path / "secure"
    assert secure_cli.main([str(folder), "--listen", endpoint, "--host", "10.77.0.1"]) == 0
    files = SecureFiles(folder.resolve())
    roles = {"source": "source-agent", "learner": "embedding-learner", "target": "target-agent"}
    marker = f"intruder tool {run_id}"
    with contextlib.ExitStack() as stack:
        router = _router(stack, netns.argv, "router", [],
                         config=secure_cli.router_flags(files))
        tool = stack.enter_context(Child(netns.argv("tool", [
            "-c", _TOOL, str(files.client_config("tool")), endpoint, run_id, marker])))
        tool.expect("tool up", START_S)
        got = _distributed_run(stack, run_cfg, run_id, netns.argv,
                               dict.fromkeys(roles, endpoint),
                               flags=lambda name: secure_cli.client_flags(files, roles[name]))
        tool.expect("tool put", 20)
        tool.send()
        seen, markers = map(int, tool.expect("tool saw", 20).split()[2::2])
        assert tool.wait(20) == 0, tool.transcript()
        _stop(router)
    assert seen > 0 and markers == 0, (seen, markers)
    _same_curve(got, reference)


def test_two_peered_routers_on_loopback(run_cfg, run_id, reference) -> None:
    """Router B connects to router A; the source is a client of A, learner and target of B."""
    a = b = loopback_endpoint()
    while b == a:
        b = loopback_endpoint()
    with contextlib.ExitStack() as stack:
        router_a = _router(stack, _on_this_host, "router-a", [a])
        router_b = _router(stack, _on_this_host, "router-b", [b], connect=[a])
        got = _distributed_run(stack, run_cfg, run_id, _on_this_host,
                               {"source": a, "learner": b, "target": b})
        _stop(router_b, router_a)
    _same_curve(got, reference)


def test_two_sites_joined_only_by_their_routers(netns: Netns, run_cfg, run_id,
                                                reference) -> None:
    """Site A (10.77.1.0/24: router A, source, learner) and site B (10.77.2.0/24: router B,
    target) share no network; a point-to-point link (10.77.9.0/30) joins the two routers only,
    and router B connects to router A across it. Every kind of traffic crosses the routers:
    proxies and acks both ways, test demos A to B, the target's query for the latest weights
    B to A's queryable (a late target gets the latest weights), liveliness both ways."""
    netns.lan("site-a")
    netns.host("router-a", "site-a", "10.77.1.1/24")
    netns.host("source", "site-a", "10.77.1.2/24")
    netns.host("learner", "site-a", "10.77.1.3/24")
    netns.lan("site-b")
    netns.host("router-b", "site-b", "10.77.2.1/24")
    netns.host("target", "site-b", "10.77.2.2/24")
    netns.link("router-a", "10.77.9.1/30", "router-b", "10.77.9.2/30")
    for a_host in ("source", "learner"):
        assert not netns.reaches(a_host, "10.77.2.1") and not netns.reaches(a_host, "10.77.9.2")
    assert not netns.reaches("target", "10.77.1.1") and not netns.reaches("target", "10.77.9.1")
    a_lan, a_wan = f"tcp/10.77.1.1:{PORT}", f"tcp/10.77.9.1:{PORT}"
    b_lan = f"tcp/10.77.2.1:{PORT}"
    with contextlib.ExitStack() as stack:
        router_a = _router(stack, netns.argv, "router-a", [a_lan, a_wan])
        router_b = _router(stack, netns.argv, "router-b", [b_lan], connect=[a_wan])
        got = _distributed_run(stack, run_cfg, run_id, netns.argv,
                               {"source": a_lan, "learner": a_lan, "target": b_lan},
                               late_target=True)
        _stop(router_b, router_a)
    _same_curve(got, reference)


def test_netns_helper_removes_what_it_made(netns_ok: None) -> None:
    """Every namespace (with its veths and bridge) is gone after the block, even on failure."""
    made: list[str] = []
    with pytest.raises(RuntimeError, match="boom"), Netns() as net:
        net.lan("lan")
        made += [net.name("lan"), net.host("h", "lan", "10.77.3.1/24")]
        raise RuntimeError("boom")
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert not [ns for ns in made if ns in listed]
