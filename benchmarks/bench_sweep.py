"""Benchmark: single-pass (Newman-Ziff) sweep vs fixed-density samples, and a small grid sweep.

Run:  .venv/bin/python benchmarks/bench_sweep.py [--n 1000000] [--repeat 5] [--grid-trials 10]
Writes benchmarks/results/sweep.json.  Timings are wall-clock seconds on whatever machine runs
it.  Shared CPUs make them noisy, so the cases run round-robin (every round times each case
once, side by side), the JSON keeps every round with the load average (``os.getloadavg()``)
before it, and the ratios are taken from the best (smallest) time of each case and, per round,
from the two times of that round.

Measured:
* ``nz_sweep_walls`` / ``nz_sweep_periodic``: ``sweep.sample_sweep`` of N rings to eta_max
  (sampling, links, one-at-a-time union-find, every m) plus its Poisson conversion to a
  1001-point density grid;
* ``fixed_sample_eta_max`` / ``fixed_sample_periodic_eta_max`` / ``fixed_sample_eta_c``: one
  ``models.sample`` of the same N in the same box at eta_max (the same links as the sweep;
  walls / periodic) and at eta = 2.11 (walls);
* ``ratio_walls`` / ``ratio_periodic``: sweep / one fixed-eta sample of the same N, same box
  (issue 4's target: <= 2);
* ``periodic_parts``: the periodic sweep's stages timed alone (sampling, links, CSR by later
  end, one-at-a-time pass, conversion);
* ``plain_baseline``: one fixed-eta sample done the plain way (scipy cKDTree.query_pairs(D),
  vectorised Eq. 5, scipy.sparse.csgraph.connected_components);
* ``grid_sweep``: ``ensembles.run_sweep`` of 4 sizes x 31 densities x T trials (N <= 4000) on
  all cores, and its projection to T = 100.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from tanglenet.io import to_json, write_json


def _seconds(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _best_of(fn, repeat):
    return min(_seconds(fn) for _ in range(repeat))


def plain_sample(n, eta, seed):
    """cKDTree + numpy Eq. 5 + csgraph: the plain implementation."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from tanglenet.geometry import is_hopf_linked, random_unit_vectors
    from tanglenet.models import box_for

    g = np.random.default_rng(seed)
    box = box_for("ring", n, eta)
    pos = g.random((n, 3)) * np.asarray(box.lengths)
    nrm = random_unit_vectors(n, rng=g)
    pairs = cKDTree(pos).query_pairs(1.0, output_type="ndarray")
    ok = is_hopf_linked(pos[pairs[:, 0]], nrm[pairs[:, 0]], pos[pairs[:, 1]], nrm[pairs[:, 1]], radius=0.5)
    e = pairs[ok]
    a = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, labels = connected_components(a, directed=False)
    return np.bincount(labels).max() / n


