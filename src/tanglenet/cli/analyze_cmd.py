"""`tanglenet analyze`: network observables of a user's edge list."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Optional

import typer

from ..io import read_edges
from ..observables import _parse_names, build_graph, compute_observables
from ..random import resolve_entropy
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
    seed: Optional[int] = typer.Option(None, help="Entropy for the sampled eccentricity estimate (used only when the largest cluster exceeds 1e5 nodes); fresh (reported) if omitted."),
    details: bool = typer.Option(False, "--details", help="Add ancillary keys (expected Poisson distance, eccentricity method and BFS count, total cluster number)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
):
    """Network observables (S1, S2, chi, P(k), n_s, clustering, eccentricity, spectrum) of an edge list."""
    names = _parse_names(observables)
    e = read_edges(edges)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the count is reported in the output instead
        g = build_graph(n, e, duplicates=duplicates)
    entropy = resolve_entropy(seed)
    out = {"edges": str(edges), "n": g.n, "num_links": g.num_edges, "num_duplicate_edges": g.num_duplicates,
           "seed": entropy}
    out.update(compute_observables(g, observables=names, details=details, bin_width=bin_width, node=node,
                                   s_min=s_min, s_max=s_max, rng=entropy))
    for dup in ("num_nodes", "num_edges"):  # with --details: the same as n and num_links
        out.pop(dup, None)
    if json_out:
        echo_json(out)
    else:
        for k, v in out.items():
            typer.echo(f"{k:>20}: {v}")
