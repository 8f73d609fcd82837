"""`tanglenet experiment ...`: measured cluster weights, Eq. 2 fits, alpha-shape volume (docs/experiment.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..dem.particles import build_c_particle
from ..experiment.evolution import fit_log_growth_table
from ..experiment.simulated import simulate_cluster_weights, write_simulated
from ..experiment.volume import packing_table, sphere_union_volume, torus_segment_volume
from ..experiment.weights import summarize_weights, weight_params
from ..io import atomic_write_bytes, check_output_folder, file_sha256, read_table, write_manifest, write_table
from ..plotting import experiment as figs
from ..io import jsonable
from ..resources import require_memory
from .app import app, echo_json

experiment = typer.Typer(help="Measured data: cluster weights (S1, chi), Eq. 2 fits of <k>(t), alpha-shape volume "
                              "and packing fraction.  See docs/experiment.md.",
                         no_args_is_help=True, pretty_exceptions_enable=False)
app.add_typer(experiment, name="experiment")

FORCE_HELP = ("Write into --out even if it holds other files, another result, or this command's result made from "
              "other inputs or parameters (never over an input).")


SUMMARIZE_KIND = "tanglenet.experiment.summarize"
FIT_KIND = "tanglenet.experiment.fit-evolution"
VOLUME_KIND = "tanglenet.experiment.volume"
SIMULATED_KIND = "tanglenet.experiment.simulated"
#: memory per simulated ring and trial (a ring-model sample at the example's densities, several (theta, t))
SIMULATED_BYTES = 4_000


def _per_dataset(text: Optional[str], what: str, integer: bool = False):
    """'0.165' -> 0.165; '25:0.165,45:0.155' -> {25.0: 0.165, 45.0: 0.155}; None -> None (table column)."""
    if text is None:
        return None
    conv = (lambda v: int(float(v)) if float(v).is_integer() else None) if integer else float

    def value(part):
        try:
            v = conv(part.strip())
        except ValueError:
            v = None
        if v is None:
            raise ValueError(f"{what}: {part.strip()!r} is not {'an integer' if integer else 'a number'}")
        return v

    if ":" not in text:
        return value(text)
    out = {}
    for item in text.split(","):
        if not item.strip():
            continue
        if ":" not in item:
            raise ValueError(f"{what}: {item.strip()!r} is not THETA:VALUE (e.g. 25:0.165,45:0.155)")
        key, val = item.split(":", 1)
        try:
            theta = float(key)
        except ValueError:
            raise ValueError(f"{what}: theta {key.strip()!r} is not a number") from None
        out[theta] = value(val)
    return out


def _strict(obj):
    """NaN/inf -> None, numpy scalars -> Python, for strict JSON."""
    return jsonable(obj, finite_only=True)


def _plotting():
    try:
        import matplotlib  # noqa: F401

    except ImportError as exc:
        raise ValueError(f"figures need matplotlib (pip install 'tanglenet[plot]'), or pass --no-figures: {exc}") from exc
    return figs


def _save(fig, path: Path) -> str:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())
    return path.name


@experiment.command()
def summarize(
    table: Path = typer.Argument(..., help="Cluster-weight table (CSV or Parquet): one row per weighed cluster, columns "
                                           "trial, theta_deg, t_s, mass_g (grams)."),
    particle_mass: Optional[str] = typer.Option(None, "--particle-mass", help="Mass of one particle m_p in grams, or "
                                                "per data set THETA:M,... (e.g. 25:0.165,45:0.155); default: column "
                                                "particle_mass_g."),
    n_particles: Optional[str] = typer.Option(None, "--n-particles", help="Total particle number N, or THETA:N,...; "
                                              "default: column n_particles."),
    min_mass: float = typer.Option(3.5, "--min-mass", help="Clusters lighter than this (grams) are dropped, as in the "
                                   "paper (3.5 g); their total mass is reported."),
    mass_tolerance: float = typer.Option(0.02, "--mass-tolerance", help="Relative tolerance of the checks m_i <= N m_p "
                                         "and sum over a trial <= N m_p."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder for the tables, manifest.json and figures."),
    fmt: str = typer.Option("csv", "--format", help="Table format in --out: csv or parquet."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write PNG figures into --out (needs matplotlib)."),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON list, one object per (theta, t)."),
):
    """S1, chi per trial and their ensemble mean, standard error and bimodality per (theta, t)."""
    if fmt not in ("csv", "parquet"):
        raise ValueError(f"--format must be csv or parquet, got {fmt!r}")
    mp, npart = _per_dataset(particle_mass, "--particle-mass"), _per_dataset(n_particles, "--n-particles", integer=True)
    if out is not None:
        params = {"command": "experiment summarize", "table": str(table), "table_sha256": file_sha256(table),
                  **weight_params(particle_mass_g=mp, n_particles=npart, min_mass_g=min_mass,
                                  mass_tolerance=mass_tolerance), "format": fmt}
        check_output_folder(out, SUMMARIZE_KIND, params=params, inputs=[table], force=force)
    res = summarize_weights(table, particle_mass_g=mp, n_particles=npart, min_mass_g=min_mass,
                            mass_tolerance=mass_tolerance)
    written = []
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for name, df in (("conditions", res.conditions), ("trials", res.trials), ("clusters", res.clusters)):
            written.append(write_table(out / f"{name}.{fmt}", df).name)
        if figures:
            figs = _plotting()
            for name, func in (("S1_heatmap", figs.s1_heatmap), ("S1_vs_t", figs.s1_evolution),
                               ("chi_vs_t", figs.chi_evolution), ("S1_trials", figs.s1_trials)):
                ax = func(res)
                written.append(_save(ax.figure, out / f"{name}.png"))
        write_manifest(out, params, entropy=None, kind=SUMMARIZE_KIND, files=written, mass_dropped_g=res.mass_dropped_g,
                       num_trials=int(len(res.trials)), num_rows=int(len(res.clusters)))
    if json_out:
        echo_json(res.records())
        return
    typer.echo(f"{len(res.clusters)} clusters in {len(res.trials)} trials; {int((~res.clusters['kept']).sum())} "
               f"clusters below {min_mass:g} g dropped ({res.mass_dropped_g:.4g} g in total)")
    typer.echo(f"{'theta_deg':>9} {'t_s':>8} {'trials':>6} {'S1_mean':>8} {'S1_sem':>8} {'chi_mean':>9} "
               f"{'chi_sem':>8} {'S1_bimod':>8} {'dropped_g':>9}")
    for r in res.conditions.itertuples():
        typer.echo(f"{r.theta_deg:9g} {r.t_s:8g} {r.trials:6d} {r.S1_mean:8.4f} {r.S1_sem:8.4f} {r.chi_mean:9.4g} "
                   f"{r.chi_sem:8.3g} {r.S1_bimodality:8.3f} {r.mass_dropped_g:9.4g}")
    if out is not None:
        typer.echo(f"wrote {', '.join(written)} and manifest.json to {out}")


@experiment.command("fit-evolution")
def fit_evolution(
    table: Path = typer.Argument(..., help="Table (CSV or Parquet) with a time column and an observable column, one row "
                                           "per trial (or per averaged point with --sigma)."),
    value: str = typer.Option("mean_degree", "--value", help="Column to fit (mean_degree, S1, chi, density, ...)."),
    time: str = typer.Option("t_s", "--time", help="Time column (seconds)."),
    group: str = typer.Option("theta_deg", "--group", help="One fit per value of this column; 'none' fits all rows."),
    sigma: Optional[str] = typer.Option(None, "--sigma", help="Column of 1-sigma errors (already averaged data)."),
    per_trial: bool = typer.Option(False, "--per-trial", help="Fit every row unweighted (errors from the scatter) "
                                   "instead of the per-time means weighted by their standard errors."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder for fits.csv, manifest.json and figures."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write a fit-and-residuals PNG per group."),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON list, one object per fit."),
):
    """Fit Eq. 2, y(t) = k0 + alpha ln(1 + t/t0), with parameter errors and goodness of fit."""
    import pandas as pd

    if out is not None:
        params = {"command": "experiment fit-evolution", "table": str(table), "table_sha256": file_sha256(table),
                  "value": value, "time": time, "group": group, "sigma": sigma, "per_trial": per_trial}
        check_output_folder(out, FIT_KIND, params=params, inputs=[table], force=force)
    df = read_table(table)
    fits = fit_log_growth_table(df, value=value, time=time, group=None if group.lower() == "none" else group,
                                sigma=sigma, average=not per_trial)
    rows = [_strict(f.as_dict()) for f in fits]
    if out is not None:
        written = [write_table(out / "fits.csv", pd.DataFrame(rows)).name]
        if figures:
            figs = _plotting()
            for i, f in enumerate(fits):
                ax = figs.log_growth_fit(f)
                written.append(_save(ax.figure, out / f"fit_{i}_{f.label.replace('=', '_') or value}.png"))
        write_manifest(out, params, entropy=None, kind=FIT_KIND, files=written)
    if json_out:
        echo_json(rows)
        return
    for r in rows:
        p = r["p_value"]
        typer.echo(f"{r['label'] or value}: k0 = {r['k0']:.4g} +- {r['k0_err']:.2g}, alpha = {r['alpha']:.4g} +- "
                   f"{r['alpha_err']:.2g}, t0 = {r['t0']:.4g} +- {r['t0_err']:.2g} s; chi2/dof = {r['chi2']:.3g}/"
                   f"{r['dof']}" + (f", p = {p:.3g}" if p is not None else " (unweighted)")
                   + ("  [t0 at its bound]" if r["t0_at_bound"] else "")
                   + ("  [t0 not determined: relative error > 1]"
                      if (r["t0_relative_error"] is None or r["t0_relative_error"] > 1) else ""))


@experiment.command()
def volume(
    config: Path = typer.Argument(..., help="Particle centres (CSV or Parquet) with columns x, y, z (other columns "
                                            "ignored)."),
    diameter: float = typer.Option(..., "--diameter", help="Centreline diameter D (unit of x, y, z)."),
    alpha: Optional[float] = typer.Option(None, "--alpha", help="Alpha radius (a length); default D, as in the paper."),
    thickness: Optional[float] = typer.Option(None, "--thickness", help="Particle thickness d: v_p of a torus segment "
                                              "(or the sphere diameter with --spheres)."),
    opening_deg: Optional[float] = typer.Option(None, "--opening-deg", help="Opening angle theta in degrees."),
    end_caps: bool = typer.Option(False, "--end-caps/--flat-ends", help="Torus segment with hemispherical ends."),
    spheres: Optional[int] = typer.Option(None, "--spheres", help="DEM particle: v_p is the union of this many spheres "
                                          "of diameter --thickness on the arc (tanglenet.dem template)."),
    by: Optional[str] = typer.Option(None, "--by", help="Comma list of columns that label configurations (e.g. "
                                     "t_s,trial): one result per configuration."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder for packing.csv and manifest.json."),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object (a list with --by)."),
):
    """Alpha-shape volume V, n = N/V, eta = n pi D^3/3 and packing fraction phi = n v_p."""
    if out is not None:
        check_output_folder(out, VOLUME_KIND, inputs=[config], force=force)  # before computing v_p
    vp, vp_kind = None, None
    if spheres is not None:
        if thickness is None or opening_deg is None:
            raise ValueError("--spheres needs --thickness (sphere diameter) and --opening-deg")
        cp = build_c_particle(opening_deg, spheres, sphere_diameter=thickness, ring_diameter=diameter)
        vp, _ = sphere_union_volume(cp.positions, thickness)
        vp_kind = f"union of {spheres} spheres of diameter {thickness:g}"
    elif thickness is not None or opening_deg is not None:
        if thickness is None or opening_deg is None:
            raise ValueError("the particle volume needs both --thickness and --opening-deg")
        vp = torus_segment_volume(diameter, thickness, opening_deg, end_caps=end_caps)
        vp_kind = "torus segment" + (" with hemispherical ends" if end_caps else " with flat ends")
    cols = [c.strip() for c in by.split(",") if c.strip()] if by else []
    if out is not None:
        params = {"command": "experiment volume", "config": str(config), "config_sha256": file_sha256(config),
                  "diameter": diameter, "alpha": alpha if alpha is not None else diameter, "thickness": thickness,
                  "opening_deg": opening_deg, "end_caps": end_caps, "spheres": spheres, "by": cols,
                  "particle_volume": vp, "particle_volume_kind": vp_kind}
        check_output_folder(out, VOLUME_KIND, params=params, inputs=[config], force=force)
    df = read_table(config)
    res = packing_table(df, diameter=diameter, by=cols, alpha=alpha, particle_volume=vp)
    res["particle_volume_kind"] = vp_kind
    rows = [_strict(r) for r in res.to_dict(orient="records")]
    if out is not None:
        write_table(out / "packing.csv", res)
        write_manifest(out, params, entropy=None, kind=VOLUME_KIND, files=["packing.csv"])
    if json_out:
        echo_json(rows if cols else rows[0])
    elif cols:
        typer.echo(res.to_string(index=False))
    else:
        for k, v in rows[0].items():
            typer.echo(f"{k:>20}: {v}")


@experiment.command("simulate-weights")
def simulate_weights(
    out: Path = typer.Option(..., "--out", help="Folder for SIMULATED_cluster_weights.csv, SIMULATED_mean_degree.csv "
                                                "and their JSON metadata."),
    n_particles: int = typer.Option(300, "--n-particles", help="Rings per trial."),
    trials: int = typer.Option(6, "--trials", help="Trials per (theta, t)."),
    seed: int = typer.Option(20260101, "--seed", help="Root SeedSequence entropy (the shipped example uses 20260101)."),
    force: bool = typer.Option(False, "--force", help="Replace a simulated table made with other parameters, or "
                                                      "write into a folder that holds other files."),
    json_out: bool = typer.Option(False, "--json", help="Print the metadata as JSON."),
):
    """Write a SIMULATED cluster-weight table from ring-model samples (the shipped example; not measured data)."""
    if n_particles < 1 or trials < 1:
        raise ValueError("--n-particles and --trials must be >= 1")
    require_memory(float(n_particles) * trials * SIMULATED_BYTES, f"{trials} trials of {n_particles} rings",
                   "lower --n-particles or --trials")
    params = {"command": "experiment simulate-weights", "n_particles": n_particles, "trials": trials, "seed": seed}
    check_output_folder(out, SIMULATED_KIND, params=params, force=force,
                        own=lambda p: p.name.startswith("SIMULATED_"))  # a folder written before manifests
    sim = simulate_cluster_weights(n_particles=n_particles, trials=trials, rng=seed)
    paths = write_simulated(out, sim)
    write_manifest(out, params, entropy=seed, kind=SIMULATED_KIND, files=[p.name for p in paths])
    if json_out:
        echo_json({**sim.meta, "files": [str(p) for p in paths]})
    else:
        typer.echo("SIMULATED (ring model, not measured) data written to " + ", ".join(map(str, paths)))
