"""Fixtures for transport tests: one router subprocess on a free loopback port, and buses
that are always closed (an unclosed Zenoh session keeps the test process from exiting)."""

import uuid
from collections.abc import Callable, Iterator

import pytest
from _procs import Child, loopback_endpoint

from common.bus import Bus, ZenohSettings


@pytest.fixture(scope="session")
def router() -> Iterator[str]:
    """The endpoint of a running `python -m services.router`."""
    endpoint = loopback_endpoint()
    with Child.module("services.router", "--listen", endpoint) as child:
        child.expect("router up")
        yield endpoint


@pytest.fixture
def run_id() -> str:
    """A run id of this test's own, so tests sharing the router never see each other."""
    return f"test-{uuid.uuid4().hex[:12]}"


@pytest.fixture
def make_bus(router: str, run_id: str) -> Iterator[Callable[..., Bus]]:
    """make_bus(mode="client") opens a Bus of this test's run, connected to the router."""
    buses: list[Bus] = []

    def make(mode: str = "client") -> Bus:
        bus = Bus.open(ZenohSettings(mode=mode, connect=(router,)), run_id)
        buses.append(bus)
        return bus

    yield make
    for bus in buses:
        bus.close()
