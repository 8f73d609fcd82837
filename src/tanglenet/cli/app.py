"""The Typer application object shared by all command modules."""

from __future__ import annotations

import os
import sys

import typer

from ..io import to_json

app = typer.Typer(
    name="tanglenet",
    help="Percolation of entangled granular networks: ring continuum percolation (Hopf-linked thin rings), "
         "sphere/disk models and ER graphs, network observables, finite-size scaling, DEM of C-particles "
         "and measured cluster weights (Kim, Wu & Han).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def echo_json(obj) -> None:
    """Print one JSON object to stdout (strict JSON: NaN and infinities are null)."""
    sys.stdout.write(to_json(obj, strict=True) + "\n")


def fail(message: str, code: int = 2):
    """Print a clear error and exit non-zero."""
    typer.echo(f"tanglenet: error: {message}", err=True)
    raise typer.Exit(code)


def _parse_list(text: str, what: str, convert, kind: str) -> list:
    """Split a comma list and convert each entry; errors name the bad entry."""
    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            out.append(convert(part))
        except ValueError:
            raise ValueError(f"{what}: {part!r} is not {kind}") from None
    if not out:
        raise ValueError(f"{what}: empty list")
    return out


def parse_float_list(text: str, what: str) -> list[float]:
    """'0,0.5,1' -> [0.0, 0.5, 1.0] with a clear error naming the bad entry."""
    return _parse_list(text, what, float, "a number")


def _positive_int(part: str) -> int:
    x = float(part)
    if not x.is_integer():
        raise ValueError(part)
    return int(x)


def parse_int_list(text: str, what: str) -> list[int]:
    """'500,1400,4000' -> [500, 1400, 4000] with a clear error naming the bad entry (values > 0)."""
    out = _parse_list(text, what, _positive_int, "an integer")
    for value in out:
        if value <= 0:
            raise ValueError(f"{what}: {value} must be > 0")
    return out


def check_workers(workers: int | None, what: str = "--workers") -> None:
    """Local worker processes: at least 1, at most the cores of this machine (more only share them
    and multiply the memory)."""
    if workers is None:
        return
    cores = os.cpu_count() or 1
    if workers < 1:
        raise ValueError(f"{what} must be >= 1, got {workers}")
    if workers > cores:
        raise ValueError(f"{what} {workers} is more than the {cores} cores of this machine; use at most {cores}")
