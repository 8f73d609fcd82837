"""`tanglenet dem ...`: DEM of vibrated C-particles on LAMMPS (needs the tanglenet[dem] extra)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import pandas as pd
import typer

from ..dem.config import DemConfig, load_config, replica_configs
from ..dem.engine import LammpsMissing, import_lammps, lammps_info, mpiexec_path
from ..dem.inputs import build_layout, check_stiffness
from ..dem.lift import LiftConfig, lift_clusters, lift_progress
from ..dem.portable import restore_shipped
from ..dem.run import (DemError, check_batch_folder, check_estimate, check_run_folder, format_estimate, run_dem,
                       run_estimate)
from ..dem.worker import run_workers
from ..io import read_json
from ..random import resolve_entropy
from .app import app, echo_json, fail, parse_float_list as _float_list

dem_app = typer.Typer(name="dem", no_args_is_help=True, pretty_exceptions_enable=False,
                      help="DEM of vibrated C-particles on LAMMPS: pour, settle, shake, in-container networks, "
                           "lifting (needs: pip install 'tanglenet\\[dem]').")
app.add_typer(dem_app, name="dem")

#: `dem run` refuses a run estimated to take longer than this without --yes (the paper's N = 4000 at 8 s:
#: about half a day on one core).
MAX_DAYS = 7.0


def _stored_entropy(out: Path) -> int | None:
    """The root entropy of runs already in ``out`` (resuming without --seed), else None."""
    for manifest in [out / "manifest.json", *sorted(out.glob("theta*_r*/manifest.json"))]:
        try:
            return int(read_json(manifest)["entropy"])
        except (OSError, KeyError, ValueError, TypeError):
            continue
    return None


def _lammps_or_fail():
    try:
        import_lammps()
    except LammpsMissing as exc:
        fail(str(exc))


@dem_app.command("check")
def check(json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
          mpi: bool = typer.Option(True, "--mpi/--no-mpi", help="Also try `mpiexec -n 2 lmp`.")):
    """Report the LAMMPS version, the packages the DEM needs (GRANULAR, RIGID) and whether MPI runs."""
    try:
        info = lammps_info(check_mpi=mpi)
    except LammpsMissing as exc:
        fail(str(exc))
    if json_out:
        echo_json(info)
    else:
        for k, v in info.items():
            typer.echo(f"{k:>18}: {v}")
    if not info["ok"]:
        raise typer.Exit(1)


@dem_app.command("run")
def run(
    theta: Optional[str] = typer.Option(None, help="Opening angle(s) in degrees, in (0, 180); a comma list runs "
                                                   "each (default: theta of --config, else 72)."),
    n: Optional[int] = typer.Option(None, "--n", help="Number of C-particles N (default: n of --config, else 500)."),
    times: Optional[str] = typer.Option(None, help="Snapshot times in seconds of shaking (0 = settled packing; "
                                                   "default: times of --config, else 0,1,2,4,8)."),
    seed: Optional[int] = typer.Option(None, help="Root SeedSequence entropy; fresh entropy (recorded) if omitted."),
    out: Path = typer.Option(..., "--out", help="Output folder (one run), or parent of theta<th>_r<r> folders."),
    replicas: int = typer.Option(1, help="Independent replicas per theta (spawn key (theta index, replica))."),
    jobs: Optional[int] = typer.Option(None, help="Runs side by side, one process each (default: one per core)."),
    mpi: Optional[int] = typer.Option(None, "--mpi", help="Run each system on this many MPI ranks (mpiexec)."),
    config: Optional[Path] = typer.Option(None, "--config", help="JSON/TOML file with any other DemConfig parameter."),
    threads: int = typer.Option(1, "--threads", help="OpenMP threads per run (the OPENMP package's styles when "
                                                      "> 1): speed only, another trajectory at round-off level."),
    first_wave: bool = typer.Option(False, "--first-wave",
                                     help="The first wave's input (pair_style granular, k_n = 2e5 m g/d, dt = 5e-4 "
                                          "tau, create_atoms pour) instead of the default (docs/dem.md)."),
    launcher: Optional[str] = typer.Option(
        None, "--launcher", help="MPI launcher for --mpi runs, e.g. 'srun' or 'mpirun -np {ranks}' ({ranks} is "
                                 "replaced; default: the mpich wheel's 'mpiexec -n {ranks}')."),
    oversubscribe: bool = typer.Option(False, "--oversubscribe",
                                       help="Allow more ranks x threads x jobs than this machine has cores."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Progress bar (single runs)."),
    lift_after: bool = typer.Option(False, "--lift", help="Then lift the clusters from the last snapshot."),
    yes: bool = typer.Option(False, "--yes", help=f"Run even if the estimate (printed before LAMMPS starts) exceeds "
                                                  f"{MAX_DAYS:g} days."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary."),
):
    """Pour N C-particles into the funnel, let them settle, shake, and write snapshots and networks."""
    base = load_config(config) if config is not None else {}
    # the command line wins over --config, which wins over the defaults (72 degrees, N = 500, 0,1,2,4,8 s)
    if theta is not None:
        thetas = _float_list(theta, "--theta")
    else:
        thetas = [base.get("theta", DemConfig.theta)]
    t_list = _float_list(times, "--times") if times is not None else base.get("times", list(DemConfig.times))
    if n is None:
        n = base.get("n", DemConfig.n)
    if theta is not None and len(set(thetas)) != len(thetas):
        raise ValueError(f"--theta has duplicates: {theta}")
    if times is not None and len(set(t_list)) != len(t_list):
        raise ValueError(f"--times has duplicates: {times}")
    if replicas < 1:
        raise ValueError(f"--replicas must be >= 1, got {replicas}")
    if mpi is not None and mpi < 1:
        raise ValueError(f"--mpi must be >= 1, got {mpi}")
    if threads < 1:
        raise ValueError(f"--threads must be >= 1, got {threads}")
    if jobs is not None and jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {jobs}")
    if launcher is not None and not launcher.strip():
        raise ValueError("--launcher must not be empty")
    cores = os.cpu_count() or 1
    runs_at_once = min(jobs or 1, len(thetas) * replicas)
    need = (mpi or 1) * threads * runs_at_once
    if need > cores and not oversubscribe and launcher is None:
        raise ValueError(f"--mpi {mpi or 1} x --threads {threads} x {runs_at_once} run(s) at once = {need} cores, "
                         f"but this machine has {cores}; lower them or pass --oversubscribe")
    if first_wave:  # the first wave's input; values in --config still win
        stiff = DemConfig.first_wave()
        base = {k: getattr(stiff, k) for k in ("contact_style", "stiffness", "timestep", "pour_method")} | base
    if threads > 1:
        base = dict(base, accelerator="omp", threads=threads)
    given = seed if seed is not None else base.get("seed")
    entropy = resolve_entropy(given if given is not None else _stored_entropy(out))
    single = len(thetas) == 1 and replicas == 1
    specs = [(cfg, out if single else out / name)
             for cfg, name in replica_configs(base, thetas, n=n, times=t_list, seed=entropy, replicas=replicas,
                                              spawn_keys=not single)]
    if not single:
        check_batch_folder(out)
    for cfg, folder in specs:  # refusals before any run starts: the folder, the geometry, the cost
        check_run_folder(folder)
        layout = build_layout(cfg)
        est = run_estimate(cfg, layout, cores=(mpi or 1) * threads)
        check_estimate(est, max_wall_s=MAX_DAYS * 86400, confirmed=yes)
        check_stiffness(cfg, layout)
    # the estimate, on stderr (stdout stays the JSON summary)
    typer.echo(f"dem run: theta = {specs[-1][0].theta:g}, N = {specs[-1][0].n}: {format_estimate(est)}"
               + (f" (each of {len(specs)} runs)" if len(specs) > 1 else ""), err=True)
    _lammps_or_fail()
    results = []
    if single and (mpi is None or mpi == 1):
        cfg, folder = specs[0]
        try:
            res = run_dem(cfg, folder, progress=progress)
        except DemError as exc:
            fail(str(exc))
        results.append({"out": str(folder), "theta": cfg.theta,
                        "observables": res.observables[["t", "S1", "chi", "mean_degree"]].to_dict("records")})
    else:
        results = _run_side_by_side(specs, jobs=jobs, ranks=mpi or 1, progress=progress and single,
                                    launcher=launcher, threads=threads)
    if lift_after:
        for r in results:
            if "error" in r:
                continue
            try:
                s = lift_clusters(r["out"], progress=progress and single).summary
            except DemError as exc:
                r["error"] = f"lift: {exc}"
                continue
            r["lift"] = {k: s[k] for k in ("cluster_sizes", "S1", "chi", "mean_degree")}
    if json_out:
        echo_json({"seed": entropy, "runs": results})
    else:
        for r in results:
            typer.echo(f"{r['out']}: " + ("failed: " + r["error"] if "error" in r else "done"))
            for row in r.get("observables", []):
                typer.echo(f"   t = {row['t']:8.3f} s   S1 = {row['S1']:.3f}   chi = {row['chi']:.3f}   "
                           f"<k> = {row['mean_degree']:.3f}")
            if "lift" in r:
                lf = r["lift"]
                typer.echo(f"   lifted: {len(lf['cluster_sizes'])} clusters, S1 = {lf['S1']:.3f}, "
                           f"chi = {lf['chi']:.3f}, <k> = {lf['mean_degree']:.3f}")
    if any("error" in r for r in results):
        raise typer.Exit(1)


def _run_side_by_side(specs, *, jobs: int | None, ranks: int, progress: bool, launcher: str | None = None,
                      threads: int = 1) -> list[dict]:
    """Each run in its own process (`python -m tanglenet.dem.worker`, under the MPI launcher with
    ranks > 1), at most `jobs` at once (:func:`tanglenet.dem.worker.run_workers`)."""
    if ranks > 1 and launcher is None and not mpiexec_path():
        fail("--mpi needs mpiexec (it comes with the mpich wheel of the tanglenet[dem] extra)")
    jobs = jobs or max(1, (os.cpu_count() or 1) // (ranks * threads))
    done = run_workers([{"config": cfg.to_dict(), "out": str(folder), "ranks": ranks, "progress": progress}
                        for cfg, folder in specs], jobs=jobs, ranks=ranks, launcher=launcher)
    results = []
    for (cfg, folder), d in zip(specs, done):
        if "error" in d:
            results.append({"out": str(folder), "theta": cfg.theta, "error": d["error"]})
        else:
            obs = pd.read_csv(Path(folder) / "observables.csv")
            results.append({"out": str(folder), "theta": cfg.theta,
                            "observables": obs[["t", "S1", "chi", "mean_degree"]].to_dict("records")})
    return results


@dem_app.command("restore")
def restore(
    shipped: str = typer.Argument(..., help="A shipped run: its name (a folder of tanglenet/data/dem, e.g. "
                                                "n1400_theta20_r0) or a folder holding shipped.json."),
    out: Path = typer.Option(..., "--out", help="New (or empty) run folder to make."),
    upto: Optional[float] = typer.Option(None, "--upto", help="Only the snapshots at t <= this (s), to shake on "
                                                               "from there; default all."),
):
    """Make a run folder from a shipped run, to shake on (`tanglenet dem run --out DIR --times ...`) or to
    lift (`tanglenet dem lift DIR --time T`): each snapshot's particles from the shipped tables, at rest,
    without contact histories (tanglenet.dem.portable; docs/dem.md, Portable states)."""
    try:
        state = restore_shipped(shipped, out, upto=upto)
    except ValueError as exc:
        fail(str(exc))
    times = ", ".join(f"{s['t']:g}" for s in state["snapshots"])
    typer.echo(f"restored {Path(shipped).name} into {out}: snapshots at t = {times} s (bodies tables, zero velocities)")


@dem_app.command("lift")
def lift(
    run_dir: Path = typer.Argument(..., help="Folder of a shaken run (`tanglenet dem run --out DIR`)."),
    time_s: Optional[float] = typer.Option(None, "--time",
                                           help="Lift from the snapshot at this time (s); default the last."),
    speed: float = typer.Option(0.5, help="Hook speed in units of sqrt(g D) (the paper's 0.5)."),
    gap: float = typer.Option(1.1, help="Completion gap in sphere diameters d (the paper's 1.1)."),
    efficient: bool = typer.Option(
        False, "--efficient/--plain",
        help="Efficient mode: freeze the particles far from everything that moves in a pull (static obstacles, "
             "not integrated; unfrozen when motion comes near). Default --plain: the lift is chaotic beyond a few "
             "tens of particles, so the two modes agree exactly only on small systems (docs/dem.md, Lifting)."),
    freeze_distance: float = typer.Option(3.0, help="Efficient mode: freeze particles at rest farther than this "
                                                     "(surface distance, in D) from the hook."),
    freeze_margin: float = typer.Option(1.5, help="Efficient mode: unfreeze what is within this (in D) of a moving "
                                                   "particle; none is frozen this close to one not at rest; "
                                                   "< --freeze-distance."),
    thaw_force: float = typer.Option(0.1, help="Efficient mode: unfreeze a particle when the force on one of its "
                                               "spheres changes by more than this many particle weights."),
    wall_shell: float = typer.Option(2.0, help="Run the funnel wall fix on the spheres within this (d) of the wall "
                                               "only (exact, faster); 0 = on every sphere."),
    max_rise: Optional[float] = typer.Option(None, help="Give up a pull when the hook has risen this far (d) "
                                                        "without completing a cluster; default the physical bound "
                                                        "((particles left + 10) x (D + d) + the hook's height). A lift "
                                                        "that gave up resumes with a larger value."),
    exclude_frozen_pairs: bool = typer.Option(
        False, "--exclude-frozen-pairs",
        help="Efficient mode: also drop frozen-frozen pairs from the neighbour list (faster; loses their friction "
             "history)."),
    threads: Optional[int] = typer.Option(None, "--threads", help="OpenMP threads (speed only; default: as the run "
                                                                   "was made)."),
    progress: bool = typer.Option(True, "--progress/--no-progress"),
    json_out: bool = typer.Option(False, "--json", help="Print cluster_sizes (lift order), S1, chi, mean_degree."),
):
    """Lift the clusters one by one from the top of a shaken packing (restart-safe: resumes after the
    last completed cluster; resume with the same mode and parameters)."""
    cfg = LiftConfig(speed=speed, gap=gap, mode="efficient" if efficient else "plain",
                     freeze_distance=freeze_distance, freeze_margin=freeze_margin, thaw_force=thaw_force,
                     exclude_frozen_pairs=exclude_frozen_pairs, wall_shell=wall_shell if wall_shell else None,
                     max_rise=max_rise)
    if threads is not None and not 1 <= threads <= (os.cpu_count() or 1):
        raise ValueError(f"--threads must be between 1 and the {os.cpu_count()} cores of this machine, got {threads}")
    _lammps_or_fail()
    try:
        res = lift_clusters(run_dir, t=time_s, config=cfg, progress=progress, threads=threads)
    except DemError as exc:
        fail(str(exc))
    s = res.summary
    if json_out:
        echo_json({k: s[k] for k in ("t", "n", "cluster_sizes", "S1", "S2", "chi", "mean_degree", "num_links",
                                     "in_container", "num_frozen", "num_unfreezes", "freeze_breaches",
                                     "thaw_force_max", "num_spilled")}
                  | {"mode": cfg.mode, "out": str(res.out)})
    else:
        typer.echo(f"{len(s['cluster_sizes'])} clusters lifted ({cfg.mode} mode) from {run_dir} at t = {s['t']} s "
                   f"-> {res.out}")
        if cfg.efficient:
            typer.echo(f"  frozen: {s['num_frozen']} particle-hooks, {s['num_unfreezes']} unfreezes, "
                       f"{s['freeze_breaches']} breaches, largest force change at a thaw "
                       f"{s['thaw_force_max']:.3g} particle weights")
            if s["thaw_force_max"] > 1.0:
                typer.echo(f"  warning: a frozen particle was pushed by {s['thaw_force_max']:.3g} particle weights "
                           "before it was unfrozen: the freeze distance is too small for this packing (lift with "
                           "--plain or a larger --freeze-distance)", err=True)
        if s["num_spilled"]:
            typer.echo(f"  {s['num_spilled']} particle(s) fell out over the rim, each recorded as a cluster of one")
        typer.echo(f"  lifted:       S1 = {s['S1']:.3f}  chi = {s['chi']:.3f}  <k> = {s['mean_degree']:.3f}")
        ic = s["in_container"]
        typer.echo(f"  in-container: S1 = {ic['S1']:.3f}  chi = {ic['chi']:.3f}  <k> = {ic['mean_degree']:.3f}")


@dem_app.command("progress")
def progress_cmd(
    run_dir: Path = typer.Argument(..., help="Folder of a run with a lift in progress or done."),
    time_s: Optional[float] = typer.Option(None, "--time", help="The lift from the snapshot at this time (s); "
                                                                "default the latest lifted."),
    json_out: bool = typer.Option(False, "--json", help="Print the progress as JSON."),
):
    """How far a lift has come, from its files alone (safe while it runs; no LAMMPS needed): clusters
    and particles lifted, and the pull committed half-way, if any (hook rise, the chain hanging from it)."""
    try:
        p = lift_progress(run_dir, t=time_s)
    except (DemError, ValueError) as exc:
        fail(str(exc))
    if json_out:
        echo_json(p)
        return
    typer.echo(f"{p['run']}: lift at t = {p['t']:g} s ({p['mode']}), {'done' if p['done'] else 'in progress'}: "
               f"{p['clusters']} clusters, {p['particles_lifted']} of {p['n']} particles lifted (largest "
               f"{p['largest']}), {p['steps']} steps and {p['wall_s'] / 3600:.2f} h in completed pulls")
    q = p["pull"]
    if q:
        line = f"  pull of mol {q['hook_mol']}: {q['steps']} steps, {q['wall_s'] / 3600:.2f} h, hook risen {q['rise']:g} d"
        if "hook_z" in q:
            line += (f"; hook at z = {q['hook_z']:.1f} d, {q['hanging']} particles rising with it (lowest at "
                     f"z = {q['hanging_bottom']:.1f} d)"
                     + (f", highest particle not rising z = {q['rest_top']:.1f} d" if q["rest_top"] is not None else ""))
        typer.echo(line)
