"""`tanglenet sweep`, `summarize`, `nz`, `threshold` and `excluded-volume`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .. import api
from ..ensembles import MODELS, NZSpec, parse_range, run_nz
from ..fss import excluded_volume_mc
from ..io import read_manifest, write_table
from ..random import resolve_entropy
from .app import app, check_workers, echo_json, parse_int_list

#: Monte Carlo pairs of `excluded-volume` (drawn in blocks; beyond this the run takes hours).
MAX_MC_SAMPLES = 10**10

MODEL_HELP = "ring, sphere, disk (continuum models) or er (Erdos-Renyi; eta is then <k>)"


def _models(text: str) -> tuple[str, ...]:
    out = tuple(m.strip() for m in text.split(",") if m.strip())
    for m in out:
        if m not in MODELS:
            raise ValueError(f"unknown model {m!r}; choose one of {', '.join(MODELS)}")
    if not out:
        raise ValueError("--model: empty list")
    return out


@app.command()
def sweep(
    model: str = typer.Option("ring", help=f"Model, or a comma list of models: {MODEL_HELP}."),
    n: str = typer.Option(..., "--n", help="Comma list of N, e.g. 500,1400,4000."),
    eta: str = typer.Option(..., "--eta", help="Densities eta = n v_ex: start:stop:step (stop included) or a comma list."),
    trials: int = typer.Option(100, help="Trials per grid point (may be raised on a rerun: old trials are kept)."),
    out: Path = typer.Option(..., "--out", help="Result folder (created; an existing one of the same sweep is resumed)."),
    periodic: bool = typer.Option(False, "--periodic/--walls", help="Periodic cube instead of the paper's non-periodic cube."),
    both: bool = typer.Option(False, "--both-boundaries", help="Sweep both boundaries (walls and periodic)."),
    workers: Optional[int] = typer.Option(None, help="Local worker processes (default: all cores; 1: in this process)."),
    dask_scheduler: Optional[str] = typer.Option(None, "--dask-scheduler", help="Run on a Dask cluster at tcp://host:port."),
    seed: Optional[int] = typer.Option(None, help="Root SeedSequence entropy (default: fresh, recorded; the folder's on a rerun)."),
    observables: Optional[str] = typer.Option(None, help="Extra observables of compute_observables (comma list or 'all')."),
    progress: bool = typer.Option(True, "--progress/--quiet", help="Progress bar on stderr."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary of the run."),
):
    """Sweep a grid of (model, N, eta, boundary) with T trials per point into a resumable result folder."""
    models = _models(model)
    ns = parse_int_list(n, "--n")
    dens = parse_range(eta, "--eta")
    check_workers(workers)
    table = api.sweep(models, n=ns, eta=dens, trials=trials, out=out, periodic=periodic, both_boundaries=both,
                      workers=workers, dask_scheduler=dask_scheduler, seed=seed, observables=observables,
                      progress=progress)
    info = {"out": str(out), "trials": int(len(table)), "grid_points": int(table["point"].nunique()) if len(table) else 0,
            "entropy": read_manifest(out)["entropy"]}
    if json_out:
        echo_json(info)
    else:
        typer.echo(f"{info['trials']} trials at {info['grid_points']} grid points in {out} (seed {info['entropy']})")


@app.command()
def summarize(
    folder: Path = typer.Argument(..., help="A result folder of `tanglenet sweep` or `tanglenet nz`."),
    json_out: bool = typer.Option(False, "--json", help="Print the table as JSON records."),
):
    """Means and standard errors per grid point (written to FOLDER/summary.csv)."""
    man = read_manifest(folder)
    table = api.summarize(folder)
    write_table(Path(folder) / "summary.csv", table)
    if json_out:
        echo_json({"folder": str(folder), "kind": man.get("kind"), "rows": table.to_dict(orient="records")})
    else:
        typer.echo(table.to_string(index=False, max_rows=60))


@app.command()
def nz(
    model: str = typer.Option("ring", help="ring, sphere or disk."),
    n: str = typer.Option(..., "--n", help="Comma list of sizes N (objects added per sweep), e.g. 1000000,4000000."),
    samples: str = typer.Option("20", help="Sweeps per size: one number or one per size."),
    out: Path = typer.Option(..., "--out", help="Result folder (all sizes in one; resumed on a rerun)."),
    periodic: bool = typer.Option(False, "--periodic/--walls", help="Periodic box (wrapping is detected); with walls, clusters touching opposite walls (spanning) are."),
    max_eta: Optional[float] = typer.Option(None, "--max-eta", help="Density reached by all N objects (default per model: ring 3.0, sphere 3.8, disk 3.2)."),
    eta: Optional[str] = typer.Option(None, "--eta", help="Density grid of the stored curves, start:stop:step (default 0.4 max..max step 0.002)."),
    seed: Optional[int] = typer.Option(None, help="Root SeedSequence entropy (default: fresh, recorded)."),
    progress: bool = typer.Option(True, "--progress/--quiet", help="Progress bar on stderr."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary."),
):
    """Single-pass (Newman-Ziff) sweeps: all densities of N objects in one pass, several sizes in one folder."""
    ns = parse_int_list(n, "--n")
    ks = parse_int_list(samples, "--samples")
    if len(ks) not in (1, len(ns)):
        raise ValueError(f"--samples: give one number or one per size ({len(ns)}), got {len(ks)}")
    dens = tuple(parse_range(eta, "--eta")) if eta else ()
    spec = NZSpec(model=model, ns=tuple(ns), samples=ks[0] if len(ks) == 1 else tuple(ks), periodic=periodic,
                  max_density=max_eta, densities=dens)
    data = run_nz(spec, out, seed=seed, progress=progress)
    s = data["samples"]
    info = {"out": str(out), "sweeps": int(len(s)), "sizes": [int(x) for x in spec.ns],
            "entropy": data["manifest"]["entropy"], "seconds_per_sweep": {
                int(k): float(v) for k, v in s.groupby("n")["seconds"].median().items()}}
    if json_out:
        echo_json(info)
    else:
        typer.echo(f"{info['sweeps']} sweeps of sizes {info['sizes']} in {out} (seed {info['entropy']})")


@app.command()
def threshold(
    folder: Path = typer.Argument(..., help="A result folder of `tanglenet sweep` (>= 2 N) or `tanglenet nz`."),
    n_boot: int = typer.Option(400, "--bootstrap", help="Bootstrap resamplings for the uncertainties."),
    seed: int = typer.Option(0, help="Seed of the bootstrap."),
    collapse_fit: bool = typer.Option(True, "--collapse-fit/--no-collapse-fit", help="Also fit data collapses (sweeps)."),
    window: Optional[str] = typer.Option(None, help="lo:hi densities of the S2/S1 crossing fits (default: the "
                                                    "model's threshold +- 0.2; periodic nz folders: their mean "
                                                    "wrapping density +- 0.2)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
):
    """Percolation thresholds, with the estimators and error bars of the `reproduce` report.

    Per (model, boundary): the headline eta_c (eta = n v_ex) and, for every method, eta_c +- its
    bootstrap error.  S2/S1 crossings are cubic fits over the density window, combined over
    consecutive N by a Birge-scaled inverse-variance mean ("mean of pairs"; "two largest N" is the
    last pair alone); periodic single-pass folders head with the extrapolated mean wrapping density.
    """
    rep = api.threshold(folder, bootstrap=n_boot, seed=seed, collapse_fit=collapse_fit, window=window or None)
    if json_out:
        echo_json(rep)
        return

    def line(name, eta_c, err, extra=""):
        typer.echo(f"  {name:>40}: eta_c = {_fmt(eta_c)} +- {_fmt(err)}{extra}")

    for g in rep["groups"]:
        win = "all densities" if g["window"] is None else f"{g['window'][0]:g}:{g['window'][1]:g}"
        typer.echo(f"{g['model']} ({'periodic' if g['periodic'] else 'walls'}); crossing window {win} "
                   f"({g['window_source']})")
        h = g["headline"]
        line("headline", h["eta_c"], h["eta_c_err"], f"  [{h['method']}]")
        for name, m in g["methods"].items():
            if "mean_of_pairs" in m:
                mp = m["mean_of_pairs"]
                line(f"{name} (mean of pairs)", mp.get("eta_c"), mp.get("eta_c_err"),
                     f"  [{mp.get('pairs_used', 0)} pairs, Birge {_fmt(mp.get('birge'), 2)}]")
                line(f"{name} (two largest N)", m.get("eta_c"), m.get("eta_c_err"))
            elif "eta_c" in m:
                line(name, m["eta_c"], m.get("eta_c_err"))
            elif "error" in m:
                typer.echo(f"  {name:>40}: not determined ({m['error']})")


def _fmt(x, digits: int = 5) -> str:
    """A number for the threshold table: NaN and missing values as 'nan'."""
    try:
        return f"{float(x):.{digits}f}"
    except (TypeError, ValueError):
        return "nan"


@app.command("excluded-volume")
def excluded_volume_cmd(
    model: str = typer.Option("ring", help="ring, sphere or disk."),
    samples: int = typer.Option(1_000_000, help="Monte Carlo pairs."),
    seed: Optional[int] = typer.Option(None, help="Root SeedSequence entropy (default: fresh, reported)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
):
    """Monte Carlo excluded volume of a model with its standard error (units of D^3)."""
    if not 1 <= samples <= MAX_MC_SAMPLES:
        raise ValueError(f"--samples must be between 1 and {MAX_MC_SAMPLES}, got {samples}")
    entropy = resolve_entropy(seed)
    r = excluded_volume_mc(model, samples=samples, rng=entropy)
    r["seed"] = entropy
    if json_out:
        echo_json(r)
    else:
        typer.echo(f"v_ex({model}) = {r['excluded_volume']:.5f} +- {r['error']:.5f} D^3 (exact {r['exact']:.5f})")
