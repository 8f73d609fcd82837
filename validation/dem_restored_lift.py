"""Does a lift of a run restored from its shipped tables lift what the original run lifts?

The N = 1400 and 4000 lifts (longruns/) start from shipped tables (``tanglenet dem restore``: ring
frames of the snapshot, zero velocities, no contact histories), relaxed, then lifted.  Here the same
is done with a run whose lift from the real LAMMPS state is shipped: ``n500_theta20_r0`` at t = 0
(session 14: the run made again from its manifest, identical snapshot, lifted from its restart).
Restored with ``restore_shipped(..., upto=T)`` and lifted in plain mode as the long runs are; the two
lifts of one packing are compared: cluster count, lifted S1, S2, chi, <k>, the fraction of the
in-container links kept, the Jaccard overlap of the lifted link sets and of the largest clusters, and
the first cluster sizes in lift order.  (No chaos control: two lifts from the same LAMMPS restart are
identical on one machine; a perturbed one would cost another lift.)  Writes
validation/results/dem_restored_lift.json.  About 1 h of one core (N = 500, t = 0).

    python validation/dem_restored_lift.py [--run n500_theta20_r0] [--time 0] [--work DIR] [--lifted RUN_DIR]

``--lifted`` takes a restored run folder already lifted (``tanglenet dem restore NAME --out DIR
--upto T`` and ``tanglenet dem lift DIR --time T --plain``) instead of making one.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from tanglenet.dem.lift import LiftConfig, lift_clusters
from tanglenet.dem.portable import restore_shipped
from tanglenet.dem.results import load_lift
from tanglenet.dem.run import snapshot_name
from tanglenet.dem.shipped import shipped_root
from tanglenet.io import write_json


def _edge_set(edges) -> set:
    return {(int(min(i, j)), int(max(i, j))) for i, j in edges}


def _jaccard(a: set, b: set) -> float:
    return len(a & b) / len(a | b) if a | b else 1.0


def _largest(lf) -> set:
    k = int(lf.clusters.sort_values("size", ascending=False).cluster.iloc[0])
    return set(lf.members.loc[lf.members.cluster == k, "particle"].astype(int))


def describe(lf) -> dict:
    s = lf.summary
    kept = len(lf.edges) / len(lf.in_container_edges) if lf.in_container_edges is not None else None
    return {"clusters": len(lf.clusters), "largest": int(lf.clusters["size"].max()), "S1": s["S1"], "S2": s["S2"],
            "chi": s["chi"], "mean_degree": s["mean_degree"], "num_links": int(len(lf.edges)),
            "links_kept": kept, "first_sizes": lf.clusters["size"].astype(int).tolist()[:15],
            "steps": int(lf.clusters["steps"].sum()), "wall_s": float(lf.clusters["wall_s"].sum())}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="n500_theta20_r0")
    ap.add_argument("--time", type=float, default=0.0)
    ap.add_argument("--work", type=Path, default=Path("results/dem_restored_lift"))
    ap.add_argument("--lifted", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "dem_restored_lift.json")
    args = ap.parse_args()
    name = f"lift_{snapshot_name(args.time)}"
    shipped = shipped_root() / args.run
    original = load_lift(shipped / name)
    folder = args.lifted
    if folder is None:
        folder = args.work / args.run
        if not (folder / "state.json").exists():
            restore_shipped(args.run, folder, upto=args.time)
        t0 = time.perf_counter()
        lift_clusters(folder, t=args.time, config=LiftConfig(mode="plain"), progress=False)
        print(f"lifted in {time.perf_counter() - t0:.0f} s")
    restored = load_lift(folder / name)
    if restored.n != original.n:
        raise SystemExit(f"{folder} has N = {restored.n}, the shipped {args.run} N = {original.n}")
    if not np.array_equal(restored.in_container_edges, original.in_container_edges):
        raise SystemExit("the restored snapshot's in-container network differs from the shipped one")
    a, b = _edge_set(original.edges), _edge_set(restored.edges)
    res = {"run": args.run, "t": args.time, "n": original.n, "in_container_links": int(len(original.in_container_edges)),
           "original": describe(original) | {"source": "shipped lift (from the LAMMPS restart)"},
           "restored": describe(restored) | {"source": f"{folder} (restore_shipped, plain lift)"},
           "lifted_links_jaccard": _jaccard(a, b), "lifted_links_common": len(a & b),
           "largest_cluster_jaccard": _jaccard(_largest(original), _largest(restored))}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json(args.out, res)
    for key in ("original", "restored"):
        r = res[key]
        print(f"{key:9s} clusters {r['clusters']:4d}  largest {r['largest']:4d}  S1 {r['S1']:.3f}  "
              f"<k> {r['mean_degree']:.3f}  links kept {r['links_kept']:.3f}  first {r['first_sizes'][:8]}")
    print(f"lifted links: Jaccard {res['lifted_links_jaccard']:.3f} ({res['lifted_links_common']} common); "
          f"largest clusters: Jaccard {res['largest_cluster_jaccard']:.3f}")


if __name__ == "__main__":
    main()
