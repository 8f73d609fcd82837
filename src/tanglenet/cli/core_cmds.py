"""`tanglenet sample` and `tanglenet links`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
import typer

from ..carc import carc_name
from ..geometry import ARC_CRITERIA, PAPER_THICKNESS_RATIO, Box, gap_cosines, gap_half_angle, validate_configuration
from ..io import check_output_file, read_configuration, read_table, write_table
from ..models import sample as sample_model
from ..neighbors import arc_orientations, find_arc_links, find_links, sort_edges
from ..observables import _parse_names, compute_observables
from ..random import resolve_entropy, seed_sequence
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
    entropy = resolve_entropy(seed)
    name = _carc_model(model, theta, criterion)
    s = sample_model(name, n, eta, periodic=periodic, rng=entropy)
    out = {"model": name, "n": n, "eta": eta, "periodic": periodic, "seed": entropy,
           "mean_degree": s.summary.mean_degree, "S1": s.summary.S1, "S2": s.summary.S2,
           "chi": s.summary.chi, "num_links": s.summary.num_links, "num_clusters": s.summary.num_clusters,
           "seconds": s.seconds}
    if observables:
        if spectrum_method not in ("auto", "exact", "kpm"):
            raise ValueError(f"--spectrum-method must be auto, exact or kpm, got {spectrum_method!r}")
        names = _parse_names(observables)
        # the estimators' random draws: their own stream, spawned from the sample's entropy
        out["observables_seed"] = {"entropy": entropy, "spawn_key": [2]}
        out.update(compute_observables(
            n, s.edges, observables=names, rng=seed_sequence(entropy, (2,)), num_sources=ecc_sources,
            spectrum_method=spectrum_method, max_cluster_size=None if spectrum_method == "exact" else 20_000,
            eccentricity_budget=None if ecc_budget is None or ecc_budget < 0 else ecc_budget,
            methods=True, progress=show_progress))
    if json_out:
        echo_json(out)
    else:
        for k, v in out.items():
            typer.echo(f"{k:>14}: {v}")


def _refuse_duplicate_rows(values: np.ndarray, path, what: str) -> None:
    """Two identical rows are one object counted twice: refused, naming the first pair."""
    df = pd.DataFrame(values)
    dup = df.duplicated(keep=False).to_numpy()
    if dup.any():
        rows = np.flatnonzero(dup)
        first = rows[0]
        twin = next(int(j) for j in rows[1:] if np.array_equal(values[j], values[first]))
        raise ValueError(f"{path}: rows {int(first)} and {twin} are the same {what} ({int(dup.sum())} duplicated rows "
                         "in all); remove the duplicates")


@app.command()
def links(
    config: Path = typer.Argument(..., help="Configuration table (CSV or Parquet) with columns x, y, z, nx, ny, nz and optional r (ring radius per row)."),
    out: Path = typer.Option(..., "--out", help="Edge table to write (CSV, or Parquet by suffix): columns i, j, 0-based rows, i < j, sorted."),
    radius: Optional[float] = typer.Option(None, help="Common ring radius R = D/2 (overrides column r); default: column r, else 0.5."),
    box: Optional[float] = typer.Option(None, help="Cube edge L of the box [0, L)^3; default: the bounding region of the data (non-periodic)."),
    periodic: bool = typer.Option(False, "--periodic/--walls", help="Periodic box (needs --box)."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary."),
    criterion: str = typer.Option("hopf", help=CRITERION_HELP + " a and b need the opening-direction columns "
                                  "ux, uy, uz (projected onto each ring plane and renormalised) and --theta or a "
                                  "theta column."),
    theta: Optional[float] = typer.Option(None, help=THETA_HELP + " Overrides a per-row theta column."),
    thickness: float = typer.Option(PAPER_THICKNESS_RATIO, help="d/D, thickness over centreline diameter "
                                    "(criterion b); default 1/8.8, the paper's DEM particles."),
):
    """Hopf links (or arc-aware links, --criterion a|b) between real ring-like particles (e.g. C-particles)."""
    check_output_file(out, inputs=[config])
    if criterion not in ARC_CRITERIA:
        raise ValueError(f"--criterion must be one of {', '.join(ARC_CRITERIA)}, got {criterion!r}")
    if criterion != "hopf":
        return _arc_links(config, out, radius, box, periodic, json_out, criterion, theta, thickness)
    pos, nrm, rad = read_configuration(config)
    _refuse_duplicate_rows(np.column_stack([pos, nrm] + ([rad] if rad is not None else [])), config, "ring")
    if radius is not None:
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"--radius must be > 0, got {radius}")
        rad = None
    pos, nrm, rad = validate_configuration(pos, nrm, rad)
    if periodic and box is None:
        raise ValueError("--periodic needs --box L")
    if box is not None:
        geom = Box.cube(box, periodic=periodic)
        if periodic and (pos.min() < 0 or pos.max() >= box):
            i = int(np.argmax((pos < 0).any(axis=1) | (pos >= box).any(axis=1)))
            raise ValueError(f"{config}: row {i} at {pos[i].tolist()} lies outside the periodic box [0, {box:g})^3; "
                             "wrap the positions into the box (or give the right --box)")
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


def _arc_links(config, out, radius, box, periodic, json_out, criterion, theta, thickness):
    """`links --criterion a|b`: the arc-aware links of open C-particles (common radius)."""
    pos, nrm, rad = read_configuration(config)
    df = read_table(config)
    missing = [c for c in ("ux", "uy", "uz") if c not in df.columns]
    if missing:
        raise ValueError(f"--criterion {criterion} needs the opening-direction columns ux, uy, uz; "
                         f"{config} lacks {', '.join(missing)}")
    if theta is None and "theta" not in df.columns:
        raise ValueError(f"--criterion {criterion} needs --theta DEG or a theta column in {config}")
    try:
        opening = df[["ux", "uy", "uz"]].to_numpy(dtype=np.float64)
        angles = np.full(len(df), float(theta)) if theta is not None else df["theta"].to_numpy(dtype=np.float64)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{config}: non-numeric opening columns ({exc})") from exc
    pos, nrm, rad = validate_configuration(pos, nrm, rad)
    if radius is None and rad is not None and np.ptp(rad) > 0:
        raise ValueError("the arc criteria need a common ring radius: give --radius (column r varies)")
    r = radius if radius is not None else (float(rad[0]) if rad is not None else 0.5)
    if not (np.isfinite(r) and r > 0):
        raise ValueError(f"--radius must be > 0, got {r}")
    cos_alpha = gap_cosines(gap_half_angle(angles, criterion, thickness_ratio=thickness))
    rows = arc_orientations(nrm, opening, cos_alpha)
    if periodic and box is None:
        raise ValueError("--periodic needs --box L")
    if box is not None:
        geom = Box.cube(box, periodic=periodic)
    else:
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        geom = Box(tuple(np.maximum(hi - lo, 1e-9) * (1 + 1e-12) + 1e-12), periodic=False, origin=tuple(lo))
    edges = sort_edges(find_arc_links(pos, rows, box=geom, radius=r))
    write_table(out, pd.DataFrame({"i": edges[:, 0].astype(np.int64), "j": edges[:, 1].astype(np.int64)}))
    if json_out:
        echo_json({"n": len(pos), "num_links": len(edges), "criterion": criterion, "out": str(out)})
    else:
        typer.echo(f"{len(edges)} arc links (criterion {criterion}) among {len(pos)} C-particles written to {out}")
