"""Benchmark: one pull of the lift with the funnel wall fix on every sphere vs on the near-wall ones.

Also ``--steps`` steps of shaking from the same snapshot restart (the container moving, as
``tanglenet dem run`` goes on), with the wall fix on all spheres and on the near-wall group.

From a shaken run's snapshot (no relax: the packing as the shaking left it, the container frozen),
the top particle is hooked and pulled for ``--steps`` steps, once with ``wall_shell=None`` (the
run's own LAMMPS input: the wall fix on all atoms; the baseline) and once with the default
near-wall group (``LiftConfig.wall_shell``, refreshed by ``_Lift._advance``).  Reported: CPU and
wall seconds per run, atom-steps per CPU second, the speed-up, and whether the final sphere
positions agree bit for bit (they must: the near-wall group is exact).

With ``--clusters K`` (> 0), also the two lift modes: from the same relaxed packing (the
lift's own relax, not timed), the first K clusters are lifted once plainly and once in the
efficient mode (both with the near-wall group); reported per mode: CPU seconds per step of the
pulls, the frozen counts per cluster, unfreezes, breaches and the largest force change that
triggered a thaw.  (The cluster sizes may differ: the lift is chaotic, docs/dem.md.)  Writes
``benchmarks/results/lift.json``.

Timings on a shared 2-core machine are noisy; CPU time (``time.process_time``) is affected
less than wall time by other jobs.  Needs a shaken run (``tanglenet dem run``), e.g.

    python benchmarks/bench_lift.py --run RUN_DIR [--time 0.5] [--steps 3000] [--repeat 2]
        [--clusters 3 --freeze-distance 1.0 --freeze-margin 0.5]
"""

from __future__ import annotations

import argparse
import contextlib
import platform
import time
from pathlib import Path

import numpy as np

from tanglenet.dem.lift import LiftConfig, _Lift
from tanglenet.dem.run import Interrupted
from tanglenet.io import to_json, write_json


def _timed(r, advance, steps: int, wall_shell) -> dict:
    """CPU and wall time of ``advance(steps)`` on the attached run ``r``, and the final positions."""
    natoms = int(r.lmp.get_natoms())
    c0, w0 = time.process_time(), time.perf_counter()
    advance(steps)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    _, x = r.sphere_array()
    return {"wall_shell": wall_shell, "cpu_s": cpu, "wall_s": wall, "steps": steps, "natoms": natoms,
            "atom_steps_per_cpu_s": natoms * steps / cpu, "x": x}


def pull(run: Path, t: float | None, steps: int, wall_shell) -> dict:
    job = _Lift(run, t, LiftConfig(wall_shell=wall_shell), False, None)
    job._setup(job.snap["restart"], relax=False)
    r = job.run
    try:
        mols, sph = r.sphere_array()
        job._set_hook(int(mols[np.argmax(sph[..., 2].max(axis=1))]), len(mols))
        return _timed(r, job._advance, steps, wall_shell)
    finally:
        r.close()


def shake(run: Path, t: float | None, steps: int, wall_shell) -> dict:
    """``steps`` steps of shaking from the run's snapshot restart at ``t`` (the container moving),
    the way ``tanglenet dem run`` goes on (:meth:`DemRun.advance`)."""
    from tanglenet.dem.run import DemRun, read_state

    r = DemRun.from_folder(run, progress=False)
    r.wall_shell = wall_shell
    snaps = read_state(run)["snapshots"]
    snap = snaps[-1] if t is None else next(s for s in snaps if round(s["t"], 9) == round(t, 9))
    r.attach(snap["restart"])
    try:
        return _timed(r, r.advance, steps, wall_shell)
    finally:
        r.close()


def modes(run: Path, t: float | None, clusters: int, work: Path, freeze: dict) -> list[dict]:
    import shutil

    out = []
    for mode in ("plain", "efficient"):
        dst = work / mode
        shutil.rmtree(dst, ignore_errors=True)
        shutil.copytree(run, dst, ignore=shutil.ignore_patterns("lift_*", "dump"))
        for p in (dst / "restart").glob("lift_*"):
            p.unlink()
        job = _Lift(dst, t, LiftConfig(mode=mode, **(freeze if mode == "efficient" else {})), False, clusters)
        job.folder.mkdir(parents=True, exist_ok=True)
        relax = job._setup(job.snap["restart"], relax=True)
        ls = {"t": job.t, "lift": {}, "clusters": [], "restart": None, "done": False}
        rows: list = []
        c0 = time.process_time()
        job.ls, job.rows, job.members, job.edges = ls, [], [], []
        try:
            with contextlib.suppress(Interrupted):   # the lift's stop-after-K-clusters hook ends the loop
                job._loop()
        finally:
            job.run.close()
        cpu = time.process_time() - c0
        rows = job.rows
        steps = sum(r["steps"] for r in rows)
        out.append({"mode": mode, "relax_steps": relax, "clusters": len(rows), "sizes": [r["size"] for r in rows],
                    "steps": steps, "cpu_s": cpu, "cpu_ms_per_step": 1e3 * cpu / steps,
                    "num_frozen": [r["num_frozen"] for r in rows],
                    "num_frozen_end": [r["num_frozen_end"] for r in rows],
                    "num_unfreezes": [r["num_unfreezes"] for r in rows],
                    "freeze_breaches": [r["freeze_breaches"] for r in rows],
                    "thaw_force_max": [r["thaw_force_max"] for r in rows]})
        print(to_json(out[-1], indent=None, strict=True))
    return out


