"""The restart policy and the session-open schedule, as pure logic (the real faults are in
test_faults.py)."""

from __future__ import annotations

from common.bus import SESSION_RETRY, Retry
from services.supervisor import EXIT_DONE, EXIT_FAILED, NO_RESTART, RestartPolicy, Watchdog


class Children:
    """The launcher's Supervisor as the watchdog sees it: exit codes, restart, log tail."""

    def __init__(self) -> None:
        self.codes: dict[str, int] = {}
        self.restarted: list[str] = []

    def exited(self) -> dict[str, int]:
        return dict(self.codes)

    def restart(self, name: str) -> int:
        self.codes.pop(name)
        self.restarted.append(name)
        return 1000 + len(self.restarted)

    def tail(self, name: str, n: int = 15) -> str:
        return f"{name} log\n"


def test_schedules() -> None:
    assert SESSION_RETRY.waits()[:7] == [0.2, 0.4, 0.8, 1.6, 3.2, 5.0, 5.0]
    assert sum(SESSION_RETRY.waits()) <= SESSION_RETRY.total_s
    assert Retry(total_s=0).waits() == []
    assert [RestartPolicy().wait_s(n) for n in (1, 2, 3, 4, 5, 6)] == [0.5, 1, 2, 4, 8, 8]


def test_watchdog_restarts_with_backoff_then_fails() -> None:
    kids, said = Children(), []
    dog = Watchdog(kids, RestartPolicy(max_restarts=2), said.append)
    kids.codes["router"] = -9
    assert dog.check(now=0.0) is None and kids.restarted == []  # waits 0.5 s first
    assert dog.check(now=0.6) is None and kids.restarted == ["router"]
    kids.codes["router"] = -9
    assert dog.check(now=1.0) is None
    assert dog.check(now=1.9) is None and kids.restarted == ["router"]  # 1 s this time
    assert dog.check(now=2.1) is None and kids.restarted == ["router", "router"]
    kids.codes["router"] = 1
    assert dog.check(now=3.0) == EXIT_FAILED
    assert "after 2 restarts" in said[-1] and "restarted router pid 1002 (restart 2/2)" in said


def test_watchdog_done_and_no_restart() -> None:
    kids = Children()
    kids.codes["target-agent"] = 0
    assert Watchdog(kids, RestartPolicy(), print).check(now=0.0) == EXIT_DONE
    kids.codes = {"source-agent": -9}
    assert Watchdog(kids, NO_RESTART, lambda _m: None).check(now=0.0) == EXIT_FAILED
