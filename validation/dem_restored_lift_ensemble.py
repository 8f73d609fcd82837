"""Is a lift of a restored packing biased?  Paired lifts of many small settled packings.

``dem_restored_lift.py`` compares lifts of one N = 500 packing (1.3-1.6 h of one core a lift): two
restored lifts came out below three real-state lifts in S1 and <k>, a 1-in-10 chance by chaos.
Here the same question is asked of many packings at once, small enough to lift in minutes: each
seed pours and settles one packing (theta 20 deg and the paper's funnel by default; a narrow funnel,
floor 12 d and pour 3.5 D, makes N = 100 a column that comes up as one cluster, lifted S1 0.93, too
far from the N = 500 lifts' 0.1-0.25 to test them), lifts it from its LAMMPS restart (the real state, contact histories
kept) and again from its tables restored the way the long runs are (``ship_run`` then
``restore_shipped``: ring frames only, zero velocities, no contact histories), both in plain mode.
The differences restored - real of each seed's pair are independent; their mean, standard error,
sign count and Wilcoxon signed-rank p-value say whether restoring biases the lift.

    python validation/dem_restored_lift_ensemble.py [--n 150] [--seeds 16] [--workers 2] [--work DIR]
                                                    [--bottom 34] [--pour 9] [--theta 20]

Every folder resumes (a run, a lift), so a killed ensemble goes on where it stopped.  Seeds come from
one recorded entropy, spawn key (seed,).  Writes validation/results/dem_restored_lift_ensemble.json.
"""

import argparse
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from scipy import stats

from tanglenet.dem.config import DemConfig
from tanglenet.dem.lift import LiftConfig, lift_clusters
from tanglenet.dem.portable import restore_shipped
from tanglenet.dem.results import load_lift
from tanglenet.dem.run import run_dem
from tanglenet.dem.shipped import ship_run
from tanglenet.io import write_json

ENTROPY = 20261218_16
QUANTITIES = ("S1", "mean_degree", "clusters", "largest", "num_links")


def _describe(lf) -> dict:
    s = lf.summary
    return {"S1": float(s["S1"]), "mean_degree": float(s["mean_degree"]), "clusters": int(len(lf.clusters)),
            "largest": int(lf.clusters["size"].max()), "num_links": int(len(lf.edges)),
            "in_container_links": int(len(lf.in_container_edges)), "steps": int(lf.clusters["steps"].sum()),
            "wall_s": float(lf.clusters["wall_s"].sum())}


def pair(args: tuple) -> dict:
    """Pour, settle and lift seed ``k`` both ways; returns both lifts' descriptions."""
    k, n, theta, bottom, pour, work = args
    cfg = DemConfig(theta=theta, n=n, bottom_diameter=bottom, pour_diameter_D=pour, times=(0.0,),
                    seed=ENTROPY, spawn_key=(k,), dump=False)
    real, shipped, restored = (work / f"s{k:03d}_{x}" for x in ("real", "tables", "restored"))
    t0 = time.perf_counter()
    run_dem(cfg, real, progress=False)
    if not (shipped / "shipped.json").exists():
        ship_run(real, shipped, command="validation/dem_restored_lift_ensemble.py")
    if not (restored / "state.json").exists():
        restore_shipped(shipped, restored)
    for folder in (real, restored):
        lift_clusters(folder, t=0.0, config=LiftConfig(mode="plain"), progress=False)
    lifts = [load_lift(f / "lift_t0.000000") for f in (real, restored)]
    if not np.array_equal(lifts[0].in_container_edges, lifts[1].in_container_edges):
        raise SystemExit(f"seed {k}: the restored snapshot's network differs from the run's")
    a, b = (_describe(lf) for lf in lifts)
    print(f"seed {k}: real S1 {a['S1']:.3f} <k> {a['mean_degree']:.3f} clusters {a['clusters']}; restored S1 "
          f"{b['S1']:.3f} <k> {b['mean_degree']:.3f} clusters {b['clusters']} ({time.perf_counter() - t0:.0f} s)",
          flush=True)
    return {"seed": k, "real": a, "restored": b}


def summarize(pairs: list[dict]) -> dict:
    out = {}
    for q in QUANTITIES:
        d = np.array([p["restored"][q] - p["real"][q] for p in pairs], float)
        row = {"pairs": len(d), "mean_difference": float(d.mean()),
               "mean_real": float(np.mean([p["real"][q] for p in pairs])),
               "restored_lower": int((d < 0).sum()), "restored_higher": int((d > 0).sum()), "ties": int((d == 0).sum())}
        if len(d) > 1:
            row["se"] = float(d.std(ddof=1) / np.sqrt(len(d)))
            row["sd_of_difference"] = float(d.std(ddof=1))
        if np.any(d != 0):
            row["wilcoxon_p"] = float(stats.wilcoxon(d[d != 0]).pvalue)
        out[q] = row
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=150)
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--theta", type=float, default=20.0)
    ap.add_argument("--bottom", type=float, default=34.0, help="funnel floor diameter (d; the paper's 34)")
    ap.add_argument("--pour", type=float, default=9.0, help="pour cylinder diameter (D; the paper's 9)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", type=Path, default=Path("results/dem_restored_lift_ensemble"))
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "dem_restored_lift_ensemble.json")
    args = ap.parse_args()
    if args.seeds < 1:
        ap.error(f"--seeds {args.seeds}: at least one seed")
    jobs = [(k, args.n, args.theta, args.bottom, args.pour, args.work) for k in range(args.seeds)]
    t0 = time.perf_counter()
    pairs = []
    with ProcessPoolExecutor(args.workers) as ex:
        for fut in as_completed([ex.submit(pair, j) for j in jobs]):
            pairs = sorted(pairs + [fut.result()], key=lambda p: p["seed"])
            # written after every pair: a cut ensemble keeps what it finished
            res = {"entropy": ENTROPY, "n": args.n, "theta": args.theta, "bottom_diameter": args.bottom,
                   "pour_diameter_D": args.pour, "lift_mode": "plain", "workers": args.workers,
                   "seeds_asked": args.seeds, "wall_s": time.perf_counter() - t0, "pairs": pairs,
                   "summary": summarize(pairs)}
            write_json(args.out, res)
    for q, r in res["summary"].items():
        print(f"{q}: restored - real {r['mean_difference']:+.4g} +- {r.get('se', float('nan')):.2g} "
              f"(real mean {r['mean_real']:.4g}); restored lower in {r['restored_lower']}, higher in "
              f"{r['restored_higher']} of {r['pairs']}; Wilcoxon p {r.get('wilcoxon_p', float('nan')):.3g}")


if __name__ == "__main__":
    main()
