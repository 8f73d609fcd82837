"""`tanglenet sample` and `tanglenet links`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
import typer

from .. import api
from ..carc import carc_name
from ..geometry import ARC_CRITERIA, PAPER_THICKNESS_RATIO
from ..io import check_output_file, write_table
from .app import app, echo_json

MODEL_HELP = ("ring: thin rings of diameter D linked by Hopf links (Eq. 5), v_ex = pi D^3/3; "
              "sphere: spheres of diameter D overlapping, v_ex = 4 pi D^3/3; "
              "disk: thin disks of diameter D intersecting, v_ex = pi^2 D^3/8; "
              "carc: open C-particles of opening --theta linked by --criterion, v_ex = (1 - alpha/pi)^2 pi D^3/3; "
              "er: Erdos-Renyi graph with N<k>/2 distinct edges")
THETA_HELP = "Opening angle theta in degrees, [0, 180) (C-particles: the gap between the end spheres' surfaces)."
CRITERION_HELP = ("Link criterion of open C-particles: hopf (full circles, Eq. 5), a (Hopf and each circle pierces "
                  "the other's disk on its material), b (a, with the gap narrowed by the thickness d).")


def _carc_model(model: str, theta, criterion: str) -> str:
    """The registered model name: carc + --theta -> carc-<criterion>-<theta>; --theta elsewhere is refused."""
    if model == "carc":
        if theta is None:
            raise ValueError("--model carc needs --theta DEG (opening angle in [0, 180) degrees)")
        if criterion not in ARC_CRITERIA:
            raise ValueError(f"--criterion must be one of {', '.join(ARC_CRITERIA)}, got {criterion!r}")
        return carc_name(theta, criterion)
    if theta is not None:
        raise ValueError(f"--theta applies to --model carc only, got --model {model!r}")
    return model


@app.command()
def sample(
    model: str = typer.Option("ring", help=MODEL_HELP),
    n: int = typer.Option(..., "--n", help="Number of objects (nodes) N."),
    eta: float = typer.Option(..., "--eta", help="Reduced density eta = n v_ex (n = N/V); for er the mean degree <k>."),
    periodic: bool = typer.Option(False, "--periodic/--walls", help="Periodic cube (minimum image) instead of the paper's non-periodic cube."),
    seed: Optional[int] = typer.Option(None, help="Root SeedSequence entropy; fresh entropy (reported) if omitted."),
    streams: str = typer.Option("single", help="Random streams of the configuration: 'single' (one generator, the "
                                "draws of every earlier seeded result), 'blocks' (block-spawned streams drawn in "
                                "parallel: the same network for any thread count, faster at large N) or 'cells' (the "
                                "same, drawn in cell order: fastest at large N, nodes numbered by cell). Reported."),
    observables: Optional[str] = typer.Option(None, help="Comma list of extra network observables, or 'all'."),
    spectrum_method: str = typer.Option("auto", help="Spectrum: 'exact' (dense, refused if it would not fit in memory), 'kpm' (kernel polynomial method; small clusters and the 0/-1 motif peaks exact) or 'auto' (exact up to a largest cluster of 4096 nodes)."),
    ecc_budget: Optional[float] = typer.Option(60.0, help="Seconds for the exact (bounding) eccentricity search before the rest is sampled; -1: no limit below 1e5 nodes, sampling above."),
    ecc_sources: int = typer.Option(1000, help="Sampled sources for the eccentricity estimate when the exact search does not finish."),
    show_progress: bool = typer.Option(True, "--progress/--no-progress", help="Progress bars (stderr) on the long parts."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
    theta: Optional[float] = typer.Option(None, help=THETA_HELP + " With --model carc only."),
    criterion: str = typer.Option("a", help=CRITERION_HELP + " With --model carc only."),
):
    """Sample one network of a continuum-percolation model (or ER graph) and print S1, S2, chi, <k>."""
    name = _carc_model(model, theta, criterion)
    net = api.sample(name, n=n, eta=eta, periodic=periodic, seed=seed, streams=streams)
    c, prov = net.clusters().summary, net.provenance
    out = {"model": name, "n": n, "eta": eta, "periodic": periodic, "seed": prov["seed"], "streams": prov["streams"],
           "mean_degree": c.mean_degree, "S1": c.S1, "S2": c.S2, "chi": c.chi, "num_links": c.num_links,
           "num_clusters": c.num_clusters, "seconds": prov["seconds"]}
    if observables:
        # the estimators' random draws: their own stream, spawned from the sample's entropy (observables_seed)
        out.update(net.observables(observables, spectrum_method=spectrum_method, ecc_budget=ecc_budget,
                                   ecc_sources=ecc_sources, progress=show_progress))
    if json_out:
        echo_json(out)
    else:
        for k, v in out.items():
            typer.echo(f"{k:>14}: {v}")


@app.command()
def links(
    config: Path = typer.Argument(..., help="Configuration table (CSV or Parquet) with columns x, y, z, nx, ny, nz and optional r (ring radius per row)."),
    out: Path = typer.Option(..., "--out", help="Edge table to write (CSV, or Parquet by suffix): columns i, j, 0-based rows, i < j, sorted."),
    radius: Optional[float] = typer.Option(None, help="Common ring radius R = D/2 (overrides column r); default: column r, else 0.5."),
    box: Optional[float] = typer.Option(None, help="Cube edge L of the box [0, L)^3; default: the bounding region of the data (non-periodic)."),
    periodic: bool = typer.Option(False, "--periodic/--walls", help="Periodic box (needs --box)."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary."),
    force: bool = typer.Option(False, "--force", help="Replace an existing --out file (never an input)."),
    criterion: str = typer.Option("hopf", help=CRITERION_HELP + " a and b need the opening-direction columns "
                                  "ux, uy, uz (projected onto each ring plane and renormalised) and --theta or a "
                                  "theta column."),
    theta: Optional[float] = typer.Option(None, help=THETA_HELP + " Overrides a per-row theta column."),
    thickness: float = typer.Option(PAPER_THICKNESS_RATIO, help="d/D, thickness over centreline diameter "
                                    "(criterion b); default 1/8.8, the paper's DEM particles."),
):
    """Hopf links (or arc-aware links, --criterion a|b) between real ring-like particles (e.g. C-particles)."""
    check_output_file(out, inputs=[config], force=force)
    net = api.links(config, radius=radius, box=box, periodic=periodic, criterion=criterion, theta=theta,
                    thickness=thickness)
    write_table(out, pd.DataFrame({"i": net.edges[:, 0].astype(np.int64), "j": net.edges[:, 1].astype(np.int64)}))
    if criterion == "hopf":
        summary = {"n": net.n, "num_links": net.num_links, "out": str(out)}
        line = f"{net.num_links} links among {net.n} rings written to {out}"
    else:
        summary = {"n": net.n, "num_links": net.num_links, "criterion": criterion, "out": str(out)}
        line = f"{net.num_links} arc links (criterion {criterion}) among {net.n} C-particles written to {out}"
    if json_out:
        echo_json(summary)
    else:
        typer.echo(line)
