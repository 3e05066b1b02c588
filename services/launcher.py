"""One local distributed run: a Zenoh router and the three services as child processes.

``python run_local.py`` (no mode flag) calls :func:`run_distributed`. It picks a free loopback
port and a fresh run id, starts ``python -m services.router`` and, once it is up, the source
agent, the embedding learner and the target agent connected to it as Zenoh clients, with the
run's options. It prints which services are up (their liveliness tokens) and the target's
success per iteration (its Progress messages); the target writes results.json and curve.png.

Every child runs in its own session (a terminal's Ctrl-C reaches only this process, which then
stops the children in order) and, on Linux, is sent SIGTERM by the kernel should this process
die without stopping it. A child that dies is started again (``services.supervisor``: 3 times
per child, with backoff; ``--no-restart``: fail at once). Exit codes: 0 done, 1 a child failed
(and had no restart left), 130 SIGINT, 143 SIGTERM.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import logging
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO

from common.bus import AliveEvent, Bus, ZenohSettings, wire
from common.run.experiment import RunConfig, run_config_argv
from common.run.threads import child_env
from common.run.views.files import GIF_FILE, TRACKING_FILE
from services import secure as sec
from services.supervisor import EXIT_DONE, EXIT_FAILED, RestartPolicy, Watchdog

log = logging.getLogger(__name__)
SERVICES = (("source-agent", "services.source_agent"),
            ("embedding-learner", "services.embedding_learner"),
            ("target-agent", "services.target_agent"))
Say = Callable[[str], None]


def _pdeathsig() -> Callable[[], None] | None:
    """A pre-exec hook asking Linux to SIGTERM the child when its parent dies (None
    elsewhere). libc is looked up here, in the parent: the hook itself only calls prctl."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    return lambda: prctl(1, signal.SIGTERM)  # 1 = PR_SET_PDEATHSIG


class Child:
    """One child process: its output goes line by line to a log file and to waiters."""

    def __init__(self, name: str, argv: Sequence[str], log_path: Path, env: dict[str, str]
                 ) -> None:
        self.name, self.log_path = name, log_path
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.proc = subprocess.Popen(
            [sys.executable, *argv], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True,
            preexec_fn=_pdeathsig())
        self._log: IO[str] = log_path.open("a")  # a restarted child's log goes on
        self._reader = threading.Thread(target=self._read, name=f"out {name}", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self._log.write(line)
            self._log.flush()
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def wait_line(self, prefix: str, timeout: float) -> bool:
        """Whether a line starting with ``prefix`` came within ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                line = self.lines.get(timeout=left)
            except queue.Empty:
                return False
            if line is None:
                return False
            if line.startswith(prefix):
                return True
        return False

    def tail(self, n: int = 15) -> str:
        """The last ``n`` lines of its log."""
        try:
            return "".join(self.log_path.read_text().splitlines(keepends=True)[-n:])
        except OSError:
            return ""

    def signal(self, signum: int) -> None:
        """Signal the child's whole process group (it is the group's leader)."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signum)

    def close(self) -> None:
        self._reader.join(2.0)
        self._log.close()


class Supervisor:
    """Starts children and stops every one of them: SIGTERM, a grace period, then SIGKILL."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        log_dir.mkdir(parents=True, exist_ok=True)
        self.children: dict[str, Child] = {}
        self._argv: dict[str, list[str]] = {}
        self._env = child_env()

    def start(self, name: str, argv: Sequence[str]) -> Child:
        """Start ``python argv...`` as ``name`` (its log: <log_dir>/<name>.log)."""
        child = Child(name, argv, self.log_dir / f"{name}.log", self._env)
        self.children[name] = child
        self._argv[name] = list(argv)
        return child

    def restart(self, name: str) -> int:
        """Start ``name`` again with its command line (it has exited); the new pid."""
        self.children[name].close()
        return self.start(name, self._argv[name]).proc.pid

    def tail(self, name: str, n: int = 15) -> str:
        """The last ``n`` lines of ``name``'s log."""
        return self.children[name].tail(n)

    def exited(self) -> dict[str, int]:
        """Exit codes of the children that have ended."""
        return {n: c.proc.returncode for n, c in self.children.items()
                if c.proc.poll() is not None}

    def stop(self, names: Sequence[str] | None = None, grace: float = 10.0) -> None:
        """Stop ``names`` (default all, last started first) and reap them."""
        chosen = [self.children[n] for n in (names or reversed(list(self.children)))]
        for child in chosen:
            child.signal(signal.SIGTERM)
        deadline = time.monotonic() + grace
        for child in chosen:
            try:
                child.proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                log.warning("%s ignored SIGTERM for %.0f s: killing it", child.name, grace)
                child.signal(signal.SIGKILL)
                child.proc.wait()
            child.close()


