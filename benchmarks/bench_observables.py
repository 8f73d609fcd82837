"""Benchmark of tanglenet.observables against plain networkx / scipy baselines in the same run.

Targets (issue 3): N = 4000, all observables but the spectrum < 1 s; the spectrum < 5 s;
N = 1e6, the cluster, degree, n_s and clustering observables < 3 s.  Timings are wall-clock
medians of ``--repeats`` runs (``--repeats - 1`` for the spectrum) after one warm-up run (which
also loads the compiled kernels; its time is recorded as ``first_call_s``); the networkx and
dense-numpy baselines, which compile nothing and take minutes, are timed once.  Every timed call starts from the raw edge list, so graph
construction and validation are included.  Results: ``benchmarks/results/observables.json``.

Usage: ``python benchmarks/bench_observables.py [--repeats 3] [--skip-large] [--smoke --out F]``
(``--smoke``: N = 300 and 20000, to check the script in seconds; do not record those numbers).

Scale (issue 21): ``--scale`` times every observable of ``"all"`` one by one on ring CP networks
(eta = 2.11 and 4) of N = 4000 / 1e5 / 1e6 and sphere CP (<k> = 16, periodic) of N = 4000 / 2e5,
with the method each used, the peak memory each added (VmHWM after resetting it), and the same
observables by networkx (N <= 1e5) and igraph where they finish; writes
``benchmarks/results/observables_scale.json``.  ``--kpm-table`` measures the KPM spectrum's error
against the exact one at N = 4000 (``benchmarks/results/kpm_error.json``, the table in
docs/observables.md).  Both record ``os.getloadavg()`` beside every timing.
"""

from __future__ import annotations

import os

# One BLAS thread unless the caller says otherwise: on this shared, oversubscribed 2-core machine a
# 2-thread OpenBLAS eigvalsh of a 1000 x 1000 matrix took 9.7 s against 0.13 s with one thread
# (load average ~8).  Set before numpy is imported; recorded in the results; applies to the
# numpy baseline as well.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from tanglenet import __version__
from tanglenet import observables as ob
from tanglenet.io import git_revision, write_json
from tanglenet.models import sample

RESULTS = Path(__file__).resolve().parent / "results" / "observables.json"

SMALL = [o for o in ob.OBSERVABLES if o != "spectrum"]
LARGE = ["S1", "S2", "chi", "mean_degree", "num_clusters", "P_k", "n_s", "poisson_distance", "clustering",
         "clustering_k2"]


