"""The secured mode from the command line: make a run's CA, certificates, credentials and Zenoh
configs (:mod:`common.bus.security`), and say how to start each process with them.

    python -m services.secure DIR [--listen tls/127.0.0.1:7447] [--host NAME] \\
        [--source-robot arm3] [--target-robot arm4]

Then ``python -m services.router --config DIR/router.json5`` and each service with
``--zenoh-config DIR/<user>.json5`` (users: source, learner, target, tool). ``run_local.py
--secure`` does all of it for one local run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from common.bus.security import DEFAULT_HOSTS, USERS, SecureFiles, generate

MODULES = {"source-agent": "services.source_agent", "embedding-learner":
           "services.embedding_learner", "target-agent": "services.target_agent"}


def secure_files(folder: Path, endpoint: str, source: str, target: str) -> SecureFiles:
    """The files of a secured local run in ``folder``: the user's own if ``folder`` already
    holds a router.json5 and every role's config, else fresh ones for ``endpoint``."""
    files = SecureFiles(Path(folder).resolve())
    if files.router_config.is_file() and all(
            files.client_config(u).is_file() for u in USERS.values()):
        return files
    return generate(folder, source=source, target=target, listen=(endpoint,))


def router_flags(files: SecureFiles | None) -> list[str]:
    """The router's extra flags in secured mode (none in plain mode)."""
    return [] if files is None else ["--config", str(files.router_config)]


def client_flags(files: SecureFiles | None, role: str) -> list[str]:
    """A service's (or the tool's) extra flags in secured mode: its role's config."""
    return [] if files is None else ["--zenoh-config", str(files.client_config(role))]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m services.secure", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", type=Path, help="where to write the files (made 0700)")
    parser.add_argument("--listen", action="append", default=None, metavar="ENDPOINT",
                        help="the router's tls/ endpoint (repeatable; default "
                             "tls/127.0.0.1:7447); the clients connect to the first")
    parser.add_argument("--host", action="append", default=None, metavar="NAME",
                        help="a DNS name or IP the router's certificate is valid for "
                             f"(repeatable; default {' '.join(DEFAULT_HOSTS)})")
    parser.add_argument("--source-robot", default="*",
                        help="the robot the source may speak for (default any)")
    parser.add_argument("--target-robot", default="*",
                        help="the robot the target may speak for (default any)")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Write the files and print the commands that use them; 2 on bad input."""
    ns = parse_args(argv)
    listen = tuple(ns.listen or ("tls/127.0.0.1:7447",))
    try:
        files = generate(ns.folder, source=ns.source_robot, target=ns.target_robot,
                         listen=listen, hosts=tuple(ns.host or DEFAULT_HOSTS))
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"services.secure: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {files.folder}: ca.pem, router.json5, credentials.txt, "
          + ", ".join(f"{u}.json5" for u in USERS.values()))
    print(f"python -m services.router --config {files.router_config}")
    for role, module in MODULES.items():
        print(f"python -m {module} --zenoh-config {files.client_config(role)} --run-id RUN")
    return 0


if __name__ == "__main__":
    sys.exit(main())
