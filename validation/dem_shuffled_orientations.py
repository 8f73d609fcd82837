"""Why the in-container S1 of the DEM lies above the ring CP model: the centres or the orientations?

validation/dem_vs_ring_cp.py finds the in-container S1 of the shipped DEM snapshots (theta = 20
deg) 0.10-0.24 above the ring CP model of the same N in a walled cube at the same <k>.  The DEM
differs from the model in two ways: where the centres are (a funnel, denser at the bottom, hard
cores) and how the normals are correlated with them and with each other.  This keeps each
snapshot's ring centres and replaces the normals

* ``permuted``: the snapshot's own normals in a random order (same orientation distribution, no
  correlation with position or with the neighbours);
* ``isotropic``: uniform random unit vectors (the model's orientations);

and links them by Eq. 5 with the ring radius scaled by f (0.55 ... 1.0; at f = 1 <k> is 2-2.5 times the DEM's) so that <k> brackets the
DEM's.  S1 (and the degree dispersion var(k)/<k>, the fraction of isolated particles P(0) and the
mean clustering coefficient) at the DEM's own <k> is interpolated linearly in <k> over the f grid (mean over DRAWS
draws per f; its standard error over the draws, interpolated alike, is ``S1_<mode>_se``; the
table's ``excess_permuted_sem`` is the standard error over seeds of S1_dem - S1_permuted).  If these S1 match the DEM's, the excess over the cube model comes from the
centres; if they match the cube model, from the orientation correlations.  Seeds:
SeedSequence(20261223, spawn_key=(run index, snapshot index, mode, f index, draw)).  Writes
validation/results/dem_shuffled_orientations.json and prints the table.

    python validation/dem_shuffled_orientations.py [--theta 20]
"""

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.clusters import label_clusters
from tanglenet.dem.shipped import shipped_runs
from tanglenet.geometry import Box, random_unit_vectors
from tanglenet.io import jsonable, write_json
from tanglenet.neighbors import find_links
from tanglenet.observables import build_graph, cluster_summary, mean_clustering

ENTROPY = 20261223
FACTORS = np.round(np.arange(0.55, 1.001, 0.05), 3)
DRAWS = 12
MODES = ("permuted", "isotropic")


