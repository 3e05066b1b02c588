"""Fuzz a live run: N malformed messages on every key of a run, and the run goes on unchanged.

    python benchmarks/fuzz.py [--messages 10000] [--seed 0]

Starts a router and the three services on loopback with a tiny button run (its skills learned
first into a temporary cache), and, while the run goes on, puts ``--messages`` payloads drawn
from a seeded generator on the run's keys (proxy and test trajectories, weights, pairings,
progress, results, acks): random bytes, truncated msgpack, maps of an unknown kind or of
another schema version, wrong field types, non-finite arrays, shapes far too large, deep
nesting, large payloads. It prints how many of each kind were sent, each service's count of
refused messages (its last log line), and whether the run's success curve and costs equal the
in-process run's. Exit status 0 when the run finished unchanged.
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from common.run.threads import limit_threads  # noqa: E402

limit_threads()  # before numpy and torch load: as the services run, so the curves compare

import msgpack  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from common.bus import Bus, ZenohSettings, wire  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.inproc import run_inproc  # noqa: E402
from common.run.pipeline import proxy_skills, source_test_skill  # noqa: E402
from common.run.results import load_results  # noqa: E402
from services.launcher import run_config_argv  # noqa: E402
from tests.transport._procs import Child, loopback_endpoint  # noqa: E402

TINY = dict(T=20, samples=2, skill_iterations=1, iterations=4, embedding_epochs=2)
Maker = Callable[[np.random.Generator], bytes]


def _header(rng: np.random.Generator) -> dict:
    return {"run_id": "fuzz", "role": "source-agent", "robot": "arm3",
            "seq": int(rng.integers(0, 1 << 30))}


def _array(data: bytes, shape: list[int], dtype: str = "float64") -> dict:
    return {"dtype": dtype, "shape": shape, "data": data}


def _message(kind: str, rng: np.random.Generator, **fields: object) -> bytes:
    return msgpack.packb({"kind": kind, "schema_version": wire.SCHEMA_VERSION,
                          "header": _header(rng), **fields}, use_bin_type=True)


def _nested(depth: int) -> bytes:
    """``depth`` one-element arrays inside each other, as msgpack bytes (written by hand: the
    packer itself refuses such depth)."""
    return b"\x91" * depth + b"\x00"


MAKERS: dict[str, Maker] = {
    "random bytes": lambda r: r.bytes(int(r.integers(1, 512))),
    "truncated msgpack": lambda r: _message("proxy_trajectory", r, states=_array(
        np.zeros((20, 6)).tobytes(), [20, 6]))[: int(r.integers(1, 40))],
    "unknown kind": lambda r: _message("launch_missiles", r),
    "other schema version": lambda r: msgpack.packb(
        {"kind": "progress", "schema_version": wire.SCHEMA_VERSION + int(r.integers(1, 9)),
         "header": _header(r)}, use_bin_type=True),
    "wrong field types": lambda r: _message("progress", r, iteration="seven",
                                            success_rate=[1, 2], cost=None),
    "non-finite array": lambda r: _message("proxy_trajectory", r, robot="arm3", task="reach",
                                           condition=0, sample=0, trajectory_id="x",
                                           states=_array(np.full((20, 6), np.nan).tobytes(),
                                                         [20, 6]), actions=None),
    "huge shape": lambda r: _message("proxy_trajectory", r, states=_array(
        b"\0" * 64, [1 << 24, 1 << 24])),
    "deep nesting": lambda r: _nested(int(r.integers(1_000, 1_000_000))),
    "large payload": lambda r: _message("progress", r, junk=r.bytes(1 << 20)),
    "not a map": lambda r: msgpack.packb([1, 2, 3]),
}


def payloads(n: int, seed: int) -> Iterator[tuple[str, bytes]]:
    """``n`` (kind, payload) pairs, the kinds drawn evenly, from ``seed``; large payloads
    are one in a hundred (they are slow to send, not harder to refuse)."""
    rng = np.random.default_rng(seed)
    kinds = [k for k in MAKERS if k != "large payload"]
    for i in range(n):
        kind = "large payload" if i % 100 == 99 else kinds[int(rng.integers(len(kinds)))]
        yield kind, MAKERS[kind](rng)


def fuzz_keys(bus: Bus) -> list[str]:
    """Keys the services of the button run listen on: the learner proxy trajectories, the
    source results and its acks, the target test demos, weights and its acks (the target
    listens for acks only from its first send on, so those sent before reach nobody)."""
    k = bus.keys
    return [k.proxy("arm3", "reach"), k.proxy("arm4", "push"), k.results("arm4"),
            k.ack("source-agent", "arm3"), k.test("arm3", "button"), k.weights("arm3", "arm4"),
            k.ack("target-agent", "arm4")]


def tiny_config(root: Path) -> RunConfig:
    """The tiny button run, its skills learned into ``root/cache``."""
    cfg = RunConfig(**TINY, cache=root / "cache", out=root / "reference")
    for robot in (cfg.spec.source_robot, cfg.spec.target_robot):
        proxy_skills(cfg, robot)
    source_test_skill(cfg)
    return cfg


def refused_counts(children: dict[str, Child]) -> dict[str, int | None]:
    """Each service's ``refused N messages in all`` (None where it printed none)."""
    out: dict[str, int | None] = {}
    for name, child in children.items():
        found = [m for line in child.output if (m := re.search(r"refused (\d+) messages", line))]
        out[name] = int(found[-1].group(1)) if found else None
    return out


