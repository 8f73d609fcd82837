"""In-container S1 of the shipped DEM runs against the ring CP model at the same <k> and N.

The paper (Fig. 3a) finds that the in-container S1(<k>) of N = 4000 C-particles follows the ring
CP curve.  This compares every shipped snapshot (tanglenet/data/dem) with the ring CP model of the
same N in a walled cube: 200 configurations (100 for N > 1400) per eta on eta = 1.6 ... 4.6 (step
0.1), S1 and <k> averaged per eta, S1 interpolated linearly in <k>; a snapshot whose <k> lies
outside the curve's range gets NaN.  Seeds: SeedSequence(20261221, spawn_key=(N, eta index,
configuration)).  Writes validation/results/dem_vs_ring_cp.json and prints the table.

    python validation/dem_vs_ring_cp.py
"""

from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.dem.shipped import shipped_runs
from tanglenet.io import jsonable, write_json
from tanglenet.models import sample
from tanglenet.observables import build_graph, largest_cluster_fraction

ENTROPY = 20261221
ETAS = np.round(np.arange(1.6, 4.61, 0.1), 3)  # to 4.6 since session 10 (t = 4, 8 s snapshots)


def ring_curve(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean <k>, mean S1 and its standard error per eta for N rings in a walled cube."""
    reps = 200 if n <= 1400 else 100
    ks, s1, s1_err = [], [], []
    for i, eta in enumerate(ETAS):
        kk, ss = [], []
        for j in range(reps):
            smp = sample("ring", n, float(eta), rng=np.random.SeedSequence(ENTROPY, spawn_key=(n, i, j)))
            kk.append(2 * len(smp.edges) / n)
            ss.append(largest_cluster_fraction(build_graph(n, smp.edges)))
        ks.append(np.mean(kk))
        s1.append(np.mean(ss))
        s1_err.append(np.std(ss, ddof=1) / np.sqrt(reps))
    return np.array(ks), np.array(s1), np.array(s1_err)


def main() -> None:
    runs = shipped_runs()
    curves = {n: ring_curve(n) for n in sorted({int(r["n"]) for r in runs})}
    rows = []
    for info in runs:
        ks, s1, _ = curves[int(info["n"])]
        obs = pd.read_csv(Path(info["folder"]) / "observables.csv")
        for r in obs.itertuples():
            inside = ks[0] <= r.mean_degree <= ks[-1]
            rows.append({"run": Path(info["folder"]).name, "n": int(info["n"]), "theta": float(info["theta"]),
                         "t": float(r.t), "mean_degree": float(r.mean_degree), "S1_dem": float(r.S1),
                         "S1_ring_cp": float(np.interp(r.mean_degree, ks, s1)) if inside else np.nan})
    df = pd.DataFrame(rows)
    df["diff"] = df["S1_dem"] - df["S1_ring_cp"]
    # the fraction outside the giant cluster: ring CP over DEM (the S1 difference shrinks as both near 1)
    df["outside_ratio"] = (1.0 - df["S1_ring_cp"]) / (1.0 - df["S1_dem"])
    table = (df.groupby(["n", "theta", "t"])
               .agg(mean_degree=("mean_degree", "mean"), S1_dem=("S1_dem", "mean"), S1_ring_cp=("S1_ring_cp", "mean"),
                    diff=("diff", "mean"), diff_sem=("diff", "sem"), outside_ratio=("outside_ratio", "mean"),
                    seeds=("diff", "size")).reset_index())
    print(table.round(3).to_string(index=False))
    write_json(Path(__file__).parent / "results" / "dem_vs_ring_cp.json", jsonable({
        "entropy": ENTROPY, "etas": ETAS.tolist(),
        "curves": {str(n): {"mean_degree": c[0].tolist(), "S1": c[1].tolist(), "S1_err": c[2].tolist()}
                   for n, c in curves.items()},
        "snapshots": df.to_dict("records"), "table": table.to_dict("records")}))


if __name__ == "__main__":
    main()