def _minimal_copy(run: Path, t: float | None, dst: Path) -> float:
    """Copy what a lift from the snapshot at ``t`` needs (manifest, state, molecule file, that
    snapshot's table and restart) into ``dst``; returns the snapshot time."""
    import shutil

    from tanglenet.dem.run import read_state

    snaps = read_state(run)["snapshots"]
    snap = snaps[-1] if t is None else next(s for s in snaps if round(s["t"], 9) == round(t, 9))
    shutil.rmtree(dst, ignore_errors=True)
    (dst / "restart").mkdir(parents=True)
    (dst / "snapshots").mkdir()
    for name in ("manifest.json", "state.json", "cpart.mol"):
        shutil.copy2(run / name, dst / name)
    shutil.copy2(run / snap["restart"], dst / snap["restart"])
    tab = Path(snap["restart"]).name.removesuffix(".restart") + ".parquet"
    shutil.copy2(run / "snapshots" / tab, dst / "snapshots" / tab)
    return float(snap["t"])


def first_hook(run: Path, t: float | None, steps: int, work: Path, freeze: dict) -> dict:
    """The first pull of a lift in both modes, from one relaxed packing: the lift's own relax (timed
    once), then for each mode the top particle hooked and pulled for up to ``steps`` steps with the
    completion checks (and, efficient, the freeze/thaw watch) of a real pull.  For packings too
    large to lift whole here (N = 4000): what the efficient mode freezes at the first hook and what
    a pull step costs in each mode."""
    from tanglenet.dem.lift import _Pull, lifted_set

    t = _minimal_copy(run, t, work / "base")
    job = _Lift(work / "base", t, LiftConfig(), False, None)
    c0, w0 = time.process_time(), time.perf_counter()
    relax = job._setup(job.snap["restart"], relax=True)
    relax_cpu, relax_wall = time.process_time() - c0, time.perf_counter() - w0
    relaxed = job.run._restart("bench_relaxed")
    job.run.close()
    out = {"relax_steps": relax, "relax_cpu_s": relax_cpu, "relax_wall_s": relax_wall, "modes": []}
    for mode in ("plain", "efficient"):
        job = _Lift(work / "base", t, LiftConfig(mode=mode, **(freeze if mode == "efficient" else {})), False, None)
        job._setup(relaxed, relax=False)
        job.ls, job.rows, job.members, job.edges = {"clusters": []}, [], [], []
        job._p = p = job._pull_constants()
        natoms = int(job.run.lmp.get_natoms())
        try:
            c0, w0 = time.process_time(), time.perf_counter()
            state = job._gather(job.cfg.efficient)
            hook = int(np.argmax(state[1][..., 2].max(axis=1)))
            pull = _Pull(hook_mol=int(state[0][hook]))
            job._start_pull(pull, state, hook)
            setup_cpu = time.process_time() - c0
            done, completed_size, frozen_trace = 0, None, []
            while done < steps:
                job._run(p.check)
                done += p.check
                st = job._gather(job.cfg.efficient, forces=bool(len(job._frozen)))
                hook_i = int(np.searchsorted(st[0], pull.hook_mol))
                lifted = lifted_set(st[1][..., 2].min(axis=1) - p.half, st[1][..., 2].max(axis=1) + p.half, hook_i,
                                    gap=job.cfg.gap, floor=job.zf)
                if lifted is not None:
                    completed_size = int(len(lifted))
                    break
                if len(job._frozen):
                    job._watch_frozen(pull, st, hook_i)
                frozen_trace.append(int(len(job._frozen)))
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        finally:
            job.run.close()
        row = {"mode": mode, "natoms": natoms, "steps": done, "check_steps": p.check, "cpu_s": cpu, "wall_s": wall,
               "setup_cpu_s": setup_cpu, "cpu_ms_per_step": 1e3 * cpu / done,
               "atom_steps_per_cpu_s": natoms * done / cpu, "completed_cluster_size": completed_size,
               "num_particles": natoms // job.run.layout.template.num_spheres,
               "num_frozen_at_hook": int(pull.counts["num_frozen"]), "num_frozen_end": int(len(job._frozen)),
               "num_unfreezes": int(pull.counts["num_unfreezes"]),
               "freeze_breaches": int(pull.counts["freeze_breaches"]),
               "thaw_force_max": float(pull.counts["thaw_force_max"]), "frozen_after_each_check": frozen_trace}
        print(json.dumps({k: v for k, v in row.items() if k != "frozen_after_each_check"}), flush=True)
        out["modes"].append(row)
    m = out["modes"]
    out["speedup_cpu_per_step"] = m[0]["cpu_ms_per_step"] / m[1]["cpu_ms_per_step"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="a shaken run folder")
    ap.add_argument("--time", type=float, default=None, help="snapshot time (s); default the last")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--clusters", type=int, default=0, help="also lift this many clusters in each mode")
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/bench_lift"))
    ap.add_argument("--freeze-distance", type=float, default=LiftConfig.freeze_distance, help="efficient mode (D)")
    ap.add_argument("--freeze-margin", type=float, default=LiftConfig.freeze_margin, help="efficient mode (D)")
    ap.add_argument("--first-hook", type=int, default=0, metavar="STEPS",
                    help="only the first pull in both modes, up to STEPS steps (large packings); "
                         "writes --out and nothing else")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "lift.json")
    a = ap.parse_args()
    if a.first_hook > 0:
        freeze = {"freeze_distance": a.freeze_distance, "freeze_margin": a.freeze_margin}
        out = {"benchmark": "first pull of a lift, plain vs efficient", "run": str(a.run), "time": a.time,
               "max_steps": a.first_hook, "efficient_freeze": freeze,
               "machine": {"node": platform.node(), "python": platform.python_version(),
                           "cpus": __import__("os").cpu_count()},
               "load_average_start": list(__import__("os").getloadavg())}
        out.update(first_hook(a.run, a.time, a.first_hook, a.workdir, freeze))
        out["load_average_end"] = list(__import__("os").getloadavg())
        write_json(a.out, out)
        print(json.dumps({k: v for k, v in out.items() if k != "modes"}, indent=1, default=str))
        return
    rows, shakes = [], []
    for _ in range(a.repeat):
        for ws in (None, LiftConfig.wall_shell):
            rows.append(pull(a.run, a.time, a.steps, ws))
            shakes.append(shake(a.run, a.time, a.steps, ws))
    base = [r for r in rows if r["wall_shell"] is None]
    near = [r for r in rows if r["wall_shell"] is not None]
    identical = all(np.array_equal(b["x"], n["x"]) for b in base for n in near)
    best = {k: min(r["cpu_s"] for r in g) for k, g in (("all", base), ("near", near))}
    out = {"benchmark": "lift pull, wall fix on all spheres vs the near-wall group", "run": str(a.run),
           "time": a.time, "steps": a.steps, "natoms": rows[0]["natoms"], "repeat": a.repeat,
           "machine": {"node": platform.node(), "python": platform.python_version()},
           "load_average": list(__import__("os").getloadavg()),
           "runs": [{k: v for k, v in r.items() if k != "x"} for r in rows],
           "best_cpu_s": best, "speedup_cpu": best["all"] / best["near"], "bit_identical": bool(identical)}
    sb = [r for r in shakes if r["wall_shell"] is None]
    sn = [r for r in shakes if r["wall_shell"] is not None]
    out["shake"] = {"runs": [{k: v for k, v in r.items() if k != "x"} for r in shakes],
                    "best_cpu_s": {"all": min(r["cpu_s"] for r in sb), "near": min(r["cpu_s"] for r in sn)},
                    "bit_identical": bool(all(np.array_equal(b["x"], n["x"]) for b in sb for n in sn))}
    out["shake"]["speedup_cpu"] = out["shake"]["best_cpu_s"]["all"] / out["shake"]["best_cpu_s"]["near"]
    if a.clusters > 0:
        freeze = {"freeze_distance": a.freeze_distance, "freeze_margin": a.freeze_margin}
        m = modes(a.run, a.time, a.clusters, a.workdir, freeze)
        out["modes"] = m
        out["efficient_freeze"] = freeze
        out["mode_speedup_cpu_per_step"] = m[0]["cpu_ms_per_step"] / m[1]["cpu_ms_per_step"]
    write_json(a.out, out)
    print(to_json({k: out[k] for k in ("natoms", "steps", "best_cpu_s", "speedup_cpu", "bit_identical",
                                          "load_average", "shake", "mode_speedup_cpu_per_step") if k in out}, indent=1,
                  strict=True))


if __name__ == "__main__":
    main()
