"""The bus: the one package that talks to Zenoh (sessions, keys, messages on the wire).

Services never import zenoh themselves. They build a `Bus` from command-line settings, publish
`common.bus.wire` messages on keys from `Keys`, and receive decoded, validated messages from a queue
or a handler that runs on a worker thread (Zenoh callbacks only decode and enqueue, so a slow
consumer never stalls the network). Usage::

    parser = argparse.ArgumentParser(); add_zenoh_args(parser); ns = parser.parse_args()
    with Bus.open(settings_from_args(ns), ns.run_id) as bus:
        bus.declare_alive("embedding-learner", "3link-4link")
        sub = bus.subscribe(bus.keys.proxy("*", "*"), wire.ProxyTrajectory)
        bus.serve_latest(bus.keys.latest_weights("3link", "4link"), lambda: current_weights)
        msg = sub.get(timeout=5.0)          # queue.Empty if nothing came
        bus.acknowledge(msg, role="embedding-learner", robot="3link-4link")

Delivery: publishers use reliable links and `CongestionControl.BLOCK`; where a message must
arrive even if its sender exits right after `put`, send it with `ReliableSender`, which
re-sends until the receiver's `Ack` comes back.

Modules: :mod:`~common.bus.wire` (the message schema and its msgpack codec, no Zenoh),
:mod:`~common.bus.settings` (opening a session), :mod:`~common.bus.keys` (key expressions),
:mod:`~common.bus.session` (:class:`Bus`), :mod:`~common.bus.subscription`,
:mod:`~common.bus.presence` (liveliness), :mod:`~common.bus.reliable` (acknowledged sending),
:mod:`~common.bus.security` (the secured mode's CA, certificates, credentials and configs).
It imports nothing of the maths or the run layer.
"""

from common.bus.keys import ANY, Keys, validate_name
from common.bus.presence import AliveEvent, Presence
from common.bus.reliable import ReliableSender
from common.bus.session import Bus
from common.bus.settings import (
    DEFAULT_LISTEN,
    DEFAULT_RUN_ID,
    MODES,
    NO_RETRY,
    SESSION_RETRY,
    Retry,
    ZenohSettings,
    add_zenoh_args,
    open_session,
    retry_from_args,
    settings_from_args,
)
from common.bus.subscription import Subscription

__all__ = ["ANY", "DEFAULT_LISTEN", "DEFAULT_RUN_ID", "MODES", "NO_RETRY", "SESSION_RETRY",
           "AliveEvent", "Bus", "Keys", "Presence", "ReliableSender", "Retry", "Subscription",
           "ZenohSettings", "add_zenoh_args", "open_session", "retry_from_args",
           "settings_from_args", "validate_name"]
