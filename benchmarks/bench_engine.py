"""Ring-model engine benchmark: tanglenet vs a plain numpy/scipy baseline and freud, in the same run.

Samples the ring CP model at eta = 2.11 (non-periodic cube) for N = 1e4 ... 1e7 and times the whole
sample and its parts: drawing the configuration (``rng``), finding the links (``links``), labelling
clusters (``label``), for each random stream (``streams="single"``, one generator, the default;
``streams="blocks"``, block-spawned streams drawn in parallel; ``streams="cells"``, drawn in parallel
directly in the link pass's cell order).  In the same run:

* the baseline: numpy draw + scipy cKDTree.query_pairs(D) + vectorised numpy Eq. 5 +
  scipy.sparse.csgraph.connected_components (up to --baseline-max-n);
* freud (``freud-analysis``, the ``bench`` extra): sphere CP of the same centres and box (pairs at
  distance < D, freud.locality.AABBQuery, then freud.cluster.Cluster - ``run_freud(..., "linkcell")``
  times LinkCell, which took 37 s against AABBQuery's 0.36 s at N = 2x10^4 here; freud queries
  only periodic boxes, so the walled cube sits in a periodic one D wider: the same pairs), beside
  tanglenet's own sphere model on the same centres' density (eta_sphere = 4 eta: the same candidate pairs).

Peak memory is measured per case in a fresh subprocess (VmHWM minus the interpreter's after warm-up),
reported in bytes per ring; --memory-n 1e8 adds one block-stream sample at that N in a subprocess,
run only if the estimate from the largest timed N (bytes per ring x N) is below --memory-limit-gib.
The load average (1, 5, 15 min) is recorded before and after every timed case.

    python benchmarks/bench_engine.py [--max-n 1e7] [--baseline-max-n 1e7] [--freud-max-n 1e7]
                                      [--repeats 3] [--memory-n 1e8] [--out PATH]

Writes benchmarks/results/engine.json (or --out).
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
SPHERE_ETA = 4.0 * ETA  # v_ex(sphere) / v_ex(ring) = 4: spheres of diameter D at the rings' number density


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _best(times: list[dict]) -> dict:
    """The repeat with the least total time, and every repeat's parts."""
    best = min(times, key=lambda t: t["seconds"])
    return {**best, "seconds_all": [t["seconds"] for t in times]}


def run_tanglenet(n: int, repeats: int, streams: str = "single", model: str = "ring") -> dict:
    from tanglenet.models import sample

    eta = ETA if model == "ring" else SPHERE_ETA
    sample(model, 60_000, eta, rng=0, streams=streams)  # compile (threaded builds) outside the clock
    times = []
    load_before = load()
    for r in range(repeats):
        t0 = time.perf_counter()
        s = sample(model, n, eta, rng=r, streams=streams)
        t = time.perf_counter() - t0
        times.append({"seconds": t, **{k: float(v) for k, v in s.timings.items()}})
        summary = s.summary
        del s
    row = _best(times)
    row.update(load_before=load_before, load_after=load(), streams=streams, model=model, eta=eta,
               num_links=int(summary.num_links), S1=summary.S1, mean_degree=summary.mean_degree)
    return row


def run_baseline(n: int, repeats: int) -> dict:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from tanglenet.models import box_for

    times = []
    load_before = load()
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
        t1 = time.perf_counter()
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
        del pairs, i, j, rij, ni, nj, k, k2, c, s_, b, lhs, t, ok
        t2 = time.perf_counter()
        g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        nc, labels = connected_components(g, directed=False)
        sizes = np.bincount(labels)
        t3 = time.perf_counter()
        times.append({"seconds": t3 - t0, "rng": t1 - t0, "links": t2 - t1, "label": t3 - t2})
    row = _best(times)
    row.update(load_before=load_before, load_after=load(), num_links=int(len(e)), S1=float(sizes.max() / n))
    return row


