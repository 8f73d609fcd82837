"""Benchmark: simulated seconds of shaking per wall-clock hour, today's DEM input against the new one.

For each N (default 500 and 4000, theta = 20 deg) and each *variant*:

* ``first_wave``: the first wave's input (``pair_style granular``, k_n = 2e5 m g/d,
  dt = 5e-4 tau), one process on one core (as every earlier run was made);
* ``default_1t``: the default input (the same contact law, stiffness and step; only the pour
  differs, which is not timed here), one process, one thread;
* ``default_omp2``: the same on 2 OpenMP threads (``package omp 2``, ``suffix omp``): the whole
  machine;
* ``default_mpi2``: the same on 2 MPI ranks (``mpiexec -n 2``, ``processors * * 1``);
* ``soft_k5e4_1t``: k_n = 5e4 with dt = 1e-3 tau (2x fewer steps), for information: it changes
  the packing (docs/dem.md), so it is not the default.

The new input pours and settles one packing (``tanglenet.dem.run_dem``, timing of pour and
settle recorded; ``--old-settle`` also with the old input, whose ``create_atoms`` pour is
O(N^2)); every variant then shakes a copy of that one settled packing for ``--shake-s``
simulated seconds through the real pipeline (near-wall group, snapshots at both ends): the same
configuration for all (``pair_style granular`` keeps its contact history when k_n and dt
change; the packing settled with the softer spring starts the stiff one with ~10x its static
overlap, a transient that is over within a few contact times).  Reported per variant: the shake's wall time and steps, atom-steps/s, **simulated seconds
of shaking per wall hour** and the speed-up against ``first_wave``; and LAMMPS's own timing
breakdown (Pair, Neigh, Comm, Modify, Output, Other, in % of the loop) of ``--profile-steps``
steps run from the settled restart with the pipeline's commands (near-wall group set once) and
``post yes``.  Variants run one after another (each alone on the machine); the load average is
recorded beside every figure.  Writes ``benchmarks/results/dem.json``.

    python benchmarks/bench_dem.py [--n 500,4000] [--theta 20] [--shake-s 0.02] [--variants ...]
                                   [--workdir /tmp/bench_dem] [--settled N:PHYSICS=DIR ...]
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from tanglenet.dem.config import TIME_UNIT_S, DemConfig, stored_config
from tanglenet.dem.engine import import_lammps, mpiexec_path
from tanglenet.dem.run import DemRun, read_state, run_dem
from tanglenet.io import read_json, to_json, write_json

VARIANTS = {
    "first_wave": {"physics": "old", "threads": 1, "ranks": 1},
    "default_1t": {"physics": "new", "threads": 1, "ranks": 1},
    "default_omp2": {"physics": "new", "threads": 2, "ranks": 1},
    "default_mpi2": {"physics": "new", "threads": 1, "ranks": 2},
    "soft_k5e4_1t": {"physics": "k5e4", "threads": 1, "ranks": 1},
}
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")


def physics_config(physics: str, n: int, theta: float, seed: int) -> DemConfig:
    base = dict(theta=theta, n=n, seed=seed, times=(0.0,), observables=None, dump=False)
    if physics == "old":
        return DemConfig.first_wave(**base)
    if physics == "k5e4":   # a softer spring: 2x fewer steps, but it changes the packing (docs/dem.md)
        return DemConfig(**base, stiffness=5e4, timestep=1e-3)
    return DemConfig(**base)


def variant_config(cfg: DemConfig, v: dict) -> DemConfig:
    return cfg.replace(accelerator="omp" if v["threads"] > 1 else None, threads=v["threads"])


def load() -> float:
    return round(os.getloadavg()[0], 2)


def settle(cfg: DemConfig, folder: Path) -> dict:
    """Pour and settle (once per physics); returns the stage timings."""
    st = read_state(folder)
    if st is None or st.get("restart") is None:
        shutil.rmtree(folder, ignore_errors=True)
        l0 = load()
        run_dem(cfg, folder, progress=False)
        first = read_json(folder / "timing.json")["calls"][0]
        first["load_before"], first["load_after"] = l0, load()
        return first
    calls = read_json(folder / "timing.json")["calls"] if (folder / "timing.json").exists() else [{}]
    return dict(calls[0], reused=str(folder))


def copy_settled(folder: Path, work: Path, cfg: DemConfig) -> None:
    """The settled packing of ``folder`` in a new folder whose manifest holds ``cfg`` (every
    variant shakes the same packing; ``pair_style granular`` keeps its contact history across a
    change of k_n and dt)."""
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    shutil.copy(folder / "cpart.mol", work / "cpart.mol")
    manifest = read_json(folder / "manifest.json")
    manifest["params"] = dict(cfg.to_dict(), seed=manifest["entropy"])
    write_json(work / "manifest.json", manifest)
    (work / "restart").mkdir()
    shutil.copy(folder / "restart" / "settled.restart", work / "restart" / "settled.restart")
    state = read_state(folder)
    write_json(work / "state.json", dict(state, snapshots=[], restart="restart/settled.restart", stage="settled"))


def shake(cfg: DemConfig, folder: Path, work: Path, shake_s: float, ranks: int) -> dict:
    """Shake a copy of the settled packing for ``shake_s`` simulated seconds (snapshots at both ends)."""
    run_cfg = cfg.replace(times=(0.0, shake_s))
    copy_settled(folder, work, run_cfg)
    l0 = load()
    t0 = time.perf_counter()
    if ranks == 1:
        run_dem(run_cfg, work, progress=False)
    else:
        spec = work / "spec.json"
        write_json(spec, {"config": run_cfg.to_dict(), "out": str(work), "ranks": ranks})
        proc = subprocess.run([mpiexec_path(), "-n", str(ranks), sys.executable, "-m", "tanglenet.dem.worker",
                               str(spec)], capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"MPI run failed: {proc.stderr[-800:]}")
    wall = time.perf_counter() - t0
    tm = read_json(work / "timing.json")["calls"][-1]
    sim = tm["shake_steps"] * cfg.timestep * TIME_UNIT_S
    return {"process_wall_s": wall, "shake_wall_s": tm["shake_wall_s"], "snapshot_wall_s": tm["snapshot_wall_s"],
            "shake_steps": tm["shake_steps"], "simulated_s": sim, "natoms": tm["natoms"],
            "atom_steps_per_s": tm["natoms"] * tm["shake_steps"] / tm["shake_wall_s"],
            "simulated_s_per_wall_hour": 3600.0 * sim / (tm["shake_wall_s"] + tm["snapshot_wall_s"]),
            "load_before": l0, "load_after": load()}


def profile(cfg: DemConfig, folder: Path, work: Path, steps: int) -> dict:
    """LAMMPS's timing breakdown of ``steps`` steps from the settled restart (pipeline commands,
    near-wall group set once, ``post yes``); serial variants only."""
    copy_settled(folder, work, cfg)
    run = DemRun(cfg, work, progress=False)
    l0 = load()
    try:
        run.attach("restart/settled.restart")
        run.cmds(["group walled clear", "group walled region near_wall", f"run {int(steps)} post yes"])
    finally:
        run.close()
    text = (work / "log.lammps").read_text()
    tail = text[text.rfind("Loop time of"):]
    m = re.match(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", tail)
    out = {"loop_s": float(m.group(1)), "steps": int(m.group(3)), "natoms": int(m.group(4)),
           "load_before": l0, "load_after": load()}
    out["atom_steps_per_s"] = out["natoms"] * out["steps"] / out["loop_s"]
    for sec in SECTIONS:
        mm = re.search(rf"^{sec}\s*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|\s*([0-9.]+)\s*$", tail, re.M)
        out[f"{sec.lower()}_pct"] = float(mm.group(1)) if mm else None
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="500,4000")
    ap.add_argument("--theta", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--shake-s", type=float, default=0.02, help="simulated seconds of shaking per variant")
    ap.add_argument("--profile-steps", type=int, default=2000, help="steps of the new input's profile (old: x3)")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--workdir", default="/tmp/bench_dem")
    ap.add_argument("--settled", action="append", default=[], metavar="N:PHYSICS=DIR",
                    help="reuse the settled packing of an existing run folder (PHYSICS old or new)")
    ap.add_argument("--old-settle", action="store_true",
                    help="also pour and settle with the old input (create_atoms: O(N^2), ~100 s at N = 500)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "dem.json"))
    args = ap.parse_args(argv)
    lammps = import_lammps()
    root = Path(args.workdir)
    root.mkdir(parents=True, exist_ok=True)
    reuse = {tuple(k.split(":")): Path(v) for k, v in (s.split("=", 1) for s in args.settled)}
    variants = [v for v in args.variants.split(",") if v]
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        raise SystemExit(f"unknown variant(s) {unknown}; known: {', '.join(VARIANTS)}")
    results = []
    for n in [int(x) for x in args.n.split(",")]:
        row = {"n": n, "theta": args.theta, "settle": {}, "variants": {}}
        physics_list = ["new"] + (["old"] if args.old_settle else [])
        for physics in physics_list:
            cfg = physics_config(physics, n, args.theta, args.seed)
            folder = reuse.get((str(n), physics), root / f"n{n}_{physics}")
            row["settle"][physics] = dict(settle(cfg, folder), folder=str(folder))
            print(to_json({"n": n, "physics": physics, "settle": row["settle"][physics]}, indent=None, strict=True), flush=True)
        # every variant shakes the packing settled with the new input (the same configuration)
        folder = Path(row["settle"]["new"]["folder"])
        stored = stored_config(read_json(folder / "manifest.json")["params"])
        for name in variants:
            v = VARIANTS[name]
            physics = physics_config(v["physics"], n, args.theta, args.seed)
            cfg = variant_config(stored.replace(observables=None, dump=False, contact_style=physics.contact_style,
                                                stiffness=physics.stiffness, timestep=physics.timestep), v)
            res = {"threads": v["threads"], "ranks": v["ranks"],
                   "shake": shake(cfg, folder, root / f"n{n}_{name}_shake", args.shake_s, v["ranks"])}
            if v["ranks"] == 1:
                steps = args.profile_steps
                res["profile"] = profile(cfg, folder, root / f"n{n}_{name}_profile", steps)
            row["variants"][name] = res
            print(to_json({"n": n, "variant": name, **res}, indent=None, strict=True), flush=True)
        base = row["variants"].get("first_wave")
        for name, res in row["variants"].items():
            if base:
                res["speedup_vs_first_wave"] = (res["shake"]["simulated_s_per_wall_hour"]
                                                / base["shake"]["simulated_s_per_wall_hour"])
        results.append(row)
        doc = {"benchmark": "bench_dem", "theta": args.theta, "shake_s": args.shake_s,
               "lammps_version": int(lammps.__version__), "python": sys.version.split()[0],
               "machine": platform.machine(), "cpu_count": os.cpu_count(),
               "note": "variants run one after another; load average (1 min) recorded beside each figure",
               "results": results}
        write_json(args.out, doc)
    for row in results:
        for name, res in row["variants"].items():
            print(f"N={row['n']:5d} {name:12s} {res['shake']['simulated_s_per_wall_hour']:8.3f} s/h "
                  f"x{res.get('speedup_vs_first_wave', float('nan')):.2f} "
                  f"(load {res['shake']['load_before']}-{res['shake']['load_after']})")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
