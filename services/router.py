"""A Zenoh router: an ordinary Zenoh session in router mode that routes between clients and
peers, e.g. on a machine that the services of several hosts connect to.

    python -m services.router --listen tcp/127.0.0.1:7447 [--connect ENDPOINT] [--config FILE]

It prints one line "router up ..." once listening, and runs until SIGINT or SIGTERM, when it
closes its session and exits 0.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from common.bus import ZenohSettings, open_session

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The router's flags: where to listen, optional routers to connect to, a config file."""
    parser = argparse.ArgumentParser(prog="python -m services.router", description=__doc__)
    parser.add_argument(
        "--listen",
        action="append",
        default=None,
        metavar="ENDPOINT",
        help=f"endpoint to listen on (repeatable; default {DEFAULT_LISTEN})",
    )
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="another router to connect to (repeatable)",
    )
    parser.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="Zenoh JSON5 config file; --listen/--connect override it",
    )
    return parser.parse_args(argv)


def settings_for(ns: argparse.Namespace) -> ZenohSettings:
    """Router-mode settings; without a file, listen on the default loopback endpoint."""
    listen = ns.listen or (None if ns.config else [DEFAULT_LISTEN])
    return ZenohSettings(
        mode="router",
        connect=tuple(ns.connect),
        listen=tuple(listen) if listen else None,
        config_file=ns.config,
    )


def main(argv: list[str] | None = None) -> int:
    """Run the router until SIGINT/SIGTERM; 0 on a clean stop, 1 if it cannot start."""
    ns = parse_args(argv)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    settings = settings_for(ns)
    try:
        session = open_session(settings)
    except (RuntimeError, ValueError) as exc:
        print(f"router failed to start: {exc}", file=sys.stderr, flush=True)
        return 1
    with session:
        where = ", ".join(settings.listen or ("the config file's endpoints",))
        print(f"router up: zid {session.zid()} listening on {where}", flush=True)
        while not stop.wait(0.5):
            pass
    print("router stopped", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