def plain(obj):
    """numpy scalars (bool_, integer, floating) and tuples -> plain Python, recursively, for JSON."""
    if isinstance(obj, dict):
        return {k: plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def timed(fn, repeats):
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    times = [first] if repeats == 0 else []  # baselines: no compilation, one call is a fair time
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return out, {"first_call_s": first, "median_s": statistics.median(times), "min_s": min(times),
                 "max_s": max(times), "repeats": repeats}


# ------------------------------------------------------------------ baselines

def nx_small(n, edges):
    """networkx: components, degree histogram, clustering (both means), eccentricity of the largest cluster."""
    import networkx as nx

    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(edges.tolist())
    comps = sorted(nx.connected_components(g), key=len, reverse=True)
    sizes = [len(c) for c in comps]
    hist = np.array(nx.degree_histogram(g)) / n
    cl = nx.clustering(g)
    c_all = sum(cl.values()) / n
    k2 = [cl[v] for v in g if g.degree(v) >= 2]
    ecc = nx.eccentricity(g.subgraph(comps[0]))
    return {"S1": sizes[0] / n, "clustering": c_all, "clustering_k2": float(np.mean(k2)) if k2 else None,
            "eccentricity_mean": float(np.mean(list(ecc.values()))), "P_k": hist.tolist(),
            "chi": sum(s * s for s in sizes[1:]) / n}


def dense_spectrum(n, edges):
    """numpy: dense adjacency matrix, one eigvalsh, unit-area histogram."""
    a = np.zeros((n, n))
    a[edges[:, 0], edges[:, 1]] = 1.0
    a[edges[:, 1], edges[:, 0]] = 1.0
    ev = np.linalg.eigvalsh(a)
    return ev


def scipy_large(n, edges):
    """scipy.sparse: CSR adjacency, csgraph components, degrees, triangles by (A @ A) .* A."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    m = edges.shape[0]
    a = sp.coo_matrix((np.ones(2 * m), (np.concatenate([edges[:, 0], edges[:, 1]]),
                                        np.concatenate([edges[:, 1], edges[:, 0]]))), shape=(n, n)).tocsr()
    _, lab = connected_components(a, directed=False)
    sizes = np.sort(np.bincount(lab))[::-1]
    k = np.diff(a.indptr)
    pk = np.bincount(k) / n
    s_vals, s_counts = np.unique(sizes, return_counts=True)
    t = np.asarray((a @ a).multiply(a).sum(axis=1)).ravel() / 2
    c = np.zeros(n)
    ok = k >= 2
    c[ok] = 2 * t[ok] / (k[ok] * (k[ok] - 1.0))
    return {"S1": sizes[0] / n, "chi": float(np.sum(sizes[1:].astype(float) ** 2) / n), "P_k": pk.tolist(),
            "clustering": float(c.mean()), "clustering_k2": float(c[ok].mean()), "n_s": (s_vals, s_counts / n)}


# ------------------------------------------------------------------ cases

N_SMALL, N_LARGE = 4000, 1_000_000


def case_small(model, density, seed, repeats):
    n = N_SMALL
    s = sample(model, n, density, rng=seed)
    e = s.edges
    ours, t_ours = timed(lambda: ob.compute_observables(n, e, observables=SMALL, details=True), repeats)
    ref, t_ref = timed(lambda: nx_small(n, e), 0)
    agree = {k: (abs(ours[k] - ref[k]) < 1e-9 if not isinstance(ref[k], list) else
                 bool(np.allclose(ours[k], ref[k]))) for k in ref}
    return {"case": f"N={n} all but spectrum ({model}, density {density})", "n": n, "model": model,
            "density": density, "seed": seed, "num_edges": int(len(e)), "observables": SMALL,
            "largest_cluster_size": ours["largest_cluster_size"], "eccentricity_num_bfs": ours["eccentricity_num_bfs"],
            "tanglenet": t_ours, "baseline": {"what": "networkx 3 (components, degree_histogram, clustering, "
                                                      "eccentricity of the largest cluster)", **t_ref},
            "speedup_median": t_ref["median_s"] / t_ours["median_s"], "target_s": 1.0,
            "meets_target": t_ours["median_s"] < 1.0, "agrees_with_baseline": agree,
            "values": {k: ours[k] for k in ("S1", "chi", "clustering", "clustering_k2", "eccentricity_mean")}}


def case_spectrum(model, density, seed, repeats):
    n = N_SMALL
    s = sample(model, n, density, rng=seed)
    e = s.edges
    g_sizes = np.sort(s.sizes)[::-1]
    ours, t_ours = timed(lambda: ob.adjacency_spectrum(n, e), repeats)
    ours_l, t_ours_l = timed(lambda: ob.adjacency_spectrum(n, e, part="largest"), repeats)
    ev_ref, t_ref = timed(lambda: dense_spectrum(n, e), 0)
    ref = ob.spectral_density(ev_ref, bins=ours.bins)
    return {"case": f"N={n} spectrum ({model}, density {density})", "n": n, "model": model, "density": density,
            "seed": seed, "num_edges": int(len(e)), "largest_cluster_size": int(g_sizes[0]),
            "tanglenet_whole_network": t_ours, "tanglenet_largest_cluster": t_ours_l,
            "baseline": {"what": "numpy.linalg.eigvalsh of the dense 4000 x 4000 adjacency", **t_ref},
            "speedup_median": t_ref["median_s"] / t_ours["median_s"], "target_s": 5.0,
            "meets_target": t_ours["median_s"] < 5.0,
            "max_abs_density_difference": float(np.max(np.abs(ref.density - ours.density)))}


def case_large(model, density, seed, repeats):
    n = N_LARGE
    t0 = time.perf_counter()
    s = sample(model, n, density, rng=seed)
    t_sample = time.perf_counter() - t0
    e = s.edges
    ours, t_ours = timed(lambda: ob.compute_observables(n, e, observables=LARGE), repeats)
    ref, t_ref = timed(lambda: scipy_large(n, e), 1)
    agree = {k: (abs(ours[k] - ref[k]) < 1e-9 if not isinstance(ref[k], list) else bool(np.allclose(ours[k], ref[k])))
             for k in ("S1", "chi", "P_k", "clustering", "clustering_k2")}
    agree["n_s"] = bool(np.array_equal(ours["n_s"]["s"], ref["n_s"][0]) and np.allclose(ours["n_s"]["n_s"], ref["n_s"][1]))
    return {"case": f"N={n:.0e} clusters/degrees/n_s/clustering ({model}, density {density})", "n": n, "model": model,
            "density": density, "seed": seed, "num_edges": int(len(e)), "sample_s": t_sample, "observables": LARGE,
            "tanglenet": t_ours, "baseline": {"what": "scipy.sparse CSR + csgraph.connected_components + "
                                                      "triangles by (A@A).multiply(A)", **t_ref},
            "speedup_median": t_ref["median_s"] / t_ours["median_s"], "target_s": 3.0,
            "meets_target": t_ours["median_s"] < 3.0, "agrees_with_baseline": agree,
            "values": {k: ours[k] for k in ("S1", "chi", "clustering", "clustering_k2", "mean_degree")}}


# ------------------------------------------------------------------ scale (issue 21)

SCALE_RESULTS = RESULTS.parent / "observables_scale.json"
KPM_RESULTS = RESULTS.parent / "kpm_error.json"
SCALE_CASES = [("ring", 2.11, False, 4000), ("ring", 2.11, False, 100_000), ("ring", 2.11, False, 1_000_000),
               ("ring", 4.0, False, 4000), ("ring", 4.0, False, 100_000), ("ring", 4.0, False, 1_000_000),
               ("sphere", 16.0, True, 4000), ("sphere", 16.0, True, 200_000)]
ECC_BUDGET_S = 60.0


def _status_kb(field):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return None


class PeakMemory:
    """Peak resident memory added inside the block: VmHWM (reset on entry via /proc/self/clear_refs)
    minus VmRSS on entry, in MiB; ``None`` where the kernel does not allow the reset."""

    def __enter__(self):
        try:
            with open("/proc/self/clear_refs", "w") as fh:
                fh.write("5")
            self.ok = True
        except OSError:
            self.ok = False
        self.base = _status_kb("VmRSS")
        return self

    def __exit__(self, *exc):
        hwm = _status_kb("VmHWM")
        self.peak_mib = (hwm - self.base) / 1024 if self.ok and hwm is not None else None
        self.peak_total_mib = hwm / 1024 if hwm is not None else None


def measure(fn):
    """(result, {"seconds", "peak_extra_mib", "peak_rss_mib", "load_average"}) of one call."""
    load = list(os.getloadavg())
    with PeakMemory() as pm:
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
    return out, {"seconds": dt, "peak_extra_mib": pm.peak_mib, "peak_rss_mib": pm.peak_total_mib,
                 "load_average_before": load, "load_average_after": list(os.getloadavg())}


def _igraph_baseline(n, edges, s1, ecc_exact_max, seed):
    import igraph as ig

    rows = {}
    g, rows["build"] = measure(lambda: ig.Graph(n=n, edges=edges.tolist()))
    comps, rows["clusters"] = measure(lambda: g.connected_components())
    sizes = np.sort(np.array(comps.sizes()))[::-1]
    cl, rows["clustering"] = measure(lambda: np.array(g.transitivity_local_undirected(mode="zero")))
    _, rows["P_k"] = measure(lambda: np.bincount(np.array(g.degree())) / n)
    giant = comps.giant()
    vals = {"S1": sizes[0] / n, "chi": float(np.sum(sizes[1:].astype(float) ** 2) / n), "clustering": float(cl.mean())}
    if s1 <= ecc_exact_max:
        ecc, rows["eccentricity_mean"] = measure(lambda: np.array(giant.eccentricity()))
        vals["eccentricity_mean"] = float(ecc.mean())
    else:  # all s1 BFS would take hours: time 100 of them, extrapolate, compare the sampled mean
        pick = np.random.default_rng(seed).choice(giant.vcount(), size=100, replace=False).tolist()
        ecc, t = measure(lambda: np.array(giant.eccentricity(vertices=pick)))
        t["estimated_full_s"] = t["seconds"] * giant.vcount() / 100
        t["note"] = "100 random sources timed; estimated_full_s extrapolates to all s1 sources (not run)"
        rows["eccentricity_mean_100_sources"] = t
        vals["eccentricity_mean_100_sources"] = float(ecc.mean())
    return {"what": f"igraph {ig.__version__}", "timings": rows, "values": vals}


def _networkx_baseline(n, edges, ecc):
    import networkx as nx

    rows = {}

    def build():
        g = nx.Graph()
        g.add_nodes_from(range(n))
        g.add_edges_from(edges.tolist())
        return g

    g, rows["build"] = measure(build)
    comps, rows["clusters"] = measure(lambda: sorted(nx.connected_components(g), key=len, reverse=True))
    cl, rows["clustering"] = measure(lambda: nx.clustering(g))
    vals = {"S1": len(comps[0]) / n, "clustering": sum(cl.values()) / n}
    if ecc:
        e, rows["eccentricity_mean"] = measure(lambda: nx.eccentricity(g.subgraph(comps[0])))
        vals["eccentricity_mean"] = float(np.mean(list(e.values())))
    return {"what": f"networkx {nx.__version__}", "timings": rows, "values": vals}


def case_scale(model, density, periodic, n, seed):
    s, t_sample = measure(lambda: sample(model, n, density, periodic=periodic, rng=seed))
    e = s.edges
    g, t_build = measure(lambda: ob.build_graph(n, e))
    rows, values, methods = {}, {}, {}
    for name in ob.OBSERVABLES:
        d, t = measure(lambda: ob.compute_observables(g, observables=[name], eccentricity_budget=ECC_BUDGET_S,
                                                      rng=seed, methods=True))
        methods[name] = d["methods"][name]
        rows[name] = t
        if name == "spectrum":
            values["spectrum"] = {k: v for k, v in d["spectrum"].items() if k not in ("bins", "density", "stderr")}
        elif name not in ("P_k", "n_s"):
            values[name] = d[name]
        for k in ("eccentricity_stderr", "eccentricity_bounds", "eccentricity_method"):
            if k in d:
                values[k] = d[k]
        print(f"  {name}: {t['seconds']:.2f} s ({methods[name]}), +{t['peak_extra_mib']} MiB", flush=True)
    s1 = int(g.sorted_sizes[0])
    total = t_build["seconds"] + sum(r["seconds"] for r in rows.values())
    case = {"case": f"{model} density {density} N={n}", "model": model, "density": density, "periodic": periodic,
            "n": n, "seed": seed, "num_edges": int(g.num_edges), "largest_cluster_size": s1,
            "sample": t_sample, "build_graph": t_build, "observables": rows, "methods": methods, "values": values,
            "all_s": total, "all_note": "build_graph + the 12 observables one after another on the same Graph "
                                        "(cluster labels and triangles computed by the first that needs them)",
            "eccentricity_budget_s": ECC_BUDGET_S}
    dense_bytes = 16 * s1 * s1
    if n <= 4000:
        ev, t = measure(lambda: dense_spectrum(n, e))
        case["dense_numpy_spectrum"] = {"what": "numpy.linalg.eigvalsh of the dense N x N adjacency", **t}
    else:
        case["dense_numpy_spectrum"] = {"not_run": f"the dense N x N matrix needs {16 * n * n / 2**30:.0f} GiB",
                                        "largest_cluster_dense_gib": dense_bytes / 2**30}
    baselines = {}
    try:
        baselines["igraph"] = _igraph_baseline(n, e, s1, ecc_exact_max=4000, seed=seed)
    except ImportError:  # pragma: no cover
        baselines["igraph"] = {"not_run": "igraph not installed"}
    if n <= 100_000:
        baselines["networkx"] = _networkx_baseline(n, e, ecc=n <= 4000)
    else:
        baselines["networkx"] = {"not_run": "networkx is not attempted above N = 1e5 (a pure-Python graph)"}
    case["baselines"] = baselines
    return case


def kpm_table(seeds=(1, 2, 3)):
    """KPM vs exact at N = 4000: per-bin errors and the 0 / -1 peak weights, for several KPM seeds."""
    from tanglenet import spectral

    rows = []
    for model, density, cseed in (("ring", 2.11, 1), ("ring", 4.0, 1), ("sphere", 3.0, 1)):
        s = sample(model, 4000, density, rng=cseed)
        g = ob.build_graph(4000, s.edges)
        ev, t_exact = measure(lambda: ob.adjacency_eigenvalues(g))
        ex = ob.spectral_density(ev)
        for seed in seeds:
            k, t_kpm = measure(lambda: spectral.kpm_spectral_density(g, bins=ex.bins, rng=seed))
            err = k.density - ex.density
            b0 = int(np.searchsorted(ex.bins, 0.0) - 1)
            b1 = int(np.searchsorted(ex.bins, -1.0) - 1)
            rows.append({
                "model": model, "density": density, "n": 4000, "config_seed": cseed, "kpm_seed": seed,
                "largest_cluster_size": int(g.sorted_sizes[0]), "num_kpm_nodes": k.num_kpm_nodes,
                "num_moments": k.num_moments, "num_vectors": k.num_vectors, "num_bins": int(err.size),
                "max_abs_error": float(np.max(np.abs(err))), "rms_error": float(np.sqrt(np.mean(err**2))),
                "max_density": float(ex.density.max()), "rms_stderr": float(np.sqrt(np.mean(k.stderr**2))),
                "bin0_exact": float(ex.density[b0]), "bin0_kpm": float(k.density[b0]),
                "bin_m1_exact": float(ex.density[b1]), "bin_m1_kpm": float(k.density[b1]),
                "peak0_exact": float(np.mean(np.abs(ev) < 1e-8)), "peak0_counted": k.peak_weights["0"],
                "peak_m1_exact": float(np.mean(np.abs(ev + 1) < 1e-8)), "peak_m1_counted": k.peak_weights["-1"],
                "exact": t_exact, "kpm": t_kpm})
            r = rows[-1]
            print(f"{model} {density} seed {seed}: max {r['max_abs_error']:.4f} rms {r['rms_error']:.4f} "
                  f"peak0 {r['peak0_counted']:.4f}/{r['peak0_exact']:.4f} kpm {t_kpm['seconds']:.2f} s", flush=True)
    return rows


def _header(kind):
    import numba

    return {"benchmark": kind, "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "tanglenet_version": __version__, "git_revision": git_revision(), "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__, "numba_threads": numba.get_num_threads(),
            "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "cpu_count": os.cpu_count(),
            "platform": platform.platform(), "load_average_start": list(os.getloadavg()),
            "note": ("one run per case on a shared 2-core machine (long DEM simulations alongside; see the load "
                     "averages beside every timing): compare within a case only")}


def main_scale(args):
    result = {**_header("observables_scale"), "cases": []}
    cases = SCALE_CASES if not args.smoke else [("ring", 2.11, False, 300), ("sphere", 16.0, True, 2000)]
    for i, (model, density, periodic, n) in enumerate(cases):
        if args.max_n and n > args.max_n:
            continue
        print(f"{model} density {density} N={n}", flush=True)
        result["cases"].append(case_scale(model, density, periodic, n, seed=100 + i))
        result["load_average_end"] = list(os.getloadavg())
        write_json(args.out or SCALE_RESULTS, plain(result))
    print(f"wrote {args.out or SCALE_RESULTS}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-large", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, to test the script")
    ap.add_argument("--scale", action="store_true", help="issue 21: every observable at N = 4000 / 1e5 / 1e6")
    ap.add_argument("--max-n", type=int, default=None, help="with --scale: skip larger cases")
    ap.add_argument("--kpm-table", action="store_true", help="issue 21: KPM error against exact at N = 4000")
    args = ap.parse_args(argv)
    if args.scale:
        return main_scale(args)
    if args.kpm_table:
        out = args.out or KPM_RESULTS
        result = {**_header("kpm_error"), "rows": kpm_table()}
        result["load_average_end"] = list(os.getloadavg())
        write_json(out, plain(result))
        print(f"wrote {out}")
        return
    args.out = args.out or RESULTS
    if args.smoke:
        global N_SMALL, N_LARGE
        N_SMALL, N_LARGE = 300, 20_000

    import numba

    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    load0 = os.getloadavg()
    cases = []
    result = {
        "benchmark": "observables", "started_utc": started, "tanglenet_version": __version__,
        "git_revision": git_revision(), "python": platform.python_version(), "numpy": np.__version__,
        "numba": numba.__version__, "numba_threads": numba.get_num_threads(),
        "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "cpu_count": os.cpu_count(),
        "platform": platform.platform(), "load_average_start": list(load0),
        "note": ("wall-clock medians on a shared 2-core machine (several engineers running jobs at the same "
                 "time; see the load averages): timings are noisy, compare tanglenet and baseline within one "
                 "case of one run only"),
        "n_small": N_SMALL, "n_large": N_LARGE, "cases": cases,
    }

    def record(case, ours_key="tanglenet"):
        case["load_average_after"] = list(os.getloadavg())
        cases.append(case)
        result["load_average_end"] = list(os.getloadavg())
        write_json(args.out, plain(result))  # after every case: an interrupted run keeps what finished
        print(case["case"], f"tanglenet {case[ours_key]['median_s']:.3g} s", f"baseline {case['baseline']['median_s']:.3g} s",
              flush=True)

    for model, density, seed in (("ring", 2.11, 1), ("ring", 4.0, 2), ("sphere", 3.0, 3), ("er", 2.0, 4)):
        record(case_small(model, density, seed, args.repeats))
    for model, density, seed in (("ring", 2.11, 1), ("ring", 4.0, 2), ("er", 2.0, 4)):
        record(case_spectrum(model, density, seed, max(1, args.repeats - 1)), "tanglenet_whole_network")
    if not args.skip_large:
        for model, density, seed in (("ring", 2.11, 5), ("er", 5.0, 6)):
            record(case_large(model, density, seed, args.repeats))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
