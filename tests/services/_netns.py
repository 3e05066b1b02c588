"""Network namespaces for tests that put each process on a "host" of its own.

A `Netns` makes Linux network namespaces (``ip netns add``), joins them with veth pairs — either
point to point or to a bridge in a namespace that plays the LAN switch — and removes them all
on exit, even after a failure: deleting a namespace destroys its ends of the veth pairs, and the
peer ends with them. Only addresses the test gives (10.x inside these namespaces) are used; the
host's own interfaces are never touched.

    with Netns() as net:
        net.lan("lan")                                  # a bridge in namespace "lan"
        router = net.host("router", "lan", "10.77.0.1/24")
        child = Child(net.argv("router", ["-m", "services.router", "--listen", ...]))

`netns_unavailable()` says why namespaces cannot be made here (not root, no `ip`, EPERM), so a
test can skip with that reason. A child runs in a namespace through ``ip netns exec NS python
...``, which execs in place: the child's pid is the Python process's, so signals reach it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import uuid

_EXEC = ("import os, sys; "
         "os.execvp('ip', ['ip', 'netns', 'exec', sys.argv[1], sys.executable, *sys.argv[2:]])")


def _ip(*args: str) -> None:
    """Run ``ip ARGS``; fail with its stderr."""
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)
    if done.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {done.stderr.strip() or done.returncode}")


def netns_unavailable() -> str | None:
    """None if network namespaces can be made here, else why not (for a skip message)."""
    if sys.platform != "linux":
        return f"network namespaces are Linux only (this is {sys.platform})"
    if os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "the `ip` tool (iproute2) is not installed"
    probe = f"ifst-probe-{uuid.uuid4().hex[:6]}"
    try:
        _ip("netns", "add", probe)
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as exc:
        return f"cannot make a network namespace: {exc}"
    try:
        _ip("netns", "del", probe)
    except RuntimeError as exc:
        return f"cannot remove a network namespace: {exc}"
    return None


class Netns:
    """Namespaces and links made for one test, all removed by `close()` (or on leaving `with`).

    Names given to `add`, `lan`, `host` and `link` are short local names; the real namespace
    names carry a random prefix so that concurrent tests never share one."""

    def __init__(self) -> None:
        self.prefix = f"ifst-{uuid.uuid4().hex[:6]}"
        self._made: list[str] = []
        self._links = 0

    def name(self, local: str) -> str:
        """The real namespace name of ``local``."""
        return f"{self.prefix}-{local}"

    def add(self, local: str) -> str:
        """A new namespace with its loopback up; its real name."""
        ns = self.name(local)
        _ip("netns", "add", ns)
        self._made.append(ns)
        _ip("-n", ns, "link", "set", "lo", "up")
        return ns

    def lan(self, local: str) -> str:
        """A namespace holding a bridge ``br0``: the switch of one LAN."""
        ns = self.add(local)
        _ip("-n", ns, "link", "add", "br0", "type", "bridge")
        _ip("-n", ns, "link", "set", "br0", "up")
        return ns

    def host(self, local: str, lan: str, address: str) -> str:
        """A new namespace (a host) with ``address`` (CIDR) on a veth plugged into ``lan``."""
        ns = self.add(local)
        port = self._veth(ns, address, self.name(lan))
        _ip("-n", self.name(lan), "link", "set", port, "master", "br0")
        return ns

    def link(self, a: str, a_address: str, b: str, b_address: str) -> None:
        """A point-to-point veth between existing namespaces ``a`` and ``b``."""
        peer = self._veth(self.name(a), a_address, self.name(b))
        _ip("-n", self.name(b), "addr", "add", b_address, "dev", peer)

    def _veth(self, ns: str, address: str, peer_ns: str) -> str:
        """A veth pair: ``address`` on its end in ``ns``, the other end up in ``peer_ns``;
        returns the other end's name."""
        self._links += 1
        mine, peer = f"ve{self._links}", f"vp{self._links}"
        _ip("-n", ns, "link", "add", mine, "type", "veth", "peer", "name", peer,
            "netns", peer_ns)
        _ip("-n", ns, "addr", "add", address, "dev", mine)
        _ip("-n", ns, "link", "set", mine, "up")
        _ip("-n", peer_ns, "link", "set", peer, "up")
        return peer

    def argv(self, local: str, python_args: list[str]) -> list[str]:
        """Arguments for `tests.transport._procs.Child` that run ``python PYTHON_ARGS`` inside
        namespace ``local`` (through ``ip netns exec``)."""
        return ["-c", _EXEC, self.name(local), *python_args]

    def reaches(self, local: str, address: str) -> bool:
        """Whether namespace ``local`` has a route to ``address`` (a bare IP)."""
        done = subprocess.run(["ip", "-n", self.name(local), "route", "get", address],
                              capture_output=True, text=True, timeout=10)
        return done.returncode == 0

    def close(self) -> None:
        """Delete every namespace made here (and so every veth and bridge in them); go on past
        one that fails, then report the failures."""
        errors = []
        while self._made:
            ns = self._made.pop()
            try:
                _ip("netns", "del", ns)
            except RuntimeError as exc:
                errors.append(str(exc))
        if errors:
            raise RuntimeError("; ".join(errors))

    def __enter__(self) -> Netns:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
