"""The DEM stage of ``tanglenet reproduce``: a small shaken-packing study, its numbers and figures.

:func:`reproduce_stage` pours, settles and shakes C-particles of two opening angles (one at the
``tiny`` scale), records the in-container S1(t), chi(t), <k>(t) and the alpha-shape densities
(eta, phi) at a few snapshot times, lifts the clusters out where the scale's time budget allows,
and draws S1/chi/<k> against t and in-container against lifted values
(:mod:`tanglenet.plotting.dem`) and, where lifts ran, the lifted-network figures of
:mod:`tanglenet.study.lift_figures` (Figs. 1d,f,g,i, 2b-d, 3a-d, 4e,f) against the ring-model results
of the enclosing ``tanglenet reproduce`` run (:func:`_ring_results`).

=====  =================================================  ============================================
scale  runs                                               measured wall time (2 cores, load ~1.5)
=====  =================================================  ============================================
tiny   theta = 72 deg, N = 6, t = 0, 0.02 s; one lift     7-10 s (CI smoke test)
quick  theta = 20, 112 deg, N = 50, t = 0, 0.1, 0.25,    78 s (the two angles side by side)
       0.5 s; lifts at t = 0.5 s
full   theta = 20, 112 deg, N = 500, t = 0 ... 2 s;       not measured; 0.5-4 h (docs/reproduce.md: an
       lifts at t = 2 s                                   estimate from the measured step and lift rates)
=====  =================================================  ============================================

The tiny and quick funnels are narrow (floor 20 d and 12 d, pour cylinder 3.5 D) so that a
handful of particles make a packing; full uses the paper-like defaults of :class:`DemConfig`.

Each run is a process of its own (``python -m tanglenet.dem.worker``; the two angles side by
side), so LAMMPS never loads into the caller's process; its output goes to
``<out_dir>/theta<θ>_r0/worker.log`` (at the full scale with the progress bar of the shaking).
Resume-safe: the runs and lifts keep their restarts, and a rerun skips the snapshots and lifted
clusters that are finished.

Seeds: the stage's root entropy ``seed`` is every run's ``DemConfig.seed``, with spawn key
(theta index, 0), exactly as ``tanglenet dem run --theta 20,112`` does; the LAMMPS insertion
seeds follow from it (:func:`tanglenet.dem.run.lammps_seeds`).
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from ..dem.config import replica_configs
from ..dem.results import angle_label, bond_prediction, effective_density_points, lift_table, load_lifts, observables_tables
from ..dem.run import snapshot_name
from ..dem.shipped import shipped_runs
from ..dem.worker import run_workers
from ..io import jsonable, read_json
from ..models import sample
from ..observables import adjacency_eigenvalues, spectral_density
from ..stats import mean_sem
from ..plotting.dem import alpha_shape_3d, dem_panel, lifted_vs_time_panel, packing_panel
from ..plotting.networks import network_drawing
from ..plotting.spectra import spectra_comparison
from ..plotting.style import new_figure, panel_letter, save_figure
from ..reference import PAPER_ETA_C_RING
from . import lift_figures as pl
from .run_data import pooled_cluster_sizes

__all__ = ["DemScale", "DEM_SCALES", "reproduce_stage", "shipped_groups", "shipped_table", "shipped_provenance",
           "shipped_stage"]


@dataclass(frozen=True)
class DemScale:
    """The DEM runs of one ``reproduce`` scale: opening angles, N, snapshot times (s), the snapshot
    times to lift from, and any other :class:`~tanglenet.dem.config.DemConfig` parameters."""

    thetas: tuple[float, ...]
    n: int
    times: tuple[float, ...]
    lift_times: tuple[float, ...] = ()
    config: dict = field(default_factory=dict)


#: narrow funnels for the small systems (as in docs/dem.md, "Lifted vs in-container, N = 40")
_NARROW_TINY = {"bottom_diameter": 20.0, "pour_diameter_D": 3.5, "settle_ke": 1e-3, "observables": None}
_NARROW_QUICK = {"bottom_diameter": 12.0, "pour_diameter_D": 3.5}

DEM_SCALES = {
    "tiny": DemScale(thetas=(72.0,), n=6, times=(0.0, 0.02), lift_times=(0.02,), config=_NARROW_TINY),
    "quick": DemScale(thetas=(20.0, 112.0), n=50, times=(0.0, 0.1, 0.25, 0.5), lift_times=(0.5,),
                      config=_NARROW_QUICK),
    "full": DemScale(thetas=(20.0, 112.0), n=500, times=(0.0, 0.25, 0.5, 1.0, 2.0), lift_times=(2.0,)),
}

_OBS_COLUMNS = ("t", "S1", "chi", "mean_degree", "num_links", "height_mean", "volume", "eta_alpha",
                "packing_fraction")


def _label(theta: float) -> str:
    return f"θ = {theta:g}°"


def reproduce_stage(out_dir, *, scale: str, seed: int, jobs: int | None = None) -> dict:
    """Run (or resume) the DEM runs of ``scale`` ("tiny", "quick", "full") into ``out_dir``.

    ``seed`` is the root entropy of every run (spawn key (theta index, 0)); ``jobs`` runs side by
    side (default: one per core, at most one per angle).  Returns a JSON-friendly dict:
    ``scale``, ``n``, ``runs`` (per angle: ``theta``, ``folder`` relative to ``out_dir``,
    ``observables``: one dict per snapshot with t, S1, chi, mean_degree, num_links, height_mean,
    volume, eta_alpha, packing_fraction; ``lifts``: t, S1, chi, mean_degree, cluster_sizes and the
    in-container values of that snapshot), ``figures`` (stem -> PNG path relative to ``out_dir``),
    ``figures_skipped`` (stem -> why that figure was not drawn) and ``wall_s``.  Raises
    ``RuntimeError`` with the worker's log tail if a run fails.
    """
    if scale not in DEM_SCALES:
        raise ValueError(f"unknown DEM scale {scale!r}; choose one of {', '.join(DEM_SCALES)}")
    sc = DEM_SCALES[scale]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    specs = [{"config": cfg.to_dict(), "out": str(out / name), "ranks": 1, "progress": scale == "full",
              "lift_times": list(sc.lift_times)}
             for cfg, name in replica_configs(sc.config, sc.thetas, n=sc.n, times=sc.times, seed=int(seed))]
    jobs = jobs or max(1, min(len(specs), os.cpu_count() or 1))
    done = run_workers(specs, jobs=jobs)
    failed = [d for d in done if d["returncode"] != 0]
    if failed:
        raise RuntimeError("DEM run(s) failed: " + "; ".join(f"{d['out']}: {d.get('error', '')[-300:]}"
                                                              for d in failed))
    runs, tables, lifts = [], {}, {}
    for theta, spec in zip(sc.thetas, specs):
        folder = Path(spec["out"])
        obs = pd.read_csv(folder / "observables.csv")
        cols = [c for c in _OBS_COLUMNS if c in obs.columns]
        rows = jsonable(obs[cols].astype(float).to_dict("records"), finite_only=True)
        summaries = []
        for t in sc.lift_times:
            s = read_json(folder / f"lift_{snapshot_name(t)}" / "summary.json")
            summaries.append({"t": s["t"], "S1": s["S1"], "chi": s["chi"], "mean_degree": s["mean_degree"],
                              "num_clusters": s["num_clusters"], "cluster_sizes": s["cluster_sizes"],
                              "in_container": s["in_container"], "wall_s": s.get("wall_s")})
        tables[_label(theta)] = obs
        lifts[_label(theta)] = summaries
        runs.append({"theta": theta, "n": sc.n, "folder": folder.name, "observables": rows, "lifts": summaries})
    skipped = {}
    figures = _figures(out, tables, lifts, folders={_label(th): Path(sp["out"]) for th, sp in zip(sc.thetas, specs)},
                       skipped=skipped)
    return {"scale": scale, "n": sc.n, "thetas": list(sc.thetas), "times": list(sc.times),
            "lift_times": list(sc.lift_times), "runs": runs, "figures": figures, "figures_skipped": skipped,
            "run_wall_s": {Path(d["out"]).name: d["wall_s"] for d in done}, "wall_s": time.perf_counter() - t0}


def _ring_results(out: Path) -> dict:
    """The ring-model results of the ``tanglenet reproduce`` run that holds ``out`` (= its ``dem/``):
    the curve tables ``ring`` (data/ring_broad_summary.csv) and ``eccentricity``
    (data/ring_eccentricity_summary.csv), the eta(<k>; N) ``fits`` (stages/ring_fss.json) and the
    collapse's ``eta_c`` (stages/collapse.json), the non-periodic ``sphere`` curve table
    (data/sphere_broad_summary.csv) and ``ring_sizes``, the ring n_s nearest <k> = 2.1 of the
    ring_broad sweep (:func:`tanglenet.study.run_data.pooled_cluster_sizes`); each None when that
    stage has not run."""
    root = out.parent
    res = {"ring": None, "eccentricity": None, "fits": None, "eta_c": None, "sphere": None, "ring_sizes": None,
           "ring_sizes_all": None}
    try:
        if read_json(root / "manifest.json").get("kind") != "tanglenet.reproduce":
            return res
    except (OSError, ValueError):
        return res
    for key, name in (("ring", "ring_broad_summary.csv"), ("eccentricity", "ring_eccentricity_summary.csv")):
        if (root / "data" / name).exists():
            res[key] = pd.read_csv(root / "data" / name)
    if (root / "data" / "sphere_broad_summary.csv").exists():
        sph = pd.read_csv(root / "data" / "sphere_broad_summary.csv")
        res["sphere"] = sph[~sph["periodic"].astype(bool)] if "periodic" in sph else sph
    try:  # one read of the sweep store: <k> = 2.1 (Fig. 3g) and a grid of <k> (Extended Data Fig. 6)
        pooled = pooled_cluster_sizes(root, targets=(2.1,) + tuple(np.round(np.arange(1.75, 4.1, 0.3), 2)))
    except (OSError, ValueError, KeyError):
        pooled = {}  # no ring_broad sweep in this run: the ring n_s stay None
    if pooled:
        res["ring_sizes"] = min(pooled.values(), key=lambda d: abs(d["mean_degree"] - 2.1))
        res["ring_sizes_all"] = pooled
    for key, stage, field_ in (("fits", "ring_fss", "fits"), ("eta_c", "collapse", "eta_c_used")):
        p = root / "stages" / f"{stage}.json"
        if p.exists():
            res[key] = read_json(p).get(field_)
    return res


def _figures(out: Path, tables: dict, lifts: dict, *, folders: dict | None = None, skipped: dict | None = None) -> dict:
    """figures/dem_time (S1, chi, <k> against t), figures/dem_packing (alpha-shape eta and phi
    against t) and, with lifts, figures/dem_lifted (in-container vs lifted S1 and <k> against t)
    and the lifted-network figures of :mod:`tanglenet.study.lift_figures` (``folders``: label -> run
    folder): dem_lifted_time (Figs. 1f,g,i), dem_degree_time (Fig. 2d), dem_degree_distribution
    (Fig. 2b,c), dem_percolation (Fig. 3a,b, against the ring CP curve of this reproduce run),
    dem_vertical_length (Fig. 3c,d), dem_fss (Fig. 4e,f with this run's eta(<k>; N) fits) and
    dem_lifted_3d (Fig. 1d); PNG + PDF.  A figure whose data are missing is not drawn: its reason
    goes to ``skipped`` (stem -> reason) and to stderr."""
    skipped = {} if skipped is None else skipped
    fig_dir = out / "figures"
    figs = {}
    dem_panel(tables, fig_dir / "dem_time")
    figs["dem_time"] = "figures/dem_time.png"
    packing_panel(tables, fig_dir / "dem_packing")
    figs["dem_packing"] = "figures/dem_packing.png"
    if not any(lifts.values()):
        return figs
    lifted_vs_time_panel(tables, lifts, fig_dir / "dem_lifted")
    figs["dem_lifted"] = "figures/dem_lifted.png"
    if not folders:
        return figs

    runs = {label: f for label, f in folders.items() if lifts.get(label)}
    ring = _ring_results(out)
    lift_times = sorted({round(float(x["t"]), 9) for items in lifts.values() for x in items})
    snap_times = sorted({round(float(t), 9) for tab in tables.values() for t in tab["t"]})

    def skip(stem, reason):
        skipped[stem] = reason
        sys.stderr.write(f"DEM figures: {stem} not drawn ({reason})\n")

    def draw(stem, fn):
        try:
            fn(fig_dir / stem)
        except Exception as exc:  # a figure must not sink the stage: the report says what went wrong
            skip(stem, f"failed: {type(exc).__name__}: {exc}")
            return
        figs[stem] = f"figures/{stem}.png"

    if max((len(items) for items in lifts.values()), default=0) >= 2:
        draw("dem_lifted_time", lambda p: pl.lifted_time_panel(runs, path=p))
    else:
        skip("dem_lifted_time", f"lifts at one snapshot time only (t = {', '.join(f'{t:g}' for t in lift_times)} s): "
                                "S1(t) and chi(t) of the lifted clusters need two or more")
    if len(snap_times) >= 2:
        draw("dem_degree_time", lambda p: pl.mean_degree_evolution(runs, path=p))
    else:
        skip("dem_degree_time", "one snapshot time only: <k>(t) needs two or more (the Eq. 2 fit three)")
    draw("dem_degree_distribution", lambda p: pl.degree_distribution_panel(runs, path=p))

    def percolation(p):
        f = pl.percolation_panel(runs, ring=ring["ring"])
        if ring["ring"] is None:
            f.suptitle("no ring CP curve (the ring_broad stage of this reproduce run is missing)", fontsize="small")
        else:
            f.suptitle(f"black: ring CP model, N = {int(ring['ring']['n'].iloc[0])} (this reproduce run); "
                       f"DEM: N = {', '.join(sorted({str(int(t['n'].iloc[0])) for t in tables.values() if 'n' in t}))}",
                       fontsize="small")
        save_figure(f, p)

    draw("dem_percolation", percolation)
    draw("dem_vertical_length", lambda p: pl.vertical_length_panel(runs, ring=ring["eccentricity"], path=p))
    if not ring["fits"]:
        skip("dem_fss", "no eta(<k>; N) fits of the ring model (the ring_fss stage of this reproduce run is missing)")
    else:
        pts = effective_density_points(runs, ring["fits"])
        if not len(pts) or pts["k_extrapolated"].all():
            k_lo, k_hi = pts["k_range"].iloc[0] if len(pts) else (math.nan, math.nan)
            skip("dem_fss", f"every DEM <k> lies outside the range the eta(<k>; N) fit was made on "
                            f"([{k_lo:.2f}, {k_hi:.2f}])")
        else:
            eta_c = ring["eta_c"] if ring["eta_c"] is not None else PAPER_ETA_C_RING
            draw("dem_fss", lambda p: pl.effective_density_collapse(runs, ring["fits"], eta_c=float(eta_c), path=p))
    first = next(iter(runs.values()))
    done = load_lifts(first)
    if done:
        draw("dem_lifted_3d", lambda p: pl.lifted_clusters_3d(done[-1], path=p))
    else:
        skip("dem_lifted_3d", f"{first.name} holds no finished lift")
    return figs


# ----------------------------------------------------------------------------------------------
# the shipped paper-scale runs (tanglenet/data/dem): read, never rerun
# ----------------------------------------------------------------------------------------------

def shipped_groups(root=None, *, problems: list | None = None) -> dict:
    """The usable shipped DEM runs (:func:`tanglenet.dem.shipped.shipped_runs`; the others go to
    ``problems``) grouped by (N, theta): ``{label: [run folders]}`` with labels
    "N = 500, θ = 20° (4 seeds)", in order of N then theta."""
    by = {}
    for info in shipped_runs(root, problems=problems):
        by.setdefault((int(info["n"]), float(info["theta"])), []).append(Path(info["folder"]))
    out = {}
    for (n, theta), folders in sorted(by.items()):
        k = len(folders)
        out[f"N = {n}, {_label(theta)} ({k} seed{'s' if k > 1 else ''})"] = sorted(folders)
    return out


def shipped_table(groups: dict) -> pd.DataFrame:
    """Mean and standard error over seeds of the in-container observables of every shipped group
    at each snapshot time: columns label, n, theta, t, seeds, and ``q``, ``q_sem`` for q in S1,
    chi, mean_degree, height_mean, eta_alpha (standard errors NaN for one seed)."""
    rows = []
    for label, folders in groups.items():
        for run in folders:
            m = read_json(run / "manifest.json")
            obs = pd.read_csv(run / "observables.csv")
            rows.append(obs.assign(label=label, n=int(m["params"]["n"]), theta=float(m["params"]["theta"])))
    if not rows:
        return pd.DataFrame()
    df = pd.concat(rows, ignore_index=True)
    cols = [c for c in ("S1", "chi", "mean_degree", "height_mean", "eta_alpha") if c in df.columns]
    out = mean_sem(df, ["label", "n", "theta", "t"], cols, count="seeds")
    order = {label: i for i, label in enumerate(groups)}
    return out.sort_values(["label", "t"], key=lambda s: s.map(order) if s.name == "label" else s).reset_index(drop=True)


def shipped_provenance(groups: dict) -> list[dict]:
    """Per shipped run: label, folder name, root entropy, spawn key, snapshot times, lifts, git
    revision, LAMMPS version, the command that made it and its shaking wall time (s)."""
    out = []
    for label, folders in groups.items():
        for run in folders:
            info = read_json(run / "shipped.json")
            m = read_json(run / "manifest.json")
            calls = read_json(run / "timing.json").get("calls", []) if (run / "timing.json").exists() else []
            out.append({"label": label, "run": run.name, "entropy": info["entropy"],
                        "spawn_key": m["params"].get("spawn_key"), "times": info["times"], "lifts": info["lifts"],
                        "git_revision": (info.get("git_revision") or "")[:12], "lammps_version": info.get("lammps_version"),
                        "command": info.get("command"),
                        "wall_s": sum(c.get(k, 0.0) for c in calls for k in ("pour_wall_s", "settle_wall_s", "shake_wall_s",
                                                                              "snapshot_wall_s"))})
    return out


def shipped_stage(out_dir, *, root=None, seed: int | None = None) -> dict:
    """Draw the DEM panels from the shipped paper-scale runs into ``out_dir/figures`` (nothing is
    simulated).  Returns ``available`` (False with a ``reason`` when nothing is shipped),
    ``table`` (:func:`shipped_table` rows), ``provenance`` (:func:`shipped_provenance`),
    ``figures`` (stem -> path relative to ``out_dir``) and ``figures_skipped`` (stem -> why).
    ``unusable`` lists the shipped run folders left out and why (another version's format, a
    missing file: :func:`tanglenet.dem.shipped.check_shipped`); the panels are drawn from the rest.
    ``seed``: the root entropy of the model networks drawn beside the lifted spectra
    (:func:`lifted_spectra`); without it that figure is not drawn."""
    problems: list = []
    groups = shipped_groups(root, problems=problems)
    if not groups:
        why = "; ".join(f"{p['folder']}: {p['reason']}" for p in problems)
        return {"available": False, "unusable": problems,
                "reason": f"no usable DEM runs are shipped with this installation (tanglenet/data/dem)" + (
                    f": {why}" if why else "")}
    out = Path(out_dir)
    fig_dir = out / "figures"
    ring = _ring_results(out)
    figs, skipped = {}, {}

    def draw(stem, fn):
        try:
            fn(fig_dir / stem)
        except Exception as exc:  # a figure must not sink the stage: the report says what went wrong
            skipped[stem] = f"failed: {type(exc).__name__}: {exc}"
            sys.stderr.write(f"DEM figures: {stem} not drawn ({skipped[stem]})\n")
            return
        figs[stem] = f"figures/{stem}.png"

    draw("dem_shipped_time", lambda p: dem_panel(observables_tables(groups), p))

    def percolation(p):
        f = pl.percolation_panel(groups, ring=ring["ring"])
        f.suptitle("shipped DEM runs (in-container, every snapshot)" + (
            "" if ring["ring"] is None else f"; black: ring CP model, N = {int(ring['ring']['n'].iloc[0])} (this run)"),
            fontsize="small")
        save_figure(f, p)

    draw("dem_shipped_percolation", percolation)
    draw("dem_shipped_degree_time", lambda p: pl.mean_degree_evolution(groups, path=p))
    draw("dem_shipped_packing", lambda p: packing_panel(observables_tables(groups), p))
    draw("dem_shipped_alpha_shape", lambda p: _alpha_shape_figure(groups, p))
    draw("dem_shipped_incontainer_sizes", lambda p: pl.in_container_cluster_size_panel(
        _largest_run(groups), ring_sizes=ring["ring_sizes_all"], path=p))
    if any(read_json(r / "shipped.json")["lifts"] for fs in groups.values() for r in fs):
        draw("dem_shipped_degree_distribution", lambda p: pl.degree_distribution_panel(groups, path=p))
        draw("dem_shipped_vertical_length", lambda p: pl.vertical_length_panel(groups, ring=ring["eccentricity"], path=p))
        draw("dem_shipped_network", lambda p: _lifted_network_figure(groups, p))
        draw("dem_shipped_lifted_time", lambda p: pl.lifted_time_panel(groups, path=p))
        draw("dem_shipped_lifted_theta", lambda p: pl.lifted_theta_panel(groups, path=p))
        draw("dem_shipped_cluster_sizes", lambda p: pl.lifted_cluster_size_panel(groups, ring_sizes=ring["ring_sizes_all"],
                                                                                 ring=ring["ring"], path=p))
    else:
        skipped["dem_shipped_lifts"] = "no shipped run holds a lift yet (P(k) after lifting, L_z/D: Figs. 2b,c, 3c,d)"
    if seed is not None and any(load_lifts(r) for fs in groups.values() for r in fs):
        draw("dem_shipped_spectra", lambda p: _spectra_figure(lifted_spectra(groups, entropy=seed), p))
    draw("dem_shipped_networks", lambda p: pl.network_comparison_panel(groups, ring=ring["ring"], sphere=ring["sphere"],
                                                                       ring_sizes=ring["ring_sizes"], path=p))
    # Fig. 4e,f: the in-container networks of every theta, and as the paper draws it, the lifted
    # networks of theta = 20 deg (one colour per N)
    params = {r: read_json(r / "manifest.json")["params"] for fs in groups.values() for r in fs}
    has_lifts = {r: bool(read_json(r / "shipped.json")["lifts"]) for r in params}
    lifted20 = {label: fs for label, fs in groups.items()
                if all(float(params[r]["theta"]) == 20.0 for r in fs) and any(has_lifts[r] for r in fs)}
    eta_c = float(ring["eta_c"] if ring["eta_c"] is not None else PAPER_ETA_C_RING)
    for stem, runs, states, sizes, what in (
            ("dem_shipped_fss", groups, ("in-container",), {int(params[r]["n"]) for r in params}, "the shipped runs"),
            ("dem_shipped_fss_lifted", lifted20, ("lifted",),
             {int(params[r]["n"]) for fs in lifted20.values() for r in fs if has_lifts[r]},
             "the shipped theta = 20 deg lifts")):
        if len(sizes) < 2:
            skipped[stem] = f"{what} are at N = {sorted(sizes)} only: Fig. 4e,f needs several N"
        elif not ring["fits"]:
            skipped[stem] = "no eta(<k>; N) fits of the ring model (the ring_fss stage of this run is missing)"
        else:
            draw(stem, lambda p, runs=runs, states=states: pl.effective_density_collapse(
                runs, ring["fits"], eta_c=eta_c, states=states, path=p))
    table = shipped_table(groups)
    lifts, bonds = shipped_lifts(groups)
    return {"available": True, "groups": {k: [f.name for f in v] for k, v in groups.items()},
            "table": jsonable(table.to_dict("records"), finite_only=True), "provenance": shipped_provenance(groups),
            "lifts": jsonable(lifts.to_dict("records"), finite_only=True),
            "bonds": jsonable(bonds.to_dict("records"), finite_only=True),
            "figures": figs, "figures_skipped": skipped, "unusable": problems}


def _lifted_network_figure(groups: dict, path, *, seed: int = 0) -> None:
    """Fig. 2a for the shipped lifts: the lifted network of the smallest and of the largest angle,
    each at its latest lift, drawn with a force-directed layout (components packed from the largest;
    :func:`tanglenet.plotting.networks.network_drawing`, seeded)."""
    lifts = [(float(read_json(r / "manifest.json")["params"]["theta"]), lf) for fs in groups.values() for r in fs
             for lf in load_lifts(r)]
    if not lifts:
        raise ValueError("no shipped lifts")
    thetas = sorted({th for th, _ in lifts})
    picks = [max((x for x in lifts if x[0] == th), key=lambda x: (x[1].t, x[1].run.name)) for th in
             dict.fromkeys((thetas[0], thetas[-1]))]
    fig, axes = new_figure(4.8 * len(picks), 4.8, ncols=len(picks))
    for ax, (th, lf), letter in zip(np.atleast_1d(axes), picks, ("a", "a'")):
        network_drawing((lf.n, lf.edges), ax, seed=seed)
        ax.set_title(rf"lifted, $\theta$ = {th:g}°, N = {lf.n}, t = {lf.t:g} s ({lf.run.name}), "
                     rf"$\langle k\rangle$ = {2.0 * len(lf.edges) / lf.n:.2f}", fontsize="small", loc="right")
        panel_letter(ax, letter)
    save_figure(fig, path)


def _largest_run(groups: dict) -> Path:
    """The shipped run with the most particles (ties: the most snapshots)."""
    runs = [r for fs in groups.values() for r in fs]
    return max(runs, key=lambda r: (int(read_json(r / "manifest.json")["params"]["n"]),
                                    len(read_json(r / "shipped.json")["times"])))


def _alpha_shape_figure(groups: dict, path) -> None:
    """Extended Data Fig. 8a for the shipped run with the most particles, at its last snapshot."""
    run = _largest_run(groups)
    params = read_json(run / "manifest.json")["params"]
    t = max(float(x) for x in read_json(run / "shipped.json")["times"])
    snap = pd.read_parquet(run / "snapshots" / f"{snapshot_name(t)}.parquet")
    alpha_shape_3d(snap[["x", "y", "z"]].to_numpy(), diameter=float(params["ring_diameter"]),
                   title=f"theta = {float(params['theta']):g} deg, t = {t:g} s", path=path)


#: spawn key of the model networks drawn beside the lifted DEM spectra (shipped stage); with the
#: run's root entropy they are one recorded stream.
SPECTRA_SPAWN_KEY = (91,)


def lifted_spectra(groups: dict, *, entropy: int, samples: int = 20, max_panels: int = 3) -> list[dict]:
    r"""Fig. 3f / Extended Data Fig. 9 for the shipped lifts: the adjacency spectrum of each lifted
    network (all N particles, :func:`tanglenet.observables.adjacency_eigenvalues`, exact) beside the
    ring CP model and an ER graph of the same N and the same :math:`\langle k\rangle` (periodic
    cube, :math:`\eta = \langle k\rangle`; ER :math:`p = \langle k\rangle/(N-1)`), ``samples``
    networks each, averaged; the ring and ER draws come from ``SeedSequence(entropy,
    spawn_key=SPECTRA_SPAWN_KEY + (panel, model, sample))``.

    The lifts drawn: the smallest-angle lift first (the paper's theta = 20 deg panel), then the
    others by angle, at most ``max_panels``.  Each dict: ``label``, ``theta``, ``t``, ``n``,
    ``mean_degree`` and ``spectra`` (label -> :class:`~tanglenet.observables.SpectralDensity`;
    the DEM entry's label starts with "DEM").
    """
    lifts = sorted((lf for fs in groups.values() for r in fs for lf in load_lifts(r)), key=lambda x: (x.theta, x.t, str(x.run)))
    seen, chosen = set(), []
    for lf in lifts:  # one lift per angle
        if lf.theta not in seen:
            seen.add(lf.theta)
            chosen.append(lf)
    out = []
    with threadpool_limits(1, user_api="blas"):  # many small eigvalsh: threads only spin on a busy machine
        for p, lf in enumerate(chosen[:max_panels]):
            out.append(_lifted_spectrum(p, lf, entropy=entropy, samples=samples))
    return out


def _lifted_spectrum(p: int, lf, *, entropy: int, samples: int) -> dict:
    """Panel ``p`` of :func:`lifted_spectra`: one lift's spectrum and its ring CP and ER references."""
    k = 2.0 * len(lf.edges) / lf.n
    spectra = {rf"DEM lifted, θ = {lf.theta:g}°, $t$ = {lf.t:g} s":
               spectral_density(adjacency_eigenvalues(lf.n, lf.edges, part="all"))}
    for m, model in enumerate(("ring", "er")):
        vals = [adjacency_eigenvalues(lf.n, sample(model, lf.n, k, periodic=model == "ring",
                                                   rng=np.random.SeedSequence(entropy, spawn_key=SPECTRA_SPAWN_KEY + (p, m, i))).edges,
                                      part="all") for i in range(samples)]
        spectra[f"{'ring CP' if model == 'ring' else 'ER'}, {samples} networks"] = spectral_density(np.concatenate(vals))
    return {"label": angle_label(lf.theta), "theta": lf.theta, "t": lf.t, "n": lf.n, "mean_degree": k, "spectra": spectra}


def _spectra_figure(panels: list[dict], path) -> None:
    fig, axes = new_figure(4.2 * len(panels), 3.6, ncols=len(panels))
    axes = np.atleast_1d(axes)
    for i, (ax, d) in enumerate(zip(axes, panels)):
        spectra_comparison(d["spectra"], ax)
        ax.set_title(rf"N = {d['n']}, $\langle k\rangle$ = {d['mean_degree']:.2f}", fontsize="small")
        ax.legend(frameon=False, fontsize="xx-small")
        panel_letter(ax, "f" + "'" * i)
    save_figure(fig, path)


def shipped_lifts(groups: dict) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The finished lifts of the shipped runs: one row per lift (:func:`tanglenet.dem.results.lift_table`:
    lifted S1, chi, <k> beside the in-container values of the same snapshot), and the
    bond-prediction table of every lift (:func:`tanglenet.dem.results.bond_prediction`: precision
    and recall of Hopf vs the arc criteria for lifted-cluster co-membership).  Empty frames when
    no shipped run holds a lift."""
    lifts = lift_table(groups)
    bonds = [bond_prediction(lf) for fs in groups.values() for r in fs for lf in load_lifts(r)]
    return lifts, (pd.concat(bonds, ignore_index=True) if bonds else pd.DataFrame())
