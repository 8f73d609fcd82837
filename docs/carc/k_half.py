"""k_1/2(theta) of the C-arc model in the paper's setting (non-periodic cubes, N = 4000).

For each opening angle and density, TRIALS samples (SeedSequence(ENTROPY, spawn_key=(angle index,
density index, trial))); the clusters are those of the arc links (criterion a or b), the degree is
counted in Hopf links: all of them (k_hopf, the in-container degree) and those inside an arc
cluster (k_within, the analogue of a lifted network, whose clusters are the mechanically bonded
ones).  k_1/2 is where the trial-averaged S1 of the arc clusters crosses 1/2 (linear
interpolation between grid points), read off both degree curves.  Writes one CSV of every trial
and one of k_1/2 per angle.

    PYTHONPATH=src python docs/carc/k_half.py OUT_DIR [criterion] [trials]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.carc import carc_name
from tanglenet.clusters import label_clusters
from tanglenet.io import write_table
from tanglenet.models import sample
from tanglenet.random import seed_sequence
from tanglenet.shapes import get_shape

ENTROPY = 20260420
ANGLES = (0.0, 20.0, 33.0, 46.0, 59.0, 72.0, 98.0, 112.0, 125.0, 138.0, 151.0)
N = 4000
HOPF_DENSITIES = np.round(np.arange(1.4, 12.01, 0.15), 3)  # eta_ring = n pi D^3/3
#: an angle's density scan stops once the trial-averaged S1 has been above this at two densities in a
#: row (the crossing of 1/2 is then behind it); spawn keys are grid indices, so a longer grid leaves
#: the samples of the shorter one unchanged
STOP_S1 = 0.6


def run(out: Path, criterion: str, trials: int):
    rows = []
    ring = get_shape("ring")
    for a, theta in enumerate(ANGLES):
        model = carc_name(theta, criterion)
        shape = get_shape(model)
        above = 0
        for p, eta_h in enumerate(HOPF_DENSITIES):
            if above >= 2:
                break
            s1_here = []
            for r in range(trials):
                s = sample(model, N, float(eta_h * shape.survival),
                           rng=np.random.SeedSequence(ENTROPY, spawn_key=(a, p, r)))
                hopf = ring.links(s.positions, s.normals[:, :3], box=s.box)
                lab = s.labels
                within = int(np.count_nonzero(lab[hopf[:, 0]] == lab[hopf[:, 1]]))
                rows.append({"theta": theta, "criterion": criterion, "eta_hopf": float(eta_h), "trial": r,
                             "S1": s.summary.S1, "k_arc": s.summary.mean_degree, "k_hopf": 2 * len(hopf) / N,
                             "k_within": 2 * within / N})
                s1_here.append(s.summary.S1)
            above = above + 1 if np.mean(s1_here) > STOP_S1 else 0
    df = pd.DataFrame(rows)
    write_table(out / f"k_half_trials_{criterion}.csv", df)
    res = []
    for theta, g in df.groupby("theta"):
        m = g.groupby("eta_hopf")[["S1", "k_hopf", "k_within", "k_arc"]].mean().reset_index()
        s1 = m["S1"].to_numpy()
        k = int(np.argmax(s1 >= 0.5))
        if k == 0:
            res.append({"theta": theta, "k_half_hopf": np.nan, "k_half_within": np.nan})
            continue
        f = (0.5 - s1[k - 1]) / (s1[k] - s1[k - 1])
        at = {c: float(m[c].iloc[k - 1] + f * (m[c].iloc[k] - m[c].iloc[k - 1]))
              for c in ("eta_hopf", "k_hopf", "k_within", "k_arc")}
        res.append({"theta": theta, "criterion": criterion, "trials": trials, "n": N,
                    "k_half_hopf": at["k_hopf"], "k_half_within": at["k_within"], "k_half_arc": at["k_arc"],
                    "eta_hopf_half": at["eta_hopf"]})
    table = pd.DataFrame(res)
    write_table(out / f"k_half_{criterion}.csv", table)
    return table


if __name__ == "__main__":
    folder = Path(sys.argv[1])
    folder.mkdir(parents=True, exist_ok=True)
    print(run(folder, sys.argv[2] if len(sys.argv) > 2 else "a", int(sys.argv[3]) if len(sys.argv) > 3 else 8)
          .to_string())
