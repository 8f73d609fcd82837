"""Does a lift of a run restored from its shipped tables lift what the original run lifts?

The N = 1400 and 4000 lifts (longruns/) start from shipped tables (``tanglenet dem restore``: ring
frames of the snapshot, zero velocities, no contact histories), relaxed, then lifted.  Here the same
is done with a run whose lift from the real LAMMPS state is shipped: ``n500_theta20_r0`` at t = 0
(session 14: the run made again from its manifest, identical snapshot, lifted from its restart).
Restored with ``restore_shipped(..., upto=T)`` and lifted in plain mode as the long runs are; the two
lifts of one packing are compared: cluster count, lifted S1, S2, chi, <k>, the fraction of the
in-container links that survive in the lifted network and the new ones, the Jaccard overlap of the lifted link sets and of the largest clusters, and
the first cluster sizes in lift order.  Two lifts from the same LAMMPS restart are identical on one
machine, so the chaos control (``--control``) is the run made again from its manifest to T
(deterministic: its snapshot is checked against the shipped one), lifted from its own LAMMPS restart,
contact histories kept, with one particle (``--nudge-mol``, default molecule 1) moved by 1e-10 d when
the lift starts: how far two lifts of one packing part by chaos alone.  ``--restored-nudge MOL``: one
more restored lift, with molecule MOL moved 1e-10 d (the chaos within restored lifts).  Writes
validation/results/dem_restored_lift.json: one case per shipped run and time (other cases, and lifts of the
same case collected before, are kept) and a summary of restored minus real-state lifts over the cases.  About 1 h of one core per
lift (N = 500, t = 0).

    python validation/dem_restored_lift.py [--run n500_theta20_r0] [--time 0] [--work DIR] [--lifted RUN_DIR]
                                           [--control [--base RUN_DIR] [--nudge-mol M]] [--restored-nudge M]

``--lifted`` takes a restored run folder already lifted (``tanglenet dem restore NAME --out DIR
--upto T`` and ``tanglenet dem lift DIR --time T --plain``) instead of making one; ``--base`` a run
folder of the run made again (its t = T restart) for the control.
"""

import argparse
import dataclasses
import fcntl
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.dem.config import stored_config
from tanglenet.dem.lift import LiftConfig, lift_clusters
from tanglenet.dem.portable import restore_shipped
from tanglenet.dem.results import load_lift
from tanglenet.dem.run import DemRun, run_dem, snapshot_name
from tanglenet.dem.shipped import shipped_root
from tanglenet.io import read_json, write_json


def _edge_set(edges) -> set:
    return {(int(min(i, j)), int(max(i, j))) for i, j in edges}


def _jaccard(a: set, b: set) -> float:
    return len(a & b) / len(a | b) if a | b else 1.0


def _largest(lf) -> set:
    k = int(lf.clusters.sort_values("size", ascending=False).cluster.iloc[0])
    return set(lf.members.loc[lf.members.cluster == k, "particle"].astype(int))


def describe(lf) -> dict:
    s = lf.summary
    ic = _edge_set(lf.in_container_edges)
    lifted = _edge_set(lf.edges)
    return {"clusters": len(lf.clusters), "largest": int(lf.clusters["size"].max()), "S1": s["S1"], "S2": s["S2"],
            "chi": s["chi"], "mean_degree": s["mean_degree"], "num_links": int(len(lf.edges)),
            "links_ratio": len(lifted) / len(ic), "in_container_links_surviving": len(lifted & ic),
            "new_links": len(lifted - ic), "first_sizes": lf.clusters["size"].astype(int).tolist()[:15],
            "steps": int(lf.clusters["steps"].sum()), "wall_s": float(lf.clusters["wall_s"].sum())}


