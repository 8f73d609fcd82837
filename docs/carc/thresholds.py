"""eta_c(theta) of the C-arc model by periodic single-pass sweeps and wrapping (docs/carc.md).

For each opening angle, sweeps of sizes NS (SAMPLES each) in periodic cubes at the shape's largest
density; every sweep's draws come from SeedSequence(ENTROPY, spawn_key=(angle index, size index,
replica)).  One Parquet table per (criterion, angle) under OUT (resumable: a finished angle is
skipped), then tanglenet.fss.wrapping_threshold (kind "one": x, y, z averaged; censored sweeps
counted as wrapping beyond N).  Also runs the ring model (the theta = 0 reference).

    PYTHONPATH=src python docs/carc/thresholds.py OUT [criterion] [ns] [samples]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.carc import carc_name
from tanglenet.fss import wrapping_threshold
from tanglenet.io import jsonable, write_manifest, write_table
from tanglenet.random import seed_sequence
from tanglenet.shapes import get_shape
from tanglenet.sweep import sample_sweep

ENTROPY = 20260419
N_BOOT = 60  # bootstrap resamples of the crossing errors
ANGLES = (0.0, 20.0, 33.0, 46.0, 59.0, 72.0, 98.0, 112.0, 125.0, 138.0, 151.0)


def run(out: Path, criterion: str, ns, samples) -> pd.DataFrame:
    out.mkdir(parents=True, exist_ok=True)
    write_manifest(out, {"criterion": criterion, "ns": list(ns), "samples": list(samples), "angles": list(ANGLES),
                         "periodic": True, "spawn_key": "(angle index, size index, replica)"}, ENTROPY)
    summary = []
    for a, theta in enumerate(ANGLES):
        model = carc_name(theta, criterion)
        path = out / f"{model}.parquet"
        if not path.exists():
            rows = []
            t0 = time.perf_counter()
            for p, (n, k) in enumerate(zip(ns, samples)):
                for r in range(k):
                    rng = np.random.Generator(np.random.PCG64(seed_sequence(ENTROPY, (a, p, r))))
                    sw = sample_sweep(model, n, periodic=True, rng=rng)
                    rows.append({"theta": theta, "size": p, "n": n, "sample": r, "volume": sw.box.volume,
                                 "excluded_volume": sw.excluded_volume,
                                 **{f"first_wrap_{d}": int(v) for d, v in sw.first_wrap.items()}})
            write_table(path, pd.DataFrame(rows))
            print(f"{model}: {len(rows)} sweeps in {time.perf_counter() - t0:.0f} s", flush=True)
        df = pd.read_parquet(path)
        w = wrapping_threshold(df, kind="one", n_boot=N_BOOT, seed=a, censored="beyond")
        shape = get_shape(model)
        row = {"theta": theta, "criterion": criterion, "survival": shape.survival,
               "v_ex": shape.excluded_volume(), "eta_c_cross": w["crossing"]["eta_c"],
               "eta_c_cross_err": w["crossing"]["eta_c_err"], "eta_c_mean": w["mean"]["eta_c"],
               "eta_c_mean_err": w["mean"]["eta_c_err"],
               "eta_cross_largest_pair": w["crossing"]["largest_pair"]["eta_cross"],
               "eta_cross_largest_pair_err": w["crossing"]["largest_pair"]["eta_cross_err"],
               "sweeps": len(df)}
        summary.append(row)
        (out / f"{model}.wrapping.json").write_text(json.dumps(jsonable(w), indent=1))
    table = pd.DataFrame(summary)
    write_table(out / f"thresholds_{criterion}.csv", table)
    return table


if __name__ == "__main__":
    folder = Path(sys.argv[1])
    crit = sys.argv[2] if len(sys.argv) > 2 else "a"
    sizes = tuple(int(x) for x in (sys.argv[3] if len(sys.argv) > 3 else "1000,2000,4000,8000").split(","))
    counts = tuple(int(x) for x in (sys.argv[4] if len(sys.argv) > 4 else "200,150,100,60").split(","))
    print(run(folder, crit, sizes, counts).to_string())
