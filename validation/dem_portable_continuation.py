"""What a resume from a portable state (tanglenet.dem.portable) changes: the same shaking continued
from a LAMMPS restart and from the bodies table alone.

The shipped N = 500, theta = 20 deg run, seed 0 (``n500_theta20_r0``) is made again from its manifest
(pour + settle to t = 0; deterministic: its t = 0 snapshot must come out identical to the shipped
one, which is checked) and then shaken to t = 0.5 and 1 s three ways:

* ``restart``: from the t = 0 LAMMPS restart (the shipped trajectory: identical to the shipped
  snapshots if the run is deterministic on this machine);
* ``bodies``: from the t = 0 bodies table with the restart file removed (positions and velocities
  kept, contact histories reset);
* ``shipped``: from the shipped t = 0 tables alone (``restore_shipped``: zero velocities as well);
* ``perturbed`` (the control): from the restart, contact histories kept, with one particle moved by
  10^-10 d: how far two trajectories of the same packing part by chaos alone.

And one shaken state: the shipped t = 2 s snapshot restored (zero velocities) and shaken to 4 s
(``shipped_t2``), against the shipped t = 4 s.  The differences are compared with the seed-to-seed
scatter of the four shipped seeds at t = 0.5 and 1 s.  Writes
validation/results/dem_portable_continuation.json.  About 30 min on one core (N = 500).

    python validation/dem_portable_continuation.py [--work DIR] [--cases restart,bodies,...]
"""

import argparse
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.dem.config import stored_config
from tanglenet.dem.portable import restore_shipped
from tanglenet.dem.run import run_dem, snapshot_name
from tanglenet.dem.shipped import shipped_root
from tanglenet.io import read_json, write_json

RUN = "n500_theta20_r0"
OBS = ("S1", "mean_degree", "chi", "height_mean", "num_contacts")


def rows(folder, times):
    obs = pd.read_csv(Path(folder) / "observables.csv")
    return {f"{t:g}": {k: float(obs.loc[np.isclose(obs.t, t), k].iloc[0]) for k in OBS} for t in times}


def same_snapshot(a, b, t):
    name = snapshot_name(t)
    ta, tb = (pd.read_parquet(Path(f) / "snapshots" / f"{name}.parquet") for f in (a, b))
    cols = ["x", "y", "z", "nx", "ny", "nz", "com_x", "com_y", "com_z"]
    return float(np.abs(ta[cols].to_numpy() - tb[cols].to_numpy()).max())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=Path("results/dem_portable_continuation"))
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "dem_portable_continuation.json")
    ap.add_argument("--cases", default="restart,bodies,shipped,perturbed,shipped_t2",
                    help="which continuations (comma-separated); results of others already in --out are kept")
    args = ap.parse_args()
    cases = args.cases.split(",")
    src = shipped_root() / RUN
    cfg = stored_config(read_json(src / "manifest.json")["params"])
    work = args.work
    work.mkdir(parents=True, exist_ok=True)
    result = read_json(args.out) if args.out.exists() else {"run": RUN, "cases": {}}
    t0 = time.perf_counter()
    base = work / "base"
    if not (base / "state.json").exists():
        run_dem(cfg.replace(times=(0.0,)), base, progress=False)
        result["pour_settle_wall_s"] = time.perf_counter() - t0
    result["t0_rerun_max_abs_diff"] = same_snapshot(base, src, 0.0)
    for case in [c for c in ("restart", "bodies", "shipped", "perturbed") if c in cases]:
        f = work / case
        shutil.rmtree(f, ignore_errors=True)
        if case == "shipped":
            restore_shipped(src, f, upto=0.0)
        else:
            shutil.copytree(base, f)
            if case == "bodies":
                for p in (f / "restart").glob("*.restart"):
                    p.unlink()
        t1 = time.perf_counter()
        if case == "perturbed":
            perturbed_run(cfg.replace(times=(0.0, 0.5, 1.0)), f)
        else:
            run_dem(cfg.replace(times=(0.0, 0.5, 1.0)), f, progress=False)
        result["cases"][case] = {"wall_s": time.perf_counter() - t1, **rows(f, (0.5, 1.0)),
                                 "max_abs_diff_vs_shipped": {f"{t:g}": same_snapshot(f, src, t) for t in (0.5, 1.0)}}
        write_json(args.out, result)
    if "shipped_t2" in cases:
        shipped_t2(cfg, src, work, result)
    result["shipped"] = rows(src, (0.5, 1.0, 4.0))
    seeds = [rows(shipped_root() / f"n500_theta20_r{r}", (0.5, 1.0)) for r in range(4)]
    result["seeds"] = seeds
    result["seed_sd"] = {t: {k: float(np.std([s[t][k] for s in seeds], ddof=1)) for k in OBS} for t in ("0.5", "1")}
    write_json(args.out, result)
    for case, d in result["cases"].items():
        for t in [k for k in d if k in ("0.5", "1", "4")]:
            ref = result["shipped"][t]
            print(f"{case:>10} t={t:>3}: " + "  ".join(f"{k} {d[t][k]:.4g} (shipped {ref[k]:.4g})" for k in OBS))
    print("seed sd:", result["seed_sd"])


def perturbed_run(cfg, folder):
    """``run_dem`` from the folder's restart with one particle (molecule 1) moved by 1e-10 d in x
    right after the restart is read and set up (contact histories kept)."""
    from tanglenet.dem.run import DemRun

    class Perturbed(DemRun):
        def open_restart(self, restart, *, shake_start):
            how = super().open_restart(restart, shake_start=shake_start)
            # (LAMMPS refuses displace_atoms right after read_restart: a setup first)
            self.cmds(["run 0 post no", "group nudge molecule 1", "displace_atoms nudge move 1e-10 0 0 units box",
                       "group nudge delete"])
            self._pre = True
            return how

    Perturbed(cfg, folder, progress=False).run()


def shipped_t2(cfg, src, work, result):
    f = work / "shipped_t2"
    shutil.rmtree(f, ignore_errors=True)
    restore_shipped(src, f, upto=2.0)
    t1 = time.perf_counter()
    run_dem(cfg.replace(times=(0.0, 0.5, 1.0, 2.0, 4.0)), f, progress=False)
    result["cases"]["shipped_t2"] = {"wall_s": time.perf_counter() - t1, **rows(f, (4.0,))}


if __name__ == "__main__":
    main()