class Monitor:
    """Prints who is up and the target's progress, and acknowledges its Results."""

    def __init__(self, bus: Bus, cfg: RunConfig, say: Say) -> None:
        self.bus, self.cfg, self.say = bus, cfg, say
        self.results: list[wire.Results] = []
        bus.watch_alive(self._on_alive)
        bus.subscribe(bus.keys.progress("*"), wire.Progress, self._on_progress)
        bus.subscribe(bus.keys.results("*"), wire.Results, self._on_results)

    def _on_alive(self, event: AliveEvent) -> None:
        # Say how many are up only when another process of the same (role, robot) is.
        n = event.count
        many = f" ({n} process{'es' * (n != 1)} up)" if n != int(event.joined) else ""
        self.say(f"[{'up' if event.joined else 'down'}] {event.role} {event.robot}{many}")

    def _on_progress(self, msg: wire.Progress) -> None:
        self.say(f"[progress] {msg.robot}/{msg.task} {msg.method} iteration "
                 f"{msg.iteration + 1}/{self.cfg.iterations}: success {msg.success_rate:.2f}, "
                 f"cost {msg.mean_cost:.3g}, weights v{msg.weights_version}")

    def _on_results(self, msg: wire.Results) -> None:
        self.bus.acknowledge(msg, role="tool", robot="run_local")
        if not any(r.header.seq == msg.header.seq for r in self.results):
            self.results.append(msg)
            self.say(f"[results] {msg.header.robot}: success "
                     f"{[round(s, 2) for s in msg.success_rate]}, {msg.wall_s:.1f} s")


class _Signals:
    """SIGINT/SIGTERM recorded (not raised) so the main loop can stop children in order."""

    def __init__(self) -> None:
        self.received: int | None = None
        self.event = threading.Event()
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._handle)

    def _handle(self, signum: int, _frame: object) -> None:
        self.received = signum
        self.event.set()


@dataclasses.dataclass(frozen=True)
class LocalRun:
    """Where one local run lives: its run id, router endpoint, folders."""

    cfg: RunConfig
    run_id: str
    endpoint: str
    secure: sec.SecureFiles | None = None
    """The secured mode's files (services.secure); None: plain TCP, no access control."""

    @classmethod
    def fresh(cls, cfg: RunConfig, secure: Path | None = None) -> LocalRun:
        """A new run id and free port; with ``secure`` (a folder), TLS and its files there
        (a fresh folder per run id unless it holds the user's files)."""
        run_id = f"run-{uuid.uuid4().hex[:10]}"
        if secure is None:
            return cls(cfg, run_id, f"tcp/127.0.0.1:{_free_port()}")
        endpoint = f"tls/127.0.0.1:{_free_port()}"
        folder = secure if (secure / "router.json5").is_file() else secure / run_id
        return cls(cfg, run_id, endpoint, sec.secure_files(
            folder, endpoint, cfg.spec.source_robot, cfg.spec.target_robot))

    def service_argv(self, module: str, command: str, started: float) -> list[str]:
        role = next(name for name, mod in SERVICES if mod == module)
        argv = ["-m", module, "--connect", self.endpoint, "--zenoh-mode", "client",
                "--run-id", self.run_id, *sec.client_flags(self.secure, role),
                *run_config_argv(self.cfg)]
        if module == "services.embedding_learner":
            argv += ["--data-dir", str((self.cfg.out / "learner" / self.run_id).resolve())]
        if module == "services.target_agent":
            argv += ["--started", repr(started), "--command", command]
        return argv


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _start_all(run: LocalRun, sup: Supervisor, command: str, say: Say) -> bool:
    """Router first (waiting for its "router up"), then the services; False on failure."""
    router = sup.start("router", ["-m", "services.router", "--listen", run.endpoint,
                                  *sec.router_flags(run.secure)])
    if not router.wait_line("router up", 30):
        say(f"router failed to start:\n{router.tail()}")
        return False
    say(f"started router pid {router.proc.pid}")
    started = time.time()
    for name, module in SERVICES:
        child = sup.start(name, run.service_argv(module, command, started))
        say(f"started {name} pid {child.proc.pid}")
    return True


def _watch(sup: Supervisor, signals: _Signals, say: Say, policy: RestartPolicy) -> int:
    """Wait for the target to finish, a child to fail past its restarts, or a signal,
    restarting children that die on ``policy``'s schedule; the exit code."""
    watchdog = Watchdog(sup, policy, say)
    while not signals.event.wait(0.2):
        code = watchdog.check()
        if code is not None:
            return code
    assert signals.received is not None
    say(f"{signal.Signals(signals.received).name}: stopping every process")
    return 128 + signals.received


def run_distributed(cfg: RunConfig, command: str, say: Say = print,
                    restart: RestartPolicy | None = None,
                    secure: Path | None = None) -> int:
    """Run the experiment ``cfg`` as separate processes on this machine, restarting a child
    that dies on ``restart``'s schedule (default ``RestartPolicy()``; ``NO_RESTART``: fail at
    the first death); the exit code. With ``secure`` (a folder), over TLS with a user per role
    and the router's access control."""
    signals = _Signals()
    run = LocalRun.fresh(cfg, secure)
    sup = Supervisor(cfg.out / "logs" / run.run_id)
    say(f"run {run.run_id}: router on {run.endpoint}, logs in {sup.log_dir}")
    say(f"secured: TLS, a user per role, router access control; files in {run.secure.folder}"
        if run.secure else "not secured: any process on this machine can connect to the "
        "router and inject messages (run_local.py --secure: docs/services.md)")
    say(f"started run_local pid {os.getpid()}")
    try:
        if not _start_all(run, sup, command, say):
            return EXIT_FAILED
        settings = ZenohSettings(mode="client", connect=(run.endpoint,), config_file=None
                                 if run.secure is None else str(run.secure.client_config("tool")))
        with Bus.open(settings, run.run_id) as bus:
            Monitor(bus, cfg, say)
            code = _watch(sup, signals, say, restart or RestartPolicy())
    finally:
        sup.stop()
    if code == EXIT_DONE:
        shown = [str(cfg.out / f) for f in ("results.json", "curve.png", GIF_FILE, TRACKING_FILE)
                 if (cfg.out / f).is_file()]
        say("done: " + ", ".join(shown))
    return code
