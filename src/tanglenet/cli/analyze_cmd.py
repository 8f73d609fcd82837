"""`tanglenet analyze`: network observables of a user's edge list."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .. import api
from .app import app, echo_json


@app.command()
def analyze(
    edges: Path = typer.Argument(..., help="Edge table (CSV or Parquet) with integer columns i, j, 0-based - the format `tanglenet links` writes."),
    n: int = typer.Option(..., "--n", help="Number of nodes N (nodes 0..N-1; nodes without edges are isolated clusters)."),
    observables: str = typer.Option("all", help="Comma list of observables, or 'all' (S1, S2, chi, mean_degree, clustering, clustering_k2, eccentricity_mean, num_clusters, poisson_distance, P_k, n_s, spectrum); also spectrum_largest, motifs, tau, eccentricity_node."),
    duplicates: str = typer.Option("merge", help="Duplicate edges (repeated rows or reversed pairs): 'merge' (report the count and de-duplicate) or 'error'."),
    bin_width: float = typer.Option(0.2, help="Bin width of the eigenvalue histogram."),
    node: Optional[int] = typer.Option(None, help="Node whose eccentricity is reported (observable eccentricity_node)."),
    s_min: int = typer.Option(1, help="Smallest cluster size in the tau fit."),
    s_max: Optional[int] = typer.Option(None, help="Largest cluster size in the tau fit (default: the largest present, the largest cluster excluded)."),
    seed: Optional[int] = typer.Option(None, help="Entropy for the estimators' random draws (sampled eccentricity sources; KPM vectors with spawn key 1); fresh (reported) if omitted."),
    spectrum_method: str = typer.Option("auto", help="Spectrum: 'exact' (dense, refused if it would not fit in memory), 'kpm' (kernel polynomial method; small clusters and the 0/-1 motif peaks exact) or 'auto' (exact up to a largest cluster of 4096 nodes)."),
    ecc_budget: Optional[float] = typer.Option(60.0, help="Seconds for the exact (bounding) eccentricity search before the rest is sampled; -1: no limit below 1e5 nodes, sampling above."),
    ecc_sources: int = typer.Option(1000, help="Sampled sources for the eccentricity estimate when the exact search does not finish."),
    show_progress: bool = typer.Option(True, "--progress/--no-progress", help="Progress bars (stderr) on the long parts."),
    details: bool = typer.Option(False, "--details", help="Add ancillary keys (expected Poisson distance, eccentricity method and BFS count, total cluster number)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
):
    """Network observables (S1, S2, chi, P(k), n_s, clustering, eccentricity, spectrum) of an edge list."""
    out = api.analyze(edges, n, observables, duplicates=duplicates, seed=seed, spectrum_method=spectrum_method,
                      ecc_budget=ecc_budget, ecc_sources=ecc_sources, bin_width=bin_width, node=node, s_min=s_min,
                      s_max=s_max, details=details, progress=show_progress)
    if json_out:
        echo_json(out)
    else:
        for k, v in out.items():
            typer.echo(f"{k:>20}: {v}")
