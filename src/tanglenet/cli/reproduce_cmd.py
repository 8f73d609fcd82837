"""`tanglenet reproduce`: the paper's Monte Carlo study end to end, its figures and a report."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from ..study.reproduce import run_reproduce
from .app import app, check_workers, echo_json


@app.command()
def reproduce(
    quick: bool = typer.Option(False, "--quick", help="Reduced trials and sizes: about 5-10 min on 2 cores (the default)."),
    full: bool = typer.Option(False, "--full", help="The paper's sizes and trial counts (hours; see docs/reproduce.md)."),
    tiny: bool = typer.Option(False, "--tiny", hidden=True, help="Smoke-test sizes (seconds; numbers meaningless)."),
    out: Path = typer.Option(Path("out/reproduce"), "--out", help="Output folder (a rerun resumes it)."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Local worker processes (default: all cores)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Root SeedSequence entropy; fresh (and recorded) if omitted."),
    redo: str = typer.Option("", "--redo", help="Comma list of finished stages to recompute (e.g. figures,report)."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary at the end."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show the stage and trial progress."),
):
    """Run the ring/sphere/ER Monte Carlo study, write every figure (PNG, PDF) and report.md / report.html."""
    if sum([quick, full, tiny]) > 1:
        raise ValueError("choose one of --quick, --full (and the hidden --tiny)")
    check_workers(workers)
    scale = "full" if full else ("tiny" if tiny else "quick")
    t0 = time.monotonic()
    res = run_reproduce(out, scale=scale, workers=workers, seed=seed, progress=progress,
                        redo=tuple(x.strip() for x in redo.split(",") if x.strip()))
    summary = {"out": str(out), "scale": scale, "seconds": time.monotonic() - t0,
               "report": str(out / "report.md"), "html": str(out / "report.html"),
               "figures": res.get("figures", {}).get("figures", {})}
    failed = [k for k, v in res.items() if isinstance(v, dict) and v.get("failed")]
    summary["failed_stages"] = {k: res[k]["error"] for k in failed}
    summary["sizes"] = {name: _size(out / name) for name in ("report.md", "report.html")}
    index = res.get("report", {}).get("figure_files", [])
    summary["figure_files"] = index
    if json_out:
        echo_json(summary)
    else:
        md, htm = summary["sizes"]["report.md"], summary["sizes"]["report.html"]
        typer.echo(f"report: {summary['report']} ({_human(md)}) and {summary['html']} ({_human(htm)}), "
                   f"{len(index)} figure files listed in its figure index; {summary['seconds']:.0f} s "
                   f"({summary['seconds'] / 60:.1f} min)")
        for k in failed:
            typer.echo(f"tanglenet: stage {k} failed: {res[k]['error']}", err=True)
    if failed:
        raise typer.Exit(1)


def _size(path: Path) -> int | None:
    """The size of ``path`` in bytes, None when it does not exist."""
    return path.stat().st_size if path.exists() else None


def _human(n: int | None) -> str:
    """``n`` bytes as "12.3 kB" / "4.5 MB" (decimal units), or "missing"."""
    if n is None:
        return "missing"
    for unit, k in (("MB", 1e6), ("kB", 1e3)):
        if n >= k:
            return f"{n / k:.1f} {unit}"
    return f"{n} B"