def s1_k(pos, nrm, box, radius):
    """S1, <k> and the shape of the network: var(k)/<k> (1 for Poisson), the fraction of isolated
    particles P(0), the mean clustering coefficient."""
    e = find_links(pos, nrm, box=box, kind="ring", radius=radius)
    n = len(pos)
    deg = np.bincount(e.ravel(), minlength=n)
    shape = {"dispersion": float(deg.var() / deg.mean()) if deg.mean() > 0 else np.nan, "P0": float(np.mean(deg == 0)),
             "clustering": mean_clustering(build_graph(n, e))}
    return cluster_summary(label_clusters(n, e)[1], n, len(e)).S1, 2 * len(e) / n, shape


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--theta", type=float, default=None, help="only the runs of this opening angle")
    a = ap.parse_args()
    runs = [r for r in shipped_runs() if a.theta is None or float(r["theta"]) == a.theta]
    cube = {}
    ref = Path(__file__).parent / "results" / "dem_vs_ring_cp.json"
    if ref.exists():
        for row in json.loads(ref.read_text()).get("snapshots", []):
            cube[(row["run"], round(float(row["t"]), 6))] = row.get("S1_ring_cp")
    rows = []
    for ri, info in enumerate(runs):
        folder = Path(info["folder"])
        ring_d = float(json.loads((folder / "manifest.json").read_text())["params"]["ring_diameter"])
        obs = pd.read_csv(folder / "observables.csv")
        for si, snap_path in enumerate(sorted((folder / "snapshots").glob("t*.parquet"))):
            t = float(snap_path.stem[1:])
            s = pd.read_parquet(snap_path)
            pos = s[["x", "y", "z"]].to_numpy()
            nrm = s[["nx", "ny", "nz"]].to_numpy()
            lo, hi = pos.min(axis=0), pos.max(axis=0)
            box = Box(tuple((hi - lo) * (1 + 1e-9) + 1e-9), origin=tuple(lo))
            s1_dem, k_dem, shape_dem = s1_k(pos, nrm, box, ring_d / 2)
            o = obs[np.isclose(obs["t"], t)].iloc[0]
            assert abs(k_dem - o["mean_degree"]) < 1e-9 and abs(s1_dem - o["S1"]) < 1e-9, (folder, t)
            row = {"run": folder.name, "n": len(pos), "theta": float(info["theta"]), "t": t, "mean_degree": k_dem,
                   "S1_dem": s1_dem, "S1_ring_cp_cube": cube.get((folder.name, round(t, 6))),
                   **{f"{q}_dem": v for q, v in shape_dem.items()}}
            for mi, mode in enumerate(MODES):
                ks, ss, se, shp = [], [], [], []
                for fi, f in enumerate(FACTORS):
                    kk, sv, sh = [], [], []
                    for d in range(DRAWS):
                        rng = np.random.default_rng(np.random.SeedSequence(ENTROPY, spawn_key=(ri, si, mi, fi, d)))
                        nn = nrm[rng.permutation(len(nrm))] if mode == "permuted" else random_unit_vectors(len(nrm), rng=rng)
                        s1, k, sp = s1_k(pos, nn, box, f * ring_d / 2)
                        kk.append(k)
                        sv.append(s1)
                        sh.append(sp)
                    ks.append(np.mean(kk))
                    ss.append(np.mean(sv))
                    se.append(np.std(sv, ddof=1) / np.sqrt(DRAWS))
                    shp.append({q: float(np.mean([x[q] for x in sh])) for q in sh[0]})
                    if fi == int(np.argmin(np.abs(FACTORS - 1.0))):
                        row[f"mean_degree_{mode}_f1"] = float(np.mean(kk))
                        row[f"S1_{mode}_f1"] = float(np.mean(sv))
                ks, ss = np.array(ks), np.array(ss)
                inside = ks[0] <= k_dem <= ks[-1]
                row[f"S1_{mode}"] = float(np.interp(k_dem, ks, ss)) if inside else np.nan
                row[f"S1_{mode}_se"] = float(np.interp(k_dem, ks, se)) if inside else np.nan
                for q in shp[0]:
                    row[f"{q}_{mode}"] = float(np.interp(k_dem, ks, [x[q] for x in shp])) if inside else np.nan
            rows.append(row)
            print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()}, flush=True)
    df = pd.DataFrame(rows)
    df["excess_permuted"] = df["S1_dem"] - df["S1_permuted"]
    table = (df.groupby(["n", "theta", "t"])
               .agg(seeds=("S1_dem", "size"), mean_degree=("mean_degree", "mean"), S1_dem=("S1_dem", "mean"),
                    S1_permuted=("S1_permuted", "mean"), S1_isotropic=("S1_isotropic", "mean"),
                    excess_permuted=("excess_permuted", "mean"), excess_permuted_sem=("excess_permuted", "sem"),
                    draw_se_permuted=("S1_permuted_se", "mean"),
                    dispersion_dem=("dispersion_dem", "mean"), dispersion_permuted=("dispersion_permuted", "mean"),
                    P0_dem=("P0_dem", "mean"), P0_permuted=("P0_permuted", "mean"),
                    clustering_dem=("clustering_dem", "mean"), clustering_permuted=("clustering_permuted", "mean"),
                    S1_ring_cp_cube=("S1_ring_cp_cube", "mean"),
                    k_permuted_f1=("mean_degree_permuted_f1", "mean"), k_isotropic_f1=("mean_degree_isotropic_f1", "mean"))
               .reset_index())
    print(table.to_string(float_format=lambda v: f"{v:.3f}"))
    write_json(Path(__file__).parent / "results" / "dem_shuffled_orientations.json",
               jsonable({"entropy": ENTROPY, "factors": FACTORS.tolist(), "draws": DRAWS,
                         "snapshots": df.to_dict("records"), "table": table.to_dict("records")}, finite_only=True))


if __name__ == "__main__":
    main()
