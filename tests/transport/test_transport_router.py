"""services.router: starts, routes a client, exits 0 on SIGTERM; a taken port fails fast."""

import signal

import pytest
from _procs import Child, loopback_endpoint

from common.bus import Bus, ZenohSettings

# every test starts a router subprocess
pytestmark = pytest.mark.slow


def test_router_routes_a_client_and_stops_on_sigterm(run_id: str) -> None:
    endpoint = loopback_endpoint()
    with Child.module("services.router", "--listen", endpoint) as router:
        zid = router.expect("router up").split()[3]
        with Bus.open(ZenohSettings(mode="client", connect=(endpoint,)), run_id) as bus:
            assert [str(z) for z in bus.session.info.routers_zid()] == [zid]
        router.signal(signal.SIGTERM)
        assert router.wait(10.0) == 0, router.transcript()
        router.expect("router stopped")


def test_router_on_a_taken_port_exits_1(router: str) -> None:
    with Child.module("services.router", "--listen", router) as second:
        assert second.wait(10.0) == 1
        assert "router failed to start" in second.transcript()
