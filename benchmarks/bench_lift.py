"""Benchmark: one pull of the lift with the funnel wall fix on every sphere vs on the near-wall ones.

From a shaken run's snapshot (no relax: the packing as the shaking left it, the container frozen),
the top particle is hooked and pulled for ``--steps`` steps, once with ``wall_shell=None`` (the
run's own LAMMPS input: the wall fix on all atoms; the baseline) and once with the default
near-wall group (``LiftConfig.wall_shell``, refreshed by ``_Lift._advance``).  Reported: CPU and
wall seconds per run, atom-steps per CPU second, the speed-up, and whether the final sphere
positions agree bit for bit (they must: the near-wall group is exact).  Writes
``benchmarks/results/lift.json``.

Timings on a shared 2-core machine are noisy; CPU time (``time.process_time``) is affected
less than wall time by other jobs.  Needs a shaken run (``tanglenet dem run``), e.g.

    python benchmarks/bench_lift.py --run RUN_DIR [--time 0.5] [--steps 3000] [--repeat 2]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from tanglenet.dem.lift import LiftConfig, _Lift
from tanglenet.io import write_json


def pull(run: Path, t: float | None, steps: int, wall_shell) -> dict:
    job = _Lift(run, t, LiftConfig(wall_shell=wall_shell), False, None)
    job._setup(job.snap["restart"], relax=False)
    r = job.run
    try:
        mols, sph = r.sphere_array()
        job._set_hook(int(mols[np.argmax(sph[..., 2].max(axis=1))]), len(mols))
        natoms = int(r.lmp.get_natoms())
        c0, w0 = time.process_time(), time.perf_counter()
        job._advance(steps)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        _, x = r.sphere_array()
    finally:
        r.close()
    return {"wall_shell": wall_shell, "cpu_s": cpu, "wall_s": wall, "steps": steps, "natoms": natoms,
            "atom_steps_per_cpu_s": natoms * steps / cpu, "x": x}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="a shaken run folder")
    ap.add_argument("--time", type=float, default=None, help="snapshot time (s); default the last")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "lift.json")
    a = ap.parse_args()
    rows = []
    for _ in range(a.repeat):
        for ws in (None, LiftConfig.wall_shell):
            rows.append(pull(a.run, a.time, a.steps, ws))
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
    write_json(a.out, out)
    print(json.dumps({k: out[k] for k in ("natoms", "steps", "best_cpu_s", "speedup_cpu", "bit_identical",
                                          "load_average")}, indent=1))


if __name__ == "__main__":
    main()