def run_freud(n: int, repeats: int, query: str = "aabb") -> dict:
    """Sphere CP with freud: centres of the rings' box and density, pairs at distance < D, clusters."""
    import freud

    from tanglenet.models import box_for

    length = box_for("ring", n, ETA).lengths[0]
    # freud queries only periodic boxes: a periodic cube one diameter wider than the walls' cube has no
    # pair closer than D across its boundary, so its pairs are exactly those of the walled cube
    fbox = freud.box.Box.cube(length + 1.0)
    times = []
    load_before = load()
    for r in range(repeats):
        t0 = time.perf_counter()
        pts = np.random.default_rng(r).random((n, 3)) * length - 0.5 * (length + 1.0)
        t1 = time.perf_counter()
        if query == "linkcell":
            nq = freud.locality.LinkCell(fbox, pts, cell_width=1.0)
        else:
            nq = freud.locality.AABBQuery(fbox, pts)
        nlist = nq.query(pts, {"r_max": 1.0, "exclude_ii": True}).toNeighborList()
        t2 = time.perf_counter()
        cl = freud.cluster.Cluster()
        cl.compute((fbox, pts), neighbors=nlist)
        sizes = np.bincount(cl.cluster_idx)
        t3 = time.perf_counter()
        times.append({"seconds": t3 - t0, "rng": t1 - t0, "links": t2 - t1, "label": t3 - t2})
        num_links = len(nlist) // 2
        del nlist, nq, cl
    row = _best(times)
    row.update(load_before=load_before, load_after=load(), query=query, freud_version=freud.__version__,
               num_links=int(num_links), S1=float(sizes.max() / n))
    return row


def peak_bytes_per_ring(n: int, which: str, streams: str = "single") -> float:
    """Peak RSS of one sample in a fresh interpreter, minus that interpreter's RSS after warm-up.

    Uses VmHWM from /proc (per address space, reset by exec): ru_maxrss would be inherited from
    this, the parent, process."""
    call = (f"run_tanglenet({n}, 1, {streams!r})" if which == "tanglenet" else
            f"run_freud({n}, 1)" if which == "freud" else f"run_baseline({n}, 1)")
    code = f"""
import numpy as np, sys
def hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            return int(line.split()[1])
sys.path.insert(0, {str(HERE)!r})
from bench_engine import run_tanglenet, run_baseline, run_freud
from tanglenet.models import sample
sample('ring', 60000, {ETA}, rng=0, streams={streams!r})
base = hwm()
{call}
peak = hwm()
print((peak - base) * 1024 / {n})
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def peak_sample(n: int, streams: str = "blocks") -> dict:
    """One ring sample at N in a fresh interpreter: its peak memory (VmHWM, and minus the warm-up's),
    its time and parts, the load before and after."""
    code = f"""
import json, os, time
def hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) * 1024
from tanglenet.models import sample
sample('ring', 60000, {ETA}, rng=0, streams={streams!r})
base = hwm()
t0 = time.perf_counter()
s = sample('ring', {n}, {ETA}, rng=0, streams={streams!r})
t = time.perf_counter() - t0
print(json.dumps({{"peak_bytes": hwm(), "warmup_bytes": base, "seconds": t, "timings": s.timings,
                  "num_links": int(s.summary.num_links), "S1": s.summary.S1}}))