def _start(module: str, flags: list[str], up: str) -> Child:
    child = Child.module(module, *flags)
    child.expect(up, timeout=120)
    return child


def fuzz_run(cfg: RunConfig, messages: int, seed: int) -> tuple[Counter, dict, float, list[str]]:
    """Run ``cfg`` distributed while fuzzing it; (sent per kind, refused per service, put s,
    the keys fuzzed below the run's root).
    The services are up before the first put (so every message meets its subscribers); the
    target ends by itself, the source and learner are stopped after it (SIGTERM)."""
    router, run_id = loopback_endpoint(), f"fuzz{seed}"
    flags = ["--connect", router, "--zenoh-mode", "client", "--run-id", run_id,
             *run_config_argv(cfg)]
    sent: Counter = Counter()
    children: dict[str, Child] = {}
    with Child.module("services.router", "--listen", router) as r:
        r.expect("router up", timeout=30)
        try:
            children["embedding-learner"] = _start(
                "services.embedding_learner", [*flags, "--data-dir", str(cfg.out / "learner")],
                "embedding-learner up")
            children["source-agent"] = _start("services.source_agent", flags, "source-agent up")
            children["target-agent"] = _start("services.target_agent", flags, "target-agent up")
            with Bus.open(ZenohSettings(mode="client", connect=(router,)), run_id) as bus:
                keys = fuzz_keys(bus)
                names = [key.removeprefix(bus.keys.root + "/") for key in keys]
                start = time.perf_counter()
                for i, (kind, payload) in enumerate(payloads(messages, seed)):
                    bus.publish_bytes(keys[i % len(keys)], payload)
                    sent[kind] += 1
                put_s = time.perf_counter() - start
            children["target-agent"].wait(timeout=600)
            for name in ("source-agent", "embedding-learner"):
                children[name].signal(signal.SIGTERM)
                children[name].wait(timeout=60)
        finally:
            for child in children.values():
                child.close()
    return sent, refused_counts(children), put_s, names


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--messages", type=int, default=10_000, metavar="N",
                   help="malformed messages to send (default 10000)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the generator and of the run (default 0)")
    ns = p.parse_args(argv)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        cfg = replace(tiny_config(Path(tmp)), seed=ns.seed)
        reference = run_inproc(cfg)
        fuzzed_cfg = replace(cfg, out=Path(tmp) / "fuzzed")
        sent, refused, put_s, names = fuzz_run(fuzzed_cfg, ns.messages, ns.seed)
        result = load_results(fuzzed_cfg.out / "results.json")
    print(f"sent {sum(sent.values())} malformed messages in {put_s:.1f} s:")
    for kind, n in sorted(sent.items()):
        print(f"  {kind:22s} {n}")
    print(f"on {len(names)} keys, {sum(sent.values()) // len(names)} or so each: "
          + ", ".join(names))
    print("refused, per service (each hears only the keys it listens on):")
    for name, n in refused.items():
        print(f"  {name:18s} {n}")
    same = (result.success_rate == reference.success_rate
            and result.extra.get("cost") == reference.extra.get("cost"))
    print(f"run finished; success curve and costs equal to the in-process run's: {same}")
    if not same:
        print(f"  in-process {reference.success_rate} {reference.extra.get('cost')}")
        print(f"  fuzzed     {result.success_rate} {result.extra.get('cost')}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
