"""Shared look of tanglenet's figures: the Okabe–Ito palette, axes creation, error bands, saving.

Figures are built on :class:`matplotlib.figure.Figure` objects directly (never ``pyplot``), so
they need no GUI backend and leave the global state alone; saving goes through the Agg canvas.
The palette is Okabe & Ito's eight colours, distinguishable with every common colour-vision
deficiency (Okabe & Ito 2008, https://jfly.uni-koeln.de/color/).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import atomic_path

__all__ = ["OKABE_ITO", "MARKERS", "MODEL_COLORS", "MODEL_STYLES", "model_color", "color", "new_axes", "new_figure",
           "band", "save_figure", "panel_letter", "LABELS"]

OKABE_ITO = {
    "black": "#000000", "orange": "#E69F00", "sky_blue": "#56B4E9", "bluish_green": "#009E73",
    "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "reddish_purple": "#CC79A7",
}
# order used for series (yellow last: weak on white; no black: black is the ring CP model; #882255 is
# Tol's wine, the one colour not from Okabe & Ito)
_CYCLE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#882255", "#F0E442"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "<"]

#: One colour per model in every figure, the paper's where it says (Fig. 3: "black curves: ring CP
#: model", ER red, lifted C-particles blue); the sphere and disk CP models take the remaining
#: Okabe-Ito colours.  A series of one model at several N or <k> uses :func:`color` instead.
MODEL_COLORS = {"ring": "#000000", "sphere": "#009E73", "disk": "#CC79A7", "er": "#D55E00", "dem": "#0072B2"}
#: Line style per model (Fig. 3e: ring solid, sphere dotted; ER dashed).
MODEL_STYLES = {"ring": "-", "sphere": ":", "disk": "-.", "er": "--", "dem": "-"}


def model_color(label: str, default: str | None = None) -> str:
    """The colour of the model a label names by its first word ("ring CP, N = 4000" -> ring, "ER" -> er)."""
    word = str(label).split()[0].strip(",;:").lower() if str(label).split() else ""
    if word in MODEL_COLORS:
        return MODEL_COLORS[word]
    return default if default is not None else "#7F7F7F"


def panel_letter(ax, letter: str) -> None:
    """The paper's panel letter in bold at the top left corner, outside the axes (3D axes: inside)."""
    if hasattr(ax, "zaxis"):
        ax.text2D(0.0, 1.0, letter, transform=ax.transAxes, fontweight="bold", fontsize=11, ha="left", va="top")
        return
    ax.text(-0.02, 1.02, letter, transform=ax.transAxes, fontweight="bold", fontsize=11, ha="right", va="bottom")

# axis labels with the paper's symbols
LABELS = {
    "mean_degree": r"$\langle k\rangle$",
    "density": r"$\eta$",
    "eta": r"$\eta$",
    "S1": r"$S_1$",
    "S2": r"$S_2$",
    "chi": r"$\chi$",
    "clustering": r"$C$",
    "eccentricity_mean": r"$\bar{e}$ (largest cluster)",
    "P_k": r"$P(k)$",
    "k": r"$k$",
    "n_s": r"$n_s$",
    "s": r"$s$",
    "lambda": r"$\lambda$",
    "P_lambda": r"$P(\lambda)$",
    "total_cluster_number": r"$\sum_s n_s$",
    "ratio": r"$S_2/S_1$",
}


def color(i: int) -> str:
    """The i-th series colour (Okabe–Ito, cycling)."""
    return _CYCLE[int(i) % len(_CYCLE)]


def new_figure(width: float = 4.0, height: float = 3.2, *, nrows: int = 1, ncols: int = 1, **kwargs):
    """A :class:`~matplotlib.figure.Figure` with a grid of axes; returns (fig, axes array or Axes)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=True, **kwargs)
    return fig, axes


def new_axes(ax=None, *, width: float = 4.0, height: float = 3.2):
    """``ax`` itself, or the single Axes of a new Figure when ``ax`` is None."""
    if ax is not None:
        return ax
    _, ax = new_figure(width, height)
    return ax


def band(ax, x, y, err=None, *, color: str, label: str | None = None, marker: str | None = "o",
         filled: bool = True, markersize: float = 3.5, line: bool = True, alpha: float = 0.25, zorder: int = 2):
    """Mean curve with markers and a shaded standard-error band (how the paper draws them)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    order = np.argsort(x)
    x, y = x[order], y[order]
    if err is not None:
        e = np.asarray(err, dtype=float)[order]
        ok = np.isfinite(e) & np.isfinite(y)
        if ok.any():
            ax.fill_between(x[ok], (y - e)[ok], (y + e)[ok], color=color, alpha=alpha, lw=0, zorder=zorder - 1)
    ax.plot(x, y, ls="-" if line else "none", lw=1.0, color=color, marker=marker, ms=markersize,
            mfc=color if filled else "white", mec=color, label=label, zorder=zorder)
    return ax


def save_figure(fig, path, *, formats=("png", "pdf"), dpi: int = 150) -> list[Path]:
    """Write ``fig`` as ``path`` with each suffix in ``formats``, atomically (:func:`tanglenet.io.atomic_path`)."""
    path = Path(path)
    written = []
    for fmt in formats:
        target = path.with_suffix("." + fmt)
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=fmt, dpi=dpi)
        written.append(target)
    return written
