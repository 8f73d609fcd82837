r"""Adjacency-spectrum figures: :math:`P(\lambda)` of several networks at the same :math:`\langle k\rangle`
(paper Fig. 3f) and the all-clusters / largest-cluster pairs of Extended Data Fig. 9.

A spectrum is a dict (or :class:`tanglenet.observables.SpectralDensity`) with ``bins`` (edges,
one more than the values) and ``density`` (unit area).  Every function is
``f(result, ax=None, **options) -> Axes``.
"""

from __future__ import annotations

import numpy as np

from .style import LABELS, MODEL_COLORS, MODEL_STYLES, model_color, new_axes

__all__ = ["spectrum", "spectra_comparison", "spectrum_pair"]


def _get(sd, key):
    return np.asarray(sd[key] if isinstance(sd, dict) else getattr(sd, key), dtype=float)


def spectrum(result, ax=None, *, filled: bool = True, color: str = "#56B4E9", label: str | None = None,
             log: bool = False, alpha: float = 0.6):
    r""":math:`P(\lambda)` as a filled area (``filled``) or a step outline."""
    ax = new_axes(ax)
    bins, dens = _get(result, "bins"), _get(result, "density")
    if filled:
        ax.stairs(dens, bins, fill=True, color=color, alpha=alpha, label=label)
    else:
        ax.stairs(dens, bins, fill=False, color=color, lw=1.1, label=label)
    ax.set_xlabel(LABELS["lambda"])
    ax.set_ylabel(LABELS["P_lambda"])
    if log:
        ax.set_yscale("log")
    return ax


def spectra_comparison(result: dict, ax=None, *, log: bool = True, xlim=None):
    r"""Fig. 3f: spectra at the same :math:`\langle k\rangle`; a label starting with "DEM" (the paper's lifted
    C-particles) is a blue area, every model an outline in its colour (ring CP black, ER red;
    :data:`~tanglenet.plotting.style.MODEL_COLORS`).  ``xlim``: default, every non-empty bin."""
    ax = new_axes(ax)
    for label, sd in result.items():
        word = str(label).split()[0].strip(",;:").lower()
        if word == "dem":
            spectrum(sd, ax, filled=True, color=MODEL_COLORS["dem"], alpha=0.45, label=label)
        else:
            ax = spectrum(sd, ax, filled=False, color=model_color(label, default="#CC79A7"), label=label)
            ax.patches[-1].set_linestyle(MODEL_STYLES.get(word, "-"))
    if log:
        ax.set_yscale("log")
    if xlim is None:
        lo, hi = np.inf, -np.inf
        for sd in result.values():
            bins, dens = _get(sd, "bins"), _get(sd, "density")
            nz = np.flatnonzero(dens > 0)
            if nz.size:
                lo, hi = min(lo, bins[nz[0]]), max(hi, bins[nz[-1] + 1])
        xlim = (lo - 0.2, hi + 0.2) if np.isfinite(lo) else None
    if xlim:
        ax.set_xlim(*xlim)
    ax.legend(frameon=False, fontsize="small")
    return ax


def spectrum_pair(result: dict, ax=None, *, log: bool = True, title: str | None = None, xlim=None):
    r"""Extended Data Fig. 9 panel: ``result["all"]`` (blue, all clusters) and ``result["largest"]`` (orange),
    the paper's colours.  A spectrum with an ``"error"`` entry (standard error per bin, over samples)
    gets a band."""
    ax = new_axes(ax)
    for key, c, filled, label in (("all", "#0072B2", True, "all clusters"), ("largest", "#E69F00", False, "largest cluster")):
        sd = result.get(key)
        if sd is None:
            continue
        spectrum(sd, ax, filled=filled, color=c, alpha=0.55, label=label)
        err = sd.get("error") if isinstance(sd, dict) else None
        if err is not None:
            bins, dens, err = _get(sd, "bins"), _get(sd, "density"), np.asarray(err, dtype=float)
            mid = 0.5 * (bins[:-1] + bins[1:])
            ok = dens > 0
            ax.fill_between(mid[ok], np.maximum(dens - err, dens * 0.05)[ok], (dens + err)[ok], color=c, alpha=0.3,
                            lw=0, step="mid")
    if log:
        ax.set_yscale("log")
    if xlim:
        ax.set_xlim(*xlim)
    if title:
        ax.set_title(title, fontsize="small")
    return ax