def control_lift(shipped: Path, t: float, base: Path | None, folder: Path, mol: int = 1) -> Path:
    """The run made again to ``t`` (or ``base``), copied to ``folder`` and lifted with molecule ``mol`` moved by
    1e-10 d at the lift's start (histories kept)."""
    if base is None:
        base = folder.with_name(folder.name + "_base")
        if not (base / "state.json").exists():
            params = read_json(shipped / "manifest.json")["params"]
            # the shipped run's snapshot times up to t: made as it was made (then checked identical below)
            times = tuple(x for x in read_json(shipped / "shipped.json")["times"] if x <= t + 1e-9)
            run_dem(dataclasses.replace(stored_config(params), times=times), base, progress=False)
    name = snapshot_name(t)
    a, b = (pd.read_parquet(f / "snapshots" / f"{name}.parquet") for f in (shipped, base))
    cols = ["x", "y", "z", "nx", "ny", "nz"]
    diff = float(np.abs(a[cols].to_numpy() - b[cols].to_numpy()).max())
    if diff > 1e-9:
        raise SystemExit(f"{base}: the run made again differs from the shipped snapshot by {diff:g} d")
    if not (folder / "state.json").exists():
        shutil.copytree(base, folder, ignore=shutil.ignore_patterns("lift_t*", ".lock"))
    return nudged_lift(folder, t, mol)


def nudged_lift(folder: Path, t: float, mol: int) -> Path:
    """Lift ``folder`` from its snapshot at ``t`` with molecule ``mol`` moved by 1e-10 d in x when the lift
    starts (from the snapshot's restart, or its bodies table when there is none); a resume of the lift
    is not moved again."""
    name = snapshot_name(t)
    real = DemRun.open_restart

    def nudged(self, restart, *, shake_start, frozen_z=None):
        how = real(self, restart, shake_start=shake_start, frozen_z=frozen_z)
        if Path(restart).name == f"{name}.restart":   # the lift's start (not a resume of it)
            self.cmds(["run 0 post no", f"group nudge molecule {int(mol)}",
                       "displace_atoms nudge move 1e-10 0 0 units box", "group nudge delete"])
            self._pre = True
        return how

    DemRun.open_restart = nudged
    try:
        lift_clusters(folder, t=t, config=LiftConfig(mode="plain"), progress=False)
    finally:
        DemRun.open_restart = real
    return folder


def case_key(run: str, t: float) -> str:
    return f"{run} t={t:g}"


def _groups(case: dict) -> tuple[list[dict], list[dict]]:
    """(lifts from the real LAMMPS state: the shipped one and the controls, lifts of restored tables)."""
    real = [case["original"]] + [case[k] for k in sorted(case) if k.startswith("control")]
    restored = [case[k] for k in sorted(case) if k == "restored" or k.startswith("restored_")]
    return real, restored


def summarize(cases: dict) -> dict:
    """Restored minus real-state lifts, per quantity, over every case (packing and time).

    Per case: the mean of its restored lifts less the mean of its real-state lifts.  Over the cases:
    the mean of those differences, its standard error from their scatter (two cases or more), and one
    from the scatter of lifts of one packing within a group (the chaos: pooled over the groups with two
    lifts or more), which needs no assumption that the cases share a bias."""
    out = {}
    for q in ("S1", "mean_degree", "clusters", "largest", "chi"):
        diffs, ss, dof, var_factor = [], 0.0, 0, 0.0
        for c in cases.values():
            real, rest = _groups(c)
            if not rest:
                continue
            x, y = np.array([r[q] for r in real], float), np.array([r[q] for r in rest], float)
            diffs.append(float(y.mean() - x.mean()))
            ss += float(((x - x.mean()) ** 2).sum() + ((y - y.mean()) ** 2).sum())
            dof += len(x) + len(y) - 2
            var_factor += 1 / len(x) + 1 / len(y)
        if not diffs:
            continue
        d = np.array(diffs)
        row = {"cases": len(d), "mean_difference": float(d.mean()), "differences": diffs}
        if len(d) > 1:
            row["se_between_cases"] = float(d.std(ddof=1) / np.sqrt(len(d)))
        if dof > 0:
            sd = np.sqrt(ss / dof)
            row |= {"chaos_sd": float(sd), "chaos_dof": dof, "se_chaos": float(sd * np.sqrt(var_factor) / len(d))}
        out[q] = row
    return out


