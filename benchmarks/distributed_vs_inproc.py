"""Distributed (router + three services) against in-process, on the same experiment and seed.

    python benchmarks/distributed_vs_inproc.py [--quick] [--out runs/bench-dist] [--warm] \
        [--working-tree]

Runs ``python run_local.py --inproc`` and ``python run_local.py`` one after the other with the
same options, each with a fresh skill cache (so both learn every skill; ``--warm`` shares one
cache learned beforehand, timing only the transfer), and prints: wall time of each and their
ratio, both success curves (and a PNG of them side by side), peak resident memory of every
process and in total (VmHWM from /proc, polled), and the latency of one weights broadcast on
loopback (publish → decoded at a subscriber, through a router; p50 and p99 over many sends).
Both runs use a snapshot of the committed tree (``git archive HEAD``), so edits made in the
working tree while the benchmark runs cannot make the two runs differ (``--working-tree``: run
the files as they are).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from common.bus import (  # noqa: E402
    Bus,
    ZenohSettings,
    wire,  # noqa: E402
)
from common.run.results import load_results, plot_curves  # noqa: E402

QUICK = ["--T", "50", "--samples", "3", "--skill-iterations", "3", "--iterations", "4",
         "--embedding-epochs", "30"]
PID_LINE = re.compile(r"started (\S+) pid (\d+)")


def _vm_hwm_mib(pid: int) -> float | None:
    """Peak resident memory of a live process in MiB (None once it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def snapshot(dest: Path) -> Path:
    """The committed tree (HEAD) unpacked into ``dest``."""
    dest.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD"], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


class Run:
    """One ``run_local.py`` invocation, timed, with the peak memory of each of its processes."""

    def __init__(self, name: str, argv: list[str], tree: Path = ROOT) -> None:
        self.name, self.argv, self.tree = name, argv, tree
        self.pids: dict[str, int] = {}
        self.peak_mib: dict[str, float] = {}
        self.lines: list[str] = []

    def _poll(self, proc: subprocess.Popen) -> None:
        while proc.poll() is None:
            for role, pid in list(self.pids.items()):
                mib = _vm_hwm_mib(pid)
                if mib is not None:
                    self.peak_mib[role] = max(mib, self.peak_mib.get(role, 0.0))
            time.sleep(0.1)

    def run(self) -> float:
        """Run to the end; the wall time in seconds."""
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "run_local.py", *self.argv], cwd=self.tree,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.pids["run_local"] = proc.pid
        poller = threading.Thread(target=self._poll, args=(proc,), daemon=True)
        poller.start()
        assert proc.stdout is not None
        for line in proc.stdout:
            self.lines.append(line)
            if m := PID_LINE.search(line):
                self.pids[m.group(1)] = int(m.group(2))
        code = proc.wait()
        wall = time.perf_counter() - t0
        poller.join()
        if code != 0:
            raise SystemExit(f"{self.name} failed ({code}):\n{''.join(self.lines[-30:])}")
        return wall


def weights_latency(weights: wire.EmbeddingWeights, n: int = 300) -> dict[str, float]:
    """Publish ``weights`` ``n`` times through a router on loopback; latency percentiles (ms)
    from put to a decoded message at a subscriber in another session."""
    from tests.transport._procs import Child, loopback_endpoint

    endpoint = loopback_endpoint()
    with Child.module("services.router", "--listen", endpoint) as router:
        router.expect("router up", timeout=60)
        settings = ZenohSettings(mode="client", connect=(endpoint,))
        with Bus.open(settings, "bench") as pub, Bus.open(settings, "bench") as sub:
            key = pub.keys.weights(weights.source_robot, weights.target_robot)
            inbox = sub.subscribe(key, wire.EmbeddingWeights)
            pub.wait_matched(key, 10)
            lat = []
            for i in range(n):
                msg = replace(weights, version=i, header=pub.header("embedding-learner", "b"))
                t0 = time.perf_counter()
                pub.publish(key, msg)
                inbox.get(timeout=10)
                lat.append((time.perf_counter() - t0) * 1000)
    size = len(wire.encode(weights))
    return {"p50_ms": float(np.percentile(lat, 50)), "p99_ms": float(np.percentile(lat, 99)),
            "bytes": size, "n": n}


def _learned_weights(out: Path) -> wire.EmbeddingWeights:
    path = next((out / "learner").rglob("*.weights.msgpack"))
    return wire.decode(path.read_bytes(), wire.EmbeddingWeights)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="small settings (minutes)")
    parser.add_argument("--warm", action="store_true", help="share a pre-learned skill cache")
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "bench-dist")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--working-tree", action="store_true",
                        help="run the working tree's files instead of a snapshot of HEAD")
    ns = parser.parse_args()
    ns.out = ns.out.resolve()
    shutil.rmtree(ns.out, ignore_errors=True)
    tree = ROOT if ns.working_tree else snapshot(ns.out / "src")
    opts = [*(QUICK if ns.quick else []), "--seed", str(ns.seed)]
    if ns.warm:
        Run("warm-up", [*opts, "--inproc", "--iterations", "1", "--out", str(ns.out / "warm"),
                        "--cache", str(ns.out / "cache")], tree).run()

    def cache(name: str) -> str:
        return str(ns.out / ("cache" if ns.warm else f"cache-{name}"))

    runs = {"inproc": Run("inproc", [*opts, "--inproc", "--out", str(ns.out / "inproc"),
                                     "--cache", cache("inproc")], tree),
            "distributed": Run("distributed", [*opts, "--out", str(ns.out / "distributed"),
                                               "--cache", cache("distributed")], tree)}
    wall = {name: run.run() for name, run in runs.items()}
    curves = {name: load_results(ns.out / name / "results.json").success_rate for name in runs}
    plot_curves(curves, ns.out / "curves.png", title="distributed vs in-process")
    latency = weights_latency(_learned_weights(ns.out / "distributed"))
    report = {"options": opts, "warm": ns.warm, "wall_s": wall,
              "ratio": wall["distributed"] / wall["inproc"], "success": curves,
              "peak_rss_mib": {n: r.peak_mib for n, r in runs.items()},
              "peak_rss_total_mib": {n: sum(r.peak_mib.values()) for n, r in runs.items()},
              "weights_latency": latency}
    (ns.out / "benchmark.json").write_text(json.dumps(report, indent=2) + "\n")
    _print(report, ns.out)
    return 0


def _print(r: dict, out: Path) -> None:
    print(f"options: {' '.join(r['options'])}{' (warm cache)' if r['warm'] else ''}")
    for name, s in r["wall_s"].items():
        print(f"wall {name:12s} {s:8.1f} s   success {[round(x, 2) for x in r['success'][name]]}")
    print(f"ratio distributed / inproc: {r['ratio']:.3f}")
    for name, peaks in r["peak_rss_mib"].items():
        per = ", ".join(f"{k} {v:.0f}" for k, v in peaks.items())
        print(f"peak RSS {name}: {per} MiB; total {r['peak_rss_total_mib'][name]:.0f} MiB")
    lat = r["weights_latency"]
    print(f"weights broadcast ({lat['bytes']} bytes, n={lat['n']}): p50 {lat['p50_ms']:.2f} ms, "
          f"p99 {lat['p99_ms']:.2f} ms")
    print(f"curves: {out / 'curves.png'}; figures: {out / 'benchmark.json'}")


if __name__ == "__main__":
    sys.exit(main())
