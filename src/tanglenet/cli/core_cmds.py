"""`tanglenet sample` and `tanglenet links`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
import typer

from ..geometry import Box, validate_configuration
from ..io import read_configuration, write_table
from ..models import sample as sample_model
from ..neighbors import find_links, sort_edges
from ..observables import compute_observables
from ..random import resolve_entropy
from .app import app, echo_json

MODEL_HELP = ("ring: thin rings of diameter D linked by Hopf links (Eq. 5), v_ex = pi D^3/3; "
              "sphere: spheres of diameter D overlapping, v_ex = 4 pi D^3/3; "
              "disk: thin disks of diameter D intersecting, v_ex = pi^2 D^3/8; "
              "er: Erdos-Renyi graph with N<k>/2 distinct edges")


@app.command()
def sample(
    model: str = typer.Option("ring", help=MODEL_HELP),
    n: int = typer.Option(..., "--n", help="Number of objects (nodes) N."),
    eta: float = typer.Option(..., "--eta", help="Reduced density eta = n v_ex (n = N/V); for er the mean degree <k>."),
    periodic: bool = typer.Option(False, "--periodic/--walls", help="Periodic cube (minimum image) instead of the paper's non-periodic cube."),
    seed: Optional[int] = typer.Option(None, help="Root SeedSequence entropy; fresh entropy (reported) if omitted."),
    observables: Optional[str] = typer.Option(None, help="Comma list of extra network observables, or 'all'."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
):
    """Sample one network of a continuum-percolation model (or ER graph) and print S1, S2, chi, <k>."""
    entropy = resolve_entropy(seed)
    s = sample_model(model, n, eta, periodic=periodic, rng=entropy)
    out = {"model": model, "n": n, "eta": eta, "periodic": periodic, "seed": entropy,
           "mean_degree": s.summary.mean_degree, "S1": s.summary.S1, "S2": s.summary.S2,
           "chi": s.summary.chi, "num_links": s.summary.num_links, "num_clusters": s.summary.num_clusters,
           "seconds": s.seconds}
    if observables:
        out.update(compute_observables(n, s.edges, observables=observables))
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
):
    """Hopf links between real ring-like particles (e.g. C-particle centreline circles)."""
    pos, nrm, rad = read_configuration(config)
    if radius is not None:
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"--radius must be > 0, got {radius}")
        rad = None
    pos, nrm, rad = validate_configuration(pos, nrm, rad)
    if periodic and box is None:
        raise ValueError("--periodic needs --box L")
    if box is not None:
        geom = Box.cube(box, periodic=periodic)
    else:
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        geom = Box(tuple(np.maximum(hi - lo, 1e-9) * (1 + 1e-12) + 1e-12), periodic=False, origin=tuple(lo))
    if rad is not None and np.ptp(rad) > 0:
        edges = find_links(pos, nrm, box=geom, kind="ring_radii", radii=rad)
    else:
        r = radius if radius is not None else (float(rad[0]) if rad is not None else 0.5)
        edges = find_links(pos, nrm, box=geom, kind="ring", radius=r)
    edges = sort_edges(edges)
    write_table(out, pd.DataFrame({"i": edges[:, 0].astype(np.int64), "j": edges[:, 1].astype(np.int64)}))
    if json_out:
        echo_json({"n": len(pos), "num_links": len(edges), "out": str(out)})
    else:
        typer.echo(f"{len(edges)} links among {len(pos)} rings written to {out}")
