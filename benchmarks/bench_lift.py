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
        try:
            with contextlib.suppress(Interrupted):   # the lift's stop-after-K-clusters hook ends the loop
                job._loop(ls, rows, [], [])
        finally:
            job.run.close()
        cpu = time.process_time() - c0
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
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "lift.json")
    a = ap.parse_args()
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
