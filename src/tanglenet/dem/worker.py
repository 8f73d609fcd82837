"""``python -m tanglenet.dem.worker SPEC.json``: one DEM run in its own process.

Used for independent runs side by side (one process per core) and for MPI runs
(``mpiexec -n RANKS python -m tanglenet.dem.worker ...``: every rank runs this, LAMMPS
splits the system, rank 0 writes the files).  SPEC holds ``config`` (DemConfig fields), ``out``,
``ranks``, ``progress`` and optionally ``lift_times`` (snapshot times, in seconds, whose
clusters are then lifted out one by one, :func:`tanglenet.dem.lift.lift_clusters`; serial runs
only).  Both steps resume: a rerun of the same SPEC skips what is finished.

:func:`run_workers` starts such processes from Python, at most ``jobs`` at once; each run in its
own process keeps LAMMPS (and its MPI library) out of the caller's process.
"""

from __future__ import annotations

import ctypes
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ..io import read_json, to_json, write_json


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        sys.stderr.write("usage: python -m tanglenet.dem.worker SPEC.json\n")
        return 2
    spec = read_json(argv[0])
    from .config import DemConfig
    from .engine import LammpsMissing
    from .run import DemError, run_dem

    lifts = []
    if spec.get("lift_times") and int(spec.get("ranks", 1)) > 1:
        sys.stderr.write("tanglenet: error: lift_times need a serial run (ranks = 1)\n")
        return 2
    try:
        res = run_dem(DemConfig.from_dict(spec["config"]), spec["out"], progress=bool(spec.get("progress", False)),
                      ranks=int(spec.get("ranks", 1)))
        if spec.get("lift_times"):
            from .lift import lift_clusters

            for t in spec["lift_times"]:
                s = lift_clusters(spec["out"], t=float(t), progress=False).summary
                lifts.append({k: s[k] for k in ("t", "S1", "chi", "mean_degree")})
    except (LammpsMissing, DemError, ValueError) as exc:
        sys.stderr.write(f"tanglenet: error: {exc}\n")
        return 2
    import os

    if int(os.environ.get("PMI_RANK", os.environ.get("OMPI_COMM_WORLD_RANK", "0"))) != 0:
        return 0
    last = res.observables.iloc[-1].to_dict() if len(res.observables) else {}
    sys.stdout.write(to_json({"out": str(res.out), "last": {k: last.get(k) for k in
                                                             ("t", "S1", "chi", "mean_degree")},
                                 "lifts": lifts}, indent=None, strict=True) + "\n")
    return 0


def launcher_command(ranks: int, launcher: str | None = None) -> list[str]:
    """The command line that starts ``ranks`` MPI ranks: ``launcher`` split like a shell would, with
    ``{ranks}`` replaced (e.g. ``"srun"``, ``"mpirun -np {ranks}"``), or the mpich wheel's
    ``mpiexec -n ranks``; [] for one rank without a launcher."""
    import shlex

    if launcher is not None:
        parts = shlex.split(launcher)
        if not parts:
            raise ValueError("the MPI launcher must not be empty")
        return [p.replace("{ranks}", str(int(ranks))) for p in parts]
    if int(ranks) <= 1:
        return []
    from .engine import mpiexec_path

    if not mpiexec_path():
        raise RuntimeError("MPI ranks need mpiexec (it comes with the mpich wheel of the tanglenet[dem] extra)")
    return [mpiexec_path(), "-n", str(int(ranks))]


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    """Linux: the child gets SIGTERM when the process that started it dies (however it dies), so a
    killed ``tanglenet dem run`` leaves no worker writing on in its folders."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # no glibc prctl (musl, another libc name): the child runs without
        return                          # it; the folder lock (io.folder_lock) still keeps one writer per run


def run_workers(specs: list[dict], *, jobs: int = 1, ranks: int = 1, poll_s: float = 0.2,
                launcher: str | None = None) -> list[dict]:
    """Run each spec (the dict of a SPEC.json) as ``python -m tanglenet.dem.worker``, at most ``jobs``
    at once, each under the MPI launcher (:func:`launcher_command`) when ``ranks`` > 1 or a
    ``launcher`` is given; the output of each goes to ``<out>/worker.log``.  Returns, in the order of
    ``specs``, ``{"out", "returncode", "wall_s"}`` plus ``"error"`` (the log's tail) for a failed run."""
    launcher = launcher_command(ranks, launcher)
    tmp = Path(tempfile.mkdtemp(prefix="tanglenet-dem-"))
    queue, running, results = list(enumerate(specs)), [], {}
    try:
        while queue or running:
            while queue and len(running) < max(1, int(jobs)):
                k, spec = queue.pop(0)
                folder = Path(spec["out"])
                folder.mkdir(parents=True, exist_ok=True)
                path = tmp / f"spec{k}.json"
                write_json(path, spec)
                log = open(folder / "worker.log", "a")
                proc = subprocess.Popen(launcher + [sys.executable, "-m", "tanglenet.dem.worker", str(path)],
                                        stdout=log, stderr=subprocess.STDOUT,
                                        preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
                running.append((k, folder, proc, log, time.perf_counter()))
            for item in list(running):
                k, folder, proc, log, t0 = item
                if proc.poll() is None:
                    continue
                log.close()
                running.remove(item)
                results[k] = {"out": str(folder), "returncode": proc.returncode, "wall_s": time.perf_counter() - t0}
                if proc.returncode != 0:
                    results[k]["error"] = (folder / "worker.log").read_text()[-500:].strip()
            if running:
                time.sleep(poll_s)
    finally:
        for _, _, proc, log, _ in running:  # interrupted: do not leave runs behind
            proc.kill()
            proc.wait()
            log.close()
        for p in tmp.glob("*.json"):
            p.unlink()
        tmp.rmdir()
    return [results[k] for k in sorted(results)]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
