"""Is the DEM's S1 excess over the ring CP model carried by its degree distribution?

The in-container networks of the shipped theta = 20 deg runs have a larger S1 than the ring CP model at
the same N and <k> (validation/dem_vs_ring_cp.py) and a narrower, sub-Poissonian degree distribution
(var(k)/<k> 0.65-0.74, half the ring model's isolated particles; docs/dem.md).  This takes each
shipped snapshot's degree sequence and draws random graphs with exactly those degrees (the
configuration model: stubs matched uniformly at random, self-loops and repeated pairs erased, which
removes 0.04-0.5 % of the links at theta = 20 deg, up to 1.4 % at 112 deg; recorded per snapshot), 200 per snapshot, and compares their S1 with the
DEM's, with random graphs of the same N and number of links (ER, Poisson degrees), and with the ring CP
curve of validation/results/dem_vs_ring_cp.json (walled cube, same N, interpolated at the
snapshot's <k>; run that script first).  If the configuration model gives the DEM's S1, the
excess is a property of the degree sequence (which particles have how many links), not of how the
links are arranged beyond it.

Seeds: SeedSequence(20261222, spawn_key=(run index, snapshot index, sample)), ER from spawn key
(run index, snapshot index, sample, 1).  Writes validation/results/dem_degree_sequence.json and
prints the table.

    python validation/dem_degree_sequence.py
"""

from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.clusters import label_clusters
from tanglenet.dem.shipped import shipped_runs
from tanglenet.io import jsonable, read_json, write_json
from tanglenet.models import sample

ENTROPY = 20261222
SAMPLES = 200
HERE = Path(__file__).parent


def s1_of(n: int, edges: np.ndarray) -> float:
    """Largest-cluster fraction of a graph on n nodes."""
    _, sizes = label_clusters(n, edges)
    return float(sizes.max()) / n if len(sizes) else 0.0


def configuration_edges(degrees: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One erased configuration-model graph with the given degrees (edges i < j, no repeats)."""
    stubs = np.repeat(np.arange(len(degrees)), degrees)
    rng.shuffle(stubs)
    if len(stubs) % 2:
        stubs = stubs[:-1]
    e = stubs.reshape(-1, 2)
    e = np.sort(e, axis=1)
    e = e[e[:, 0] != e[:, 1]]
    return np.unique(e, axis=0)


def main() -> None:
    ring = read_json(HERE / "results" / "dem_vs_ring_cp.json")["curves"]
    rows = []
    for r_i, info in enumerate(shipped_runs()):
        folder = Path(info["folder"])
        n = int(info["n"])
        obs = pd.read_csv(folder / "observables.csv")
        curve = ring.get(str(n))
        for s_i, o in enumerate(obs.itertuples()):
            net = folder / "networks" / f"t{o.t:.6f}.parquet"
            if not net.exists():
                continue
            e = pd.read_parquet(net)[["i", "j"]].to_numpy(dtype=np.int64)
            deg = np.bincount(e.ravel(), minlength=n)
            conf, er, lost = [], [], []
            for k in range(SAMPLES):
                rng = np.random.default_rng(np.random.SeedSequence(ENTROPY, spawn_key=(r_i, s_i, k)))
                ce = configuration_edges(deg, rng)
                lost.append(1.0 - len(ce) / len(e))
                conf.append(s1_of(n, ce))
                er.append(sample("er", n, 2 * len(e) / n, rng=np.random.SeedSequence(ENTROPY, spawn_key=(r_i, s_i, k, 1)))
                          .summary.S1)
            kmean = 2 * len(e) / n
            ks = np.asarray(curve["mean_degree"]) if curve else None
            inside = curve is not None and ks[0] <= kmean <= ks[-1]
            rows.append({"run": folder.name, "n": n, "theta": float(info["theta"]), "t": float(o.t),
                         "mean_degree": kmean, "var_over_mean": float(deg.var() / deg.mean()),
                         "n1": float(np.mean(deg == 0)), "S1_dem": s1_of(n, e),
                         "S1_config": float(np.mean(conf)), "S1_config_sem": float(np.std(conf, ddof=1) / np.sqrt(SAMPLES)),
                         "S1_er": float(np.mean(er)), "S1_er_sem": float(np.std(er, ddof=1) / np.sqrt(SAMPLES)),
                         "S1_ring_cp": float(np.interp(kmean, ks, curve["S1"])) if inside else np.nan,
                         "links_erased": float(np.mean(lost))})
    df = pd.DataFrame(rows)
    table = (df[df["theta"] == 20.0].groupby(["n", "t"])
             .agg(mean_degree=("mean_degree", "mean"), var_over_mean=("var_over_mean", "mean"),
                  n1=("n1", "mean"), S1_dem=("S1_dem", "mean"), S1_config=("S1_config", "mean"),
                  S1_er=("S1_er", "mean"), S1_ring_cp=("S1_ring_cp", "mean"), seeds=("S1_dem", "size"))
             .reset_index())
    print(table.round(3).to_string(index=False))
    write_json(HERE / "results" / "dem_degree_sequence.json", jsonable({
        "entropy": ENTROPY, "samples": SAMPLES, "snapshots": df.to_dict("records"),
        "table_theta20": table.to_dict("records")}))


if __name__ == "__main__":
    main()
