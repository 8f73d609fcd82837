"""Ring-model engine benchmark: tanglenet vs a plain numpy/scipy baseline, in the same run.

Samples the ring CP model at eta = 2.11 (non-periodic cube) for N = 1e4 ... 1e7 (add 1e8 with
--max-n 1e8) and times: drawing the configuration, finding the links, labelling clusters.  The
baseline is scipy cKDTree.query_pairs(D) + vectorised numpy Eq. 5 +
scipy.sparse.csgraph.connected_components, run up to N = 1e6.  Peak memory is measured per case in
a fresh subprocess (ru_maxrss minus the interpreter's baseline), reported in bytes per ring.

    python benchmarks/bench_engine.py [--max-n 1e7] [--baseline-max-n 1e6] [--repeats 3]

Writes benchmarks/results/engine.json.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from tanglenet.io import to_json, write_json

HERE = Path(__file__).resolve().parent
ETA = 2.11


def run_tanglenet(n: int, repeats: int) -> dict:
    from tanglenet.models import sample

    sample("ring", 2000, ETA, rng=0)  # compile
    times = []
    for r in range(repeats):
        t0 = time.perf_counter()
        s = sample("ring", n, ETA, rng=r)
        times.append(time.perf_counter() - t0)
    return {"seconds": min(times), "seconds_all": times, "num_links": int(s.summary.num_links),
            "S1": s.summary.S1, "mean_degree": s.summary.mean_degree}


def run_baseline(n: int, repeats: int) -> dict:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from tanglenet.models import box_for

    times = []
    for r in range(repeats):
        t0 = time.perf_counter()
        rng = np.random.default_rng(r)
        box = box_for("ring", n, ETA)
        pos = rng.random((n, 3)) * box.lengths[0]
        u = rng.random((n, 2))
        ct = 2 * u[:, 0] - 1
        st = np.sqrt(1 - ct**2)
        ph = 2 * np.pi * u[:, 1]
        nrm = np.column_stack([st * np.cos(ph), st * np.sin(ph), ct])
        pairs = cKDTree(pos).query_pairs(1.0, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        rij = pos[j] - pos[i]
        ni, nj = nrm[i], nrm[j]
        k = np.cross(ni, nj)
        k2 = np.einsum("ij,ij->i", k, k)
        c = np.einsum("ij,ij->i", ni, nj)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_ = np.einsum("ij,ij->i", nj, rij) / k2
            b = s_[:, None] * (c[:, None] * ni - nj)
            lhs = (0.25 - np.einsum("ij,ij->i", b, b)) * np.einsum("ij,ij->i", k, rij) ** 2
            t = 0.5 * np.einsum("ij,ij->i", rij, rij) + np.einsum("ij,ij->i", b, rij)
            ok = (k2 > 0) & (lhs > k2 * t * t)
        e = pairs[ok]
        g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        nc, labels = connected_components(g, directed=False)
        sizes = np.bincount(labels)
        times.append(time.perf_counter() - t0)
    return {"seconds": min(times), "seconds_all": times, "num_links": int(len(e)), "S1": float(sizes.max() / n)}


def peak_bytes_per_ring(n: int, which: str) -> float:
    """Peak RSS of one sample in a fresh interpreter, minus that interpreter's RSS after warm-up.

    Uses VmHWM from /proc (per address space, reset by exec): ru_maxrss would be inherited from
    this, the parent, process."""
    code = f"""
import numpy as np, sys
def hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            return int(line.split()[1])
sys.path.insert(0, {str(HERE)!r})
from bench_engine import run_tanglenet, run_baseline
from tanglenet.models import sample
sample('ring', 2000, {ETA}, rng=0)
base = hwm()
{'run_tanglenet' if which == 'tanglenet' else 'run_baseline'}({n}, 1)
peak = hwm()
print((peak - base) * 1024 / {n})
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--max-n", type=float, default=1e7)
    ap.add_argument("--baseline-max-n", type=float, default=1e6)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "engine.json")
    args = ap.parse_args(argv)
    import numba

    sizes = [n for n in (10**4, 10**5, 10**6, 10**7, 10**8) if n <= args.max_n]
    rows = []
    for n in sizes:
        reps = args.repeats if n <= 10**6 else 1
        row = {"n": n, "eta": ETA, "tanglenet": run_tanglenet(n, reps)}
        row["tanglenet"]["peak_bytes_per_ring"] = peak_bytes_per_ring(n, "tanglenet")
        if n <= args.baseline_max_n:
            row["baseline"] = run_baseline(n, reps)
            row["baseline"]["peak_bytes_per_ring"] = peak_bytes_per_ring(n, "baseline")
            row["speedup"] = row["baseline"]["seconds"] / row["tanglenet"]["seconds"]
            row["same_num_links_distribution"] = bool(abs(row["baseline"]["num_links"] - row["tanglenet"]["num_links"]) < 5 * np.sqrt(row["tanglenet"]["num_links"]))
        rows.append(row)
        print(to_json(row, indent=None, strict=True), flush=True)
    result = {
        "benchmark": "ring CP sample (configuration + links + clusters), non-periodic cube, eta = 2.11",
        "machine": {"cpus": os.cpu_count(), "numba_threads": numba.get_num_threads(), "python": platform.python_version(),
                    "platform": platform.platform(), "load_average_at_end": os.getloadavg()},
        "targets": {"n_1e6_seconds": 0.3, "n_1e6_speedup": 25, "n_1e7_seconds": 5, "peak_bytes_per_ring": 150},
        "rows": rows,
    }
    write_json(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
