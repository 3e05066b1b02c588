"""How to open a Zenoh session: the settings every service takes from its command line."""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import zenoh

from common.bus.keys import validate_name

log = logging.getLogger(__name__)

MODES = ("peer", "client", "router")
DEFAULT_LISTEN = ("tcp/127.0.0.1:0",)
DEFAULT_RUN_ID = "local"


@dataclass(frozen=True)
class ZenohSettings:
    """How to open a Zenoh session. A `None` field is left to the config file if one is given,
    else takes the safe default: peer mode, listening on 127.0.0.1 only, no multicast scouting
    (processes find each other through explicit `connect` endpoints or a router)."""

    mode: str | None = None
    """"peer", "client" or "router"; None: the file's, else "peer"."""
    connect: tuple[str, ...] = ()
    """Endpoints to connect to, e.g. "tcp/127.0.0.1:7447" (a router or a listening peer)."""
    listen: tuple[str, ...] | None = None
    """Endpoints to listen on; None: the file's, else 127.0.0.1 on a free port (not clients)."""
    config_file: str | None = None
    """A Zenoh JSON5 config file to start from; the fields above override it."""
    multicast_scouting: bool | None = None
    """None: the file's, else off."""

    def __post_init__(self) -> None:
        if self.mode is not None and self.mode not in MODES:
            raise ValueError(f"zenoh mode {self.mode!r} is not one of {MODES}")
        for endpoint in (*self.connect, *(self.listen or ())):
            if not isinstance(endpoint, str) or "/" not in endpoint:
                raise ValueError(f"endpoint {endpoint!r} is not like 'tcp/127.0.0.1:7447'")

    def overrides(self) -> dict[str, Any]:
        """The config entries these settings write over the file (or Zenoh's defaults)."""
        from_file = self.config_file is not None
        out: dict[str, Any] = {}
        if self.mode is not None or not from_file:
            out["mode"] = self.mode or "peer"
        if self.connect:
            out["connect/endpoints"] = list(self.connect)
        if self.listen is not None:
            out["listen/endpoints"] = list(self.listen)
        elif not from_file and out["mode"] != "client":
            out["listen/endpoints"] = list(DEFAULT_LISTEN)
        if self.multicast_scouting is not None or not from_file:
            out["scouting/multicast/enabled"] = bool(self.multicast_scouting)
        return out

    def to_config(self) -> zenoh.Config:
        """A zenoh.Config: the file (if any) with `overrides()` inserted."""
        config = zenoh.Config.from_file(self.config_file) if self.config_file else zenoh.Config()
        for key, value in self.overrides().items():
            config.insert_json5(key, json.dumps(value))
        return config


def _endpoints(values: Iterable[str]) -> tuple[str, ...]:
    """Flatten repeated and comma-separated endpoint flags."""
    return tuple(e.strip() for v in values for e in v.split(",") if e.strip())


def add_zenoh_args(parser: argparse.ArgumentParser) -> None:
    """Add the flags every service shares: --connect, --listen, --zenoh-mode, --zenoh-config,
    --run-id."""
    group = parser.add_argument_group("zenoh")
    group.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    group.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to listen on (repeatable; default tcp/127.0.0.1:0)",
    )
    group.add_argument(
        "--zenoh-mode",
        choices=MODES,
        default=None,
        help="session mode (default: peer, or the config file's)",
    )
    group.add_argument(
        "--zenoh-config",
        default=None,
        metavar="FILE",
        help="Zenoh JSON5 config file; the flags above override it",
    )
    group.add_argument(
        "--open-retry-s",
        type=float,
        default=SESSION_RETRY.total_s,
        metavar="SECONDS",
        help="keep trying to open the Zenoh session this long, waiting 0.2 s doubling to 5 s "
             f"between tries (default {SESSION_RETRY.total_s:g}; 0: try once)",
    )
    group.add_argument(
        "--run-id",
        default=DEFAULT_RUN_ID,
        type=_run_id_arg,
        help=f"run namespace: keys live under ifs/<run-id>/ (default {DEFAULT_RUN_ID})",
    )


def _run_id_arg(text: str) -> str:
    try:
        return validate_name(text, "run id")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def settings_from_args(ns: argparse.Namespace) -> ZenohSettings:
    """ZenohSettings from flags added by `add_zenoh_args`."""
    return ZenohSettings(
        mode=ns.zenoh_mode,
        connect=_endpoints(ns.connect),
        listen=_endpoints(ns.listen) or None,
        config_file=ns.zenoh_config,
    )


@dataclass(frozen=True)
class Retry:
    """How long to keep trying to open a session: the first wait `first_s`, doubled after
    each failed try up to `max_s`, until `total_s` have passed since the first try (then the
    last error is raised). The default waits 0.2, 0.4, 0.8, 1.6, 3.2, 5, 5, ... s for 120 s:
    long enough to ride out a router restarted by a supervisor or by hand."""

    first_s: float = 0.2
    max_s: float = 5.0
    total_s: float = 120.0

    def waits(self) -> list[float]:
        """The waits between tries, in order (their sum stays within `total_s`)."""
        out, wait, spent = [], self.first_s, 0.0
        while spent + wait <= self.total_s and wait > 0:
            out.append(wait)
            spent += wait
            wait = min(wait * 2, self.max_s)
        return out


NO_RETRY = Retry(total_s=0.0)
SESSION_RETRY = Retry()


def retry_from_args(ns: argparse.Namespace) -> Retry:
    """The session-open schedule from `--open-retry-s` (added by `add_zenoh_args`)."""
    return Retry(total_s=max(0.0, float(getattr(ns, "open_retry_s", SESSION_RETRY.total_s))))


def open_session(settings: ZenohSettings, retry: Retry = NO_RETRY) -> zenoh.Session:
    """Open a Zenoh session, trying again on `retry`'s schedule (a client finding no router
    raises at once: zenoh.open does not wait), logging each failed try; the last failure
    (bad config, no router reachable) says which settings. A config that cannot be read is
    not retried."""
    config = settings.to_config()
    waits = retry.waits()
    for attempt in range(len(waits) + 1):
        try:
            return zenoh.open(config)
        except zenoh.ZError as exc:
            if attempt == len(waits):
                raise RuntimeError(f"cannot open a Zenoh session with {settings} after "
                                   f"{attempt + 1} tries: {exc}") from exc
            log.warning("cannot open a Zenoh session (try %d/%d: %s); next try in %.1f s",
                        attempt + 1, len(waits) + 1, exc, waits[attempt])
            time.sleep(waits[attempt])
    raise AssertionError("unreachable")