def update_results(path: Path, key: str, case: dict) -> dict:
    """Put ``case`` under ``key`` in the results file (other cases kept; a file of the one-case layout of
    session 15 is taken as its case), recompute the summary, write atomically under a lock."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        res = read_json(path) if path.exists() else {}
        if "cases" not in res:
            res = {"cases": {case_key(res["run"], res["t"]): res}} if "run" in res else {"cases": {}}
        old = res["cases"].get(key, {})
        res["cases"][key] = old | case   # lifts collected before are kept
        res["summary"] = summarize(res["cases"])
        write_json(path, res)
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="n500_theta20_r0")
    ap.add_argument("--time", type=float, default=0.0)
    ap.add_argument("--work", type=Path, default=Path("results/dem_restored_lift"))
    ap.add_argument("--lifted", type=Path, default=None)
    ap.add_argument("--control", action="store_true", help="also the perturbed lift from the LAMMPS restart")
    ap.add_argument("--base", type=Path, default=None)
    ap.add_argument("--nudge-mol", type=int, default=1, help="the control's moved molecule (1: key 'control', "
                                                             "else 'control_m<M>')")
    ap.add_argument("--restored-nudge", type=int, default=None, help="one more restored lift, this molecule moved")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "dem_restored_lift.json")
    args = ap.parse_args()
    name = f"lift_{snapshot_name(args.time)}"
    shipped = shipped_root() / args.run
    original = load_lift(shipped / name)
    extra = {}   # (first: --lifted may name a lift that is still running)
    if args.control:
        key = "control" if args.nudge_mol == 1 else f"control_m{args.nudge_mol}"
        f = control_lift(shipped, args.time, args.base, args.work / f"{args.run}_{key}", args.nudge_mol)
        extra[key] = (load_lift(f / name), f"the run made again, lifted from its restart with molecule "
                                           f"{args.nudge_mol} moved 1e-10 d")
    if args.restored_nudge is not None:
        key = f"restored_m{args.restored_nudge}"
        f = args.work / f"{args.run}_{key}"
        if not (f / "state.json").exists():
            restore_shipped(args.run, f, upto=args.time)
        extra[key] = (load_lift(nudged_lift(f, args.time, args.restored_nudge) / name),
                      f"restore_shipped, plain lift, molecule {args.restored_nudge} moved 1e-10 d")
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
    case = {"run": args.run, "t": args.time, "n": original.n,
            "in_container_links": int(len(original.in_container_edges)),
            "original": describe(original) | {"source": "shipped lift (from the LAMMPS restart)"}}
    cases = {"restored": (restored, f"{folder} (restore_shipped, plain lift)")}
    cases |= extra
    a = _edge_set(original.edges)
    for key, (lf, source) in cases.items():
        b = _edge_set(lf.edges)
        case[key] = describe(lf) | {"source": source, "lifted_links_jaccard": _jaccard(a, b),
                                    "lifted_links_common": len(a & b),
                                    "largest_cluster_jaccard": _jaccard(_largest(original), _largest(lf))}
    res = update_results(args.out, case_key(args.run, args.time), case)
    print(f"restored - real state (every case in {args.out.name}):")
    for q, v in res["summary"].items():
        print(f"  {q}: " + ", ".join(f"{k} {x:.4g}" if isinstance(x, float) else f"{k} {x}" for k, x in v.items()))
    res = res["cases"][case_key(args.run, args.time)]
    for key in ["original", "restored"] + sorted(k for k in res if k.startswith(("control", "restored_"))):
        r = res[key]
        line = (f"{key:9s} clusters {r['clusters']:4d}  largest {r['largest']:4d}  S1 {r['S1']:.3f}  "
                f"<k> {r['mean_degree']:.3f}  links {r['num_links']} ({r['in_container_links_surviving']} in-container ones, "
                f"{r['new_links']} new)  first {r['first_sizes'][:8]}")
        if key != "original":
            line += (f"  vs original: lifted links Jaccard {r['lifted_links_jaccard']:.3f}, largest cluster Jaccard "
                     f"{r['largest_cluster_jaccard']:.3f}")
        print(line)


if __name__ == "__main__":
    main()
