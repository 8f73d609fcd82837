"""In-container DEM networks: which Hopf links are arc links? (docs/carc.md, part 3 of issue 19)

For each run folder (RUNS/theta*_r*/) and snapshot, the opening directions follow from the recorded
ring centres and centres of mass (tanglenet.dem.particles.opening_directions); the Hopf links are
recomputed (they must equal networks/*.parquet) and filtered by criteria (a) and (b).  The fraction
of Hopf links that are arc links is compared with (1 - alpha/pi)^2, its value for openings
uniform in the ring plane and independent of the links (the C-arc model).  Writes a CSV.

    PYTHONPATH=src python docs/carc/dem_incontainer.py RUNS OUT.csv
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.clusters import label_clusters
from tanglenet.dem.particles import opening_directions
from tanglenet.geometry import Box, gap_cosines, gap_half_angle
from tanglenet.io import write_table
from tanglenet.neighbors import arc_orientations, find_arc_links, find_links, sort_edges
from tanglenet.observables import cluster_summary


def rows(runs: Path):
    for run in sorted(runs.glob("theta*_r*")):
        man = json.loads((run / "manifest.json").read_text())["params"]
        theta, ring_d = float(man["theta"]), float(man["ring_diameter"])
        ratio = 1.0 / ring_d  # sphere diameter d = 1
        for snap in sorted((run / "snapshots").glob("t*.parquet")):
            s = pd.read_parquet(snap)
            pos = s[["x", "y", "z"]].to_numpy()
            nrm = s[["nx", "ny", "nz"]].to_numpy()
            com = s[["com_x", "com_y", "com_z"]].to_numpy()
            u = opening_directions(pos, nrm, com)
            lo, hi = pos.min(axis=0), pos.max(axis=0)
            box = Box(tuple((hi - lo) * (1 + 1e-9) + 1e-9), origin=tuple(lo))
            hopf = sort_edges(find_links(pos, nrm, box=box, kind="ring", radius=ring_d / 2))
            stored = pd.read_parquet(run / "networks" / snap.name)[["i", "j"]].to_numpy()
            same = np.array_equal(hopf.astype(np.int64), sort_edges(stored).astype(np.int64))
            n = len(pos)
            out = {"run": run.name, "theta": theta, "t": float(snap.stem[1:]), "n": n, "hopf_links": len(hopf),
                   "hopf_equals_stored": same, "S1_hopf": cluster_summary(label_clusters(n, hopf)[1], n, len(hopf)).S1}
            for crit in ("a", "b"):
                alpha = gap_half_angle(theta, crit, thickness_ratio=ratio)
                ori = arc_orientations(nrm, u, gap_cosines(alpha))
                arc = find_arc_links(pos, ori, box=box, radius=ring_d / 2)
                out[f"arc_links_{crit}"] = len(arc)
                out[f"fraction_{crit}"] = len(arc) / max(len(hopf), 1)
                out[f"random_openings_{crit}"] = float((1 - alpha / np.pi) ** 2)
                out[f"S1_{crit}"] = cluster_summary(label_clusters(n, arc)[1], n, len(arc)).S1
            yield out


if __name__ == "__main__":
    table = pd.DataFrame(list(rows(Path(sys.argv[1]))))
    write_table(Path(sys.argv[2]), table)
    print(table.to_string())
    g = table.groupby(["theta", "t"])
    agg = g.agg(hopf=("hopf_links", "sum"), a=("arc_links_a", "sum"), b=("arc_links_b", "sum"),
                rand_a=("random_openings_a", "first"), rand_b=("random_openings_b", "first"))
    agg["fraction_a"] = agg["a"] / agg["hopf"]
    agg["fraction_b"] = agg["b"] / agg["hopf"]
    print(agg.to_string())
