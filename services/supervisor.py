"""Restarting what died: the policy ``run_local.py`` follows when one of its children ends.

A child that exits (a crash, a SIGKILL, a failed start) before the target is done is started
again with the same command line, after a wait that doubles with each restart of that child
(``RestartPolicy``: 0.5 s, 1 s, 2 s, ... up to 8 s), at most ``max_restarts`` times per child;
only when a child has used up its restarts does the run fail. The router comes back on the
same port, so the services' Zenoh clients reconnect to it by themselves (measured: a client
delivers again within about 0.6 s of the router listening again); a service whose session could
not open meanwhile retries (``common.bus.settings.SESSION_RETRY``). The target exiting 0 ends
the run (done).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

EXIT_DONE, EXIT_FAILED = 0, 1
DONE_CHILD = "target-agent"


@dataclass(frozen=True)
class RestartPolicy:
    """How often and how soon a dead child is started again."""

    max_restarts: int = 3
    """Restarts per child; the next death after them fails the run."""
    first_wait_s: float = 0.5
    """The wait before a child's first restart; doubled for each further one."""
    max_wait_s: float = 8.0
    """The longest wait before a restart."""

    def __post_init__(self) -> None:
        if self.max_restarts < 0 or self.first_wait_s < 0 or self.max_wait_s < 0:
            raise ValueError(f"restart policy {self} has a negative field")

    def wait_s(self, restart: int) -> float:
        """The wait before restart number ``restart`` (1-based) of one child."""
        return min(self.first_wait_s * 2 ** (restart - 1), self.max_wait_s)


NO_RESTART = RestartPolicy(max_restarts=0)


class Children(Protocol):
    """What the watchdog needs of the launcher's Supervisor."""

    def exited(self) -> dict[str, int]: ...

    def restart(self, name: str) -> int: ...

    def tail(self, name: str, n: int = 15) -> str: ...


class Watchdog:
    """Called every few tenths of a second by the launcher: restarts children that died (on
    ``policy``'s schedule), says so, and tells when the run is over (done, or failed when a
    child has no restart left)."""

    def __init__(self, children: Children, policy: RestartPolicy,
                 say: Callable[[str], None]) -> None:
        self.children, self.policy, self.say = children, policy, say
        self.restarts: dict[str, int] = {}
        self._due: dict[str, float] = {}

    def check(self, now: float | None = None) -> int | None:
        """The run's exit code once it is over, else None (restarting what is due)."""
        now = time.monotonic() if now is None else now
        exited = self.children.exited()
        if exited.get(DONE_CHILD) == 0:
            return EXIT_DONE
        for name, code in exited.items():
            if name in self._due:
                continue
            n = self.restarts.get(name, 0) + 1
            if n > self.policy.max_restarts:
                used = (f" after {self.policy.max_restarts} restarts"
                        if self.policy.max_restarts else "")
                self.say(f"{name} exited with {code}{used}; its log ends:\n"
                         f"{self.children.tail(name)}")
                return EXIT_FAILED
            self.restarts[name] = n
            wait = self.policy.wait_s(n)
            self._due[name] = now + wait
            self.say(f"{name} exited with {code}: restarting it in {wait:.1f} s "
                     f"(restart {n}/{self.policy.max_restarts}); its log ends:\n"
                     f"{self.children.tail(name, 5)}")
        for name, at in sorted(self._due.items()):
            if now >= at:
                del self._due[name]
                pid = self.children.restart(name)
                self.say(f"restarted {name} pid {pid} "
                         f"(restart {self.restarts[name]}/{self.policy.max_restarts})")
        return None