def periodic_parts(n, emax, repeat):
    """Best-of-``repeat`` seconds of each stage of one periodic sweep (``sweep_configuration`` inlined)."""
    from tanglenet.geometry import random_unit_vectors
    from tanglenet.models import links_of
    from tanglenet.random import make_rng
    from tanglenet.sweep import _csr_by_later, _sweep_periodic, box_for_sweep, sweep_configuration

    box = box_for_sweep("ring", n, emax, periodic=True)
    origin, lengths = box.as_arrays()

    def draw():
        g = make_rng(1)
        return g.random((n, 3)) * lengths, random_unit_vectors(n, rng=g)

    pos, nrm = draw()
    edges = links_of("ring", pos, nrm, box=box)
    start, earlier = _csr_by_later(n, edges)
    sw = sweep_configuration("ring", pos, nrm, box=box, edges=edges)
    dens = np.linspace(1.5, 2.9, 1001)
    return {"sampling": _best_of(draw, repeat),
            "links": _best_of(lambda: links_of("ring", pos, nrm, box=box), repeat),
            "csr_by_later": _best_of(lambda: _csr_by_later(n, edges), repeat),
            "one_at_a_time_pass": _best_of(lambda: _sweep_periodic(n, start, earlier, pos, origin, lengths, True,
                                                                   np.empty((n, 2), dtype=np.int32)),
                                           repeat),
            "poisson_conversion": _best_of(lambda: sw.fixed_density(dens), repeat)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--eta-max", type=float, default=3.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--grid-trials", type=int, default=10)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "sweep.json"))
    args = ap.parse_args()

    from tanglenet.ensembles import SweepSpec, run_sweep
    from tanglenet.models import sample
    from tanglenet.sweep import sample_sweep

    n, emax = args.n, args.eta_max
    dens = np.linspace(1.5, 2.9, 1001)
    # warm-up (numba compilation / cache load)
    for periodic in (False, True):
        sample_sweep("ring", 20_000, max_density=emax, periodic=periodic, rng=0).fixed_density(dens)
        sample("ring", 20_000, emax, periodic=periodic, rng=0)
    plain_sample(20_000, 2.0, 0)

    cases = {
        "nz_sweep_walls": lambda: sample_sweep("ring", n, max_density=emax, rng=1).fixed_density(dens),
        "fixed_sample_eta_max": lambda: sample("ring", n, emax, rng=1),
        "nz_sweep_periodic": lambda: sample_sweep("ring", n, max_density=emax, periodic=True, rng=1)
        .fixed_density(dens),
        "fixed_sample_periodic_eta_max": lambda: sample("ring", n, emax, periodic=True, rng=1),
        "fixed_sample_eta_c": lambda: sample("ring", n, 2.11, rng=1),
    }
    pairs = {"ratio_walls": ("nz_sweep_walls", "fixed_sample_eta_max"),
             "ratio_periodic": ("nz_sweep_periodic", "fixed_sample_periodic_eta_max")}
    res = {"n": n, "eta_max": emax, "repeat": args.repeat}
    load0 = os.getloadavg()
    rounds = []
    for _ in range(args.repeat):
        load = os.getloadavg()
        rounds.append({"loadavg": load, "seconds": {key: _seconds(fn) for key, fn in cases.items()}})
    best = {key: min(r["seconds"][key] for r in rounds) for key in cases}
    t_plain = _best_of(lambda: plain_sample(n, 2.11, 1), max(1, args.repeat // 2))
    res["seconds"] = dict(best, plain_baseline_eta_c=t_plain)
    res["seconds_median"] = {key: statistics.median(r["seconds"][key] for r in rounds) for key in cases}
    res["rounds"] = rounds
    for name, (num, den) in pairs.items():
        res[name] = best[num] / best[den]
        res[name + "_per_round"] = [r["seconds"][num] / r["seconds"][den] for r in rounds]
    res["ratio_periodic_over_walled_sample"] = best["nz_sweep_periodic"] / best["fixed_sample_eta_max"]
    res["ratio_walls_over_fixed_eta_c"] = best["nz_sweep_walls"] / best["fixed_sample_eta_c"]
    res["target"] = "nz sweep <= 2 x one fixed-eta sample of the same N (same box)"
    res["density_points_per_sweep"] = {"fixed_m": n, "poisson_grid": len(dens)}
    res["periodic_parts"] = dict(periodic_parts(n, emax, args.repeat), loadavg=os.getloadavg())

    # grid sweep: 4 sizes x 31 densities x T trials
    from tanglenet.ensembles import parse_range

    spec = SweepSpec(models=("ring",), ns=(500, 1000, 2000, 4000), densities=tuple(parse_range("1.5:3.0:0.05")),
                     trials=args.grid_trials)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_sweep(spec, Path(tmp) / "grid", seed=1, workers=os.cpu_count(), progress=False)
        t_grid = time.perf_counter() - t0
    res["grid_sweep"] = {"sizes": list(spec.ns), "densities": len(spec.densities), "trials": args.grid_trials,
                         "workers": os.cpu_count(), "seconds": t_grid,
                         "trials_per_second": 4 * 31 * args.grid_trials / t_grid,
                         "projected_seconds_for_100_trials": t_grid * 100 / args.grid_trials}
    res["machine"] = {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                      "loadavg_start": load0, "loadavg_end": os.getloadavg(),
                      "note": "shared CPUs: other jobs ran at the same time; timings are noisy"}
    write_json(args.out, res)
    print(to_json({k: res[k] for k in ("seconds", "ratio_walls", "ratio_periodic", "periodic_parts")}, strict=True))


if __name__ == "__main__":
    main()
