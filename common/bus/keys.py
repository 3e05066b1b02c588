"""The key expressions of a run: every key lives under ``ifs/<run-id>/``, so two runs on one
machine never cross."""

from __future__ import annotations

import re

from common.bus import wire

ANY = "*"
_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.:+=-]{0,63}")


def validate_name(name: str, what: str = "name") -> str:
    """`name` if it is safe as one key-expression chunk: 1-64 of [A-Za-z0-9_.:+=-], not
    starting with a punctuation mark (so no '/', '*', '$', '#', '?', '@')."""
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise ValueError(f"{what} {name!r} must be 1-64 chars of [A-Za-z0-9_.:+=-]")
    return name


def _chunk(name: str, what: str) -> str:
    return name if name == ANY else validate_name(name, what)


def _role(role: str) -> str:
    if role != ANY and role not in wire.ROLES:
        raise ValueError(f"role {role!r} is not one of {wire.ROLES}")
    return role


class Keys:
    """Every key expression of one run, under `ifs/<run_id>/`. Pass `ANY` ("*") for a chunk
    to get a subscription pattern; publishing on a pattern is refused by `Bus`.

    ===========================================  ==================  =======================
    key expression                               message             how
    ===========================================  ==================  =======================
    ifs/<run>/proxy/<robot>/<task>               ProxyTrajectory     put, acked
    ifs/<run>/test/<robot>/<task>                TestTrajectory      put, acked
    ifs/<run>/weights/<source>/<target>          EmbeddingWeights    put on each version
    ifs/<run>/pairing/<source>/<target>          Pairing             put on each version
    ifs/<run>/progress/<robot>                   Progress            put per iteration
    ifs/<run>/results/<robot>                    Results             put at the end
    ifs/<run>/ack/<role>/<robot>                 Ack                 put to the sender
    ifs/<run>/latest/weights/<source>/<target>   EmbeddingWeights    queryable (late joiners)
    ifs/<run>/latest/pairing/<source>/<target>   Pairing             queryable (late joiners)
    ifs/<run>/alive/<role>/<robot>/<instance>    (none)              liveliness token
    ===========================================  ==================  =======================
    """

    def __init__(self, run_id: str) -> None:
        self.run_id = validate_name(run_id, "run id")
        self.root = f"ifs/{self.run_id}"

    def _key(self, *chunks: str) -> str:
        return "/".join((self.root, *chunks))

    def proxy(self, robot: str, task: str) -> str:
        """Proxy-skill trajectories of `robot` on `task` (ProxyTrajectory)."""
        return self._key("proxy", _chunk(robot, "robot"), _chunk(task, "task"))

    def test(self, robot: str, task: str) -> str:
        """The source's optimal test-skill trajectories (TestTrajectory)."""
        return self._key("test", _chunk(robot, "robot"), _chunk(task, "task"))

    def weights(self, source: str, target: str) -> str:
        """Each new version of f and g (EmbeddingWeights)."""
        return self._key("weights", _chunk(source, "source"), _chunk(target, "target"))

    def pairing(self, source: str, target: str) -> str:
        """Each new pairing between the robots' trajectories (Pairing)."""
        return self._key("pairing", _chunk(source, "source"), _chunk(target, "target"))

    def progress(self, robot: str) -> str:
        """Per-iteration progress of `robot` (Progress)."""
        return self._key("progress", _chunk(robot, "robot"))

    def results(self, robot: str) -> str:
        """The final summary of `robot`'s run (Results)."""
        return self._key("results", _chunk(robot, "robot"))

    def ack(self, role: str, robot: str) -> str:
        """Acks addressed to the sender (role, robot) of the acknowledged messages (Ack)."""
        return self._key("ack", _role(role), _chunk(robot, "robot"))

    def latest_weights(self, source: str, target: str) -> str:
        """Queryable answering the current EmbeddingWeights, for late joiners."""
        return self._key("latest", "weights", _chunk(source, "source"), _chunk(target, "target"))

    def latest_pairing(self, source: str, target: str) -> str:
        """Queryable answering the current Pairing, for late joiners."""
        return self._key("latest", "pairing", _chunk(source, "source"), _chunk(target, "target"))

    def alive(self, role: str, robot: str, instance: str = ANY) -> str:
        """Liveliness token of one running process (`instance`: its session's id) of
        (role, robot); one token per process, so two of the same (role, robot) stay apart."""
        return self._key("alive", _role(role), _chunk(robot, "robot"),
                         _chunk(instance, "instance"))

    def parse_alive(self, key: str) -> tuple[str, str, str] | None:
        """(role, robot, instance) from a liveliness key of this run, None if it is not one
        (another run's, another shape, or a role not in `wire.ROLES`: not a member)."""
        parts = key.split("/")
        if len(parts) != 6 or "/".join(parts[:3]) != self._key("alive"):
            return None
        if parts[3] not in wire.ROLES:
            return None
        return parts[3], parts[4], parts[5]
