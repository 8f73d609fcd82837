"""Interleaved A/B timing of the ring sampler between two source trees (e.g. a change and its parent).

The machine's speed drifts by tens of per cent within minutes (docs/engine.md), so two versions are
compared only when measured alternately: round after round, each tree in a fresh subprocess
(``PYTHONPATH=<tree>``), best of ``--repeats`` samples of ``models.sample("ring", N, 2.11, rng=r,
streams=...)`` after a compile warm-up.  The load average is recorded before every measurement.

    python benchmarks/bench_ab.py --a /tmp/parent/src --b src [--n 1e6] [--streams cells]
                                  [--rounds 3] [--repeats 5] [--out PATH]

Make the A tree with ``git worktree add /tmp/parent <rev>`` (its ``src``).  Writes
benchmarks/results/ab.json (or --out): per round and tree the best total and its parts, and the
median over rounds of B / A.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

CHILD = """
import json, sys, time
from tanglenet.models import sample
n, streams, repeats = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
sample("ring", 60_000, 2.11, rng=0, streams=streams)
best = None
for r in range(repeats):
    t0 = time.perf_counter()
    s = sample("ring", n, 2.11, rng=r, streams=streams)
    t = time.perf_counter() - t0
    if best is None or t < best["seconds"]:
        best = {"seconds": t, **{k: float(v) for k, v in s.timings.items()}, "num_links": int(s.summary.num_links)}
    del s
print(json.dumps(best))
"""


def measure(tree: Path, n: int, streams: str, repeats: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    load = [round(x, 2) for x in os.getloadavg()]
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), streams, str(repeats)], env=env,
                         capture_output=True, text=True, check=True)
    return {**json.loads(out.stdout.strip().splitlines()[-1]), "load_before": load}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", type=Path, required=True, help="source tree A (the folder holding tanglenet/)")
    ap.add_argument("--b", type=Path, required=True, help="source tree B")
    ap.add_argument("--n", type=float, default=1e6)
    ap.add_argument("--streams", default="cells")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "ab.json")
    args = ap.parse_args(argv)
    for tree in (args.a, args.b):
        if not (tree / "tanglenet" / "__init__.py").is_file():
            raise SystemExit(f"{tree} holds no tanglenet package (pass the folder that contains tanglenet/)")
    if args.rounds < 1 or args.repeats < 1:
        raise SystemExit(f"need --rounds >= 1 and --repeats >= 1, got {args.rounds}, {args.repeats}")
    n = int(args.n)
    rounds = []
    for i in range(args.rounds):
        row = {"a": measure(args.a, n, args.streams, args.repeats), "b": measure(args.b, n, args.streams, args.repeats)}
        rounds.append(row)
        print(f"round {i + 1}: A {row['a']['seconds']:.3f} s  B {row['b']['seconds']:.3f} s  "
              f"(load {row['a']['load_before'][0]})", flush=True)
    ratio = float(np.median([r["b"]["seconds"] / r["a"]["seconds"] for r in rounds]))
    result = {"benchmark": f"ring CP sample, eta = 2.11, N = {n}, streams = {args.streams}, interleaved A/B",
              "command": "python benchmarks/bench_ab.py " + " ".join(sys.argv[1:] if argv is None else argv),
              "a": str(args.a), "b": str(args.b), "cpus": os.cpu_count(), "rounds": rounds,
              "median_b_over_a": ratio,
              "best_a": min(r["a"]["seconds"] for r in rounds), "best_b": min(r["b"]["seconds"] for r in rounds)}
    from tanglenet.io import write_json
    write_json(args.out, result)
    print(f"B / A = {ratio:.3f} (median of {len(rounds)} rounds); wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