"""
    before = load()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    import json

    d = json.loads(out.stdout.strip().splitlines()[-1])
    d.update(n=n, streams=streams, load_before=before, load_after=load(),
             peak_bytes_per_ring=(d["peak_bytes"] - d["warmup_bytes"]) / n,
             peak_gib=d["peak_bytes"] / 2**30)
    return d


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--min-n", type=float, default=1e4)
    ap.add_argument("--max-n", type=float, default=1e7)
    ap.add_argument("--baseline-max-n", type=float, default=1e7)
    ap.add_argument("--freud-max-n", type=float, default=1e7)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--streams", default="single,blocks,cells",
                    help="comma list of tanglenet streams to time (the last one: the sphere row and --memory-n)")
    ap.add_argument("--no-memory", action="store_true", help="skip the per-case peak-memory subprocesses")
    ap.add_argument("--memory-n", type=float, default=0, help="one sample (last of --streams) at this N for peak memory")
    ap.add_argument("--memory-limit-gib", type=float, default=18.0)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "engine.json")
    args = ap.parse_args(argv)
    import numba

    streams = [s for s in args.streams.split(",") if s]
    try:
        import freud  # noqa: F401
        have_freud = True
    except ImportError:
        have_freud = False
        print("freud-analysis is not installed (pip install -e '.[bench]'): no freud rows", file=sys.stderr)
    sizes = [n for n in (10**4, 10**5, 10**6, 10**7, 10**8) if args.min_n <= n <= args.max_n]
    rows = []
    bytes_per_ring = {}
    for n in sizes:
        reps = args.repeats if n <= 10**6 else 1
        row = {"n": n, "eta": ETA}
        for st in streams:
            row[f"tanglenet_{st}"] = run_tanglenet(n, reps, st)
            if not args.no_memory:
                row[f"tanglenet_{st}"]["peak_bytes_per_ring"] = bytes_per_ring[st] = peak_bytes_per_ring(n, "tanglenet", st)
        ref = row[f"tanglenet_{streams[-1]}"]
        if n <= args.baseline_max_n:
            row["baseline"] = run_baseline(n, reps)
            if not args.no_memory:
                row["baseline"]["peak_bytes_per_ring"] = peak_bytes_per_ring(n, "baseline")
            row["speedup_vs_baseline"] = {st: row["baseline"]["seconds"] / row[f"tanglenet_{st}"]["seconds"]
                                          for st in streams}
            if "num_links" in ref:
                row["same_num_links_distribution"] = bool(abs(row["baseline"]["num_links"] - ref["num_links"])
                                                          < 5 * np.sqrt(ref["num_links"]))
        if have_freud and n <= args.freud_max_n:
            row["freud_aabb"] = run_freud(n, reps, "aabb")
            last = streams[-1]
            row[f"tanglenet_sphere_{last}"] = run_tanglenet(n, reps, last, model="sphere")
            fastest = row["freud_aabb"]["seconds"]
            row["speedup_vs_freud"] = {st: fastest / row[f"tanglenet_{st}"]["seconds"] for st in streams}
            row["speedup_vs_freud"][f"sphere_{last}"] = fastest / row[f"tanglenet_sphere_{last}"]["seconds"]
        rows.append(row)
        print(to_json(row, indent=None, strict=True), flush=True)
    memory = None
    if args.memory_n:
        m = int(args.memory_n)
        last = streams[-1]
        per = bytes_per_ring.get(last)
        estimate = None if per is None else per * m
        memory = {"n": m, "estimate_bytes": estimate,
                  "estimate_from": None if per is None else f"peak bytes per ring at N = {sizes[-1]}, {last}"}
        if estimate is not None and estimate > args.memory_limit_gib * 2**30:
            memory["skipped"] = f"estimate {estimate / 2**30:.1f} GiB > {args.memory_limit_gib} GiB"
        else:
            memory.update(peak_sample(m, last))
        print(to_json(memory, indent=None, strict=True), flush=True)
    result = {
        "benchmark": "ring CP sample (configuration + links + clusters), non-periodic cube, eta = 2.11; "
                     "freud: spheres at the same centres' density (pairs at distance < D, clusters)",
        "command": "python benchmarks/bench_engine.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "machine": {"cpus": os.cpu_count(), "numba_threads": numba.get_num_threads(), "python": platform.python_version(),
                    "platform": platform.platform(), "load_average_at_end": os.getloadavg()},
        "targets": {"n_1e6_seconds": 0.15, "n_1e7_seconds": 2.0, "n_1e8_gib": 24, "cores": 2},
        "rows": rows,
        "memory": memory,
    }
    write_json(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
