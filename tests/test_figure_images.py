"""Image comparison of the main figure kinds (pytest-mpl): a broken figure fails the default run.

Each test draws one multi-panel figure from small fixed synthetic inputs (closed-form curves, no
random draws) with the same renderers ``tanglenet reproduce`` uses, and pytest-mpl compares the
PNG with the baseline in ``tests/baseline`` (RMS tolerance 3 on 0-255 grey levels; the
comparison runs by default, ``--mpl`` is in pyproject's addopts).  After an intended change of a
figure, regenerate the baselines with
``pytest tests/test_figure_images.py --mpl-generate-path=tests/baseline`` and look at them.
"""

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("pytest_mpl")

from tanglenet.plotting import networks, percolation, spectra  # noqa: E402
from tanglenet.plotting.style import MODEL_COLORS, new_figure, panel_letter  # noqa: E402

COMPARE = pytest.mark.mpl_image_compare(baseline_dir="baseline", tolerance=3, savefig_kwargs={"dpi": 60})


def _ring_table(ns=(500, 4000)):
    """A curve table with the shape of the ring CP sweeps: logistic S1, a chi peak, C, clusters."""
    rows = []
    for n in ns:
        w = 0.9 * (n / 500) ** (-1 / 2.64)
        for eta in np.round(np.arange(0.4, 6.01, 0.4), 3):
            k = 0.95 * eta
            s1 = 1 / (1 + np.exp(-(eta - 2.11) / w)) * (1 - np.exp(-eta / 2))
            chi = 30 * (n / 500) ** 0.68 * np.exp(-((eta - 2.11) / (1.5 * w)) ** 2) + 1
            rows.append({"n": n, "eta": eta, "mean_degree": k, "S1": s1, "S1_sem": 0.02, "S2": 0.3 * s1 * (1 - s1),
                         "S2_sem": 0.01, "chi": chi, "chi_sem": 0.1 * chi, "clustering": 0.3 * k / (k + 3),
                         "clustering_sem": 0.01, "num_clusters": n * np.exp(-0.7 * k), "num_clusters_sem": 2.0})
    return pd.DataFrame(rows)


def _n_s(n=4000, tau=2.19, giant=None):
    s = np.arange(1, 400)
    ns = 0.3 * s ** (-tau) * np.exp(-s / 150)
    out = {"s": s, "n_s": ns, "n_s_err": 0.1 * ns}
    if giant:
        s = np.append(s, giant)
        out = {"s": s, "n_s": np.append(ns, 1 / n), "n_s_err": np.append(0.1 * ns, 0.2 / n), "giant": giant}
    return out


def _spectrum(width, peak=0.0):
    bins = np.arange(-6, 8.01, 0.2)
    mid = 0.5 * (bins[:-1] + bins[1:])
    d = np.exp(-((mid - peak) / width) ** 2) + 0.02
    d[np.argmin(np.abs(mid))] += 1.0  # the lambda = 0 peak of symmetric motifs
    d /= d.sum() * 0.2
    return {"bins": bins, "density": d, "error": 0.05 * d}


@COMPARE
def test_cp_comparison_figure():
    """Fig. 3 panels: the ring model black in every panel, sphere and ER in their own colours."""
    fig, axes = new_figure(10, 6, nrows=2, ncols=3)
    ax = axes.ravel()
    ring = _ring_table(ns=(4000,))
    black = [MODEL_COLORS["ring"]]
    percolation.order_parameter(ring, ax[0], k_half=2.3, by=None, colors=black)
    percolation.susceptibility(ring, ax[1], by=None, colors=black)
    sphere = ring.assign(clustering=ring["clustering"] * 1.8)
    er = ring.assign(clustering=ring["mean_degree"] / 4000)
    percolation.clustering({"ring CP": ring, "sphere CP": sphere, "ER": er}, ax[2])
    spectra.spectra_comparison({"ring CP": _spectrum(1.5), "sphere CP": _spectrum(1.0, -1), "ER": _spectrum(2.2)}, ax[3])
    percolation.cluster_size_distribution({"ring CP": dict(_n_s(), giant=400.0)}, ax[4], colors=black)
    percolation.total_cluster_number(ring, ax[5], label="ring CP")
    for a, t in zip(ax, "abefgi"):
        panel_letter(a, t)
    return fig


@COMPARE
def test_cluster_size_figure_isolates_the_giant_cluster():
    """Extended Data Fig. 6: no line from the finite clusters to the giant-cluster point; red line at it."""
    fig, axes = new_figure(8, 3.2, ncols=2)
    percolation.cluster_size_distribution({"<k> = 2.1": _n_s()}, axes[0], colors=["#000000"])
    d = _n_s(giant=3000.0)
    percolation.cluster_size_distribution({"<k> = 3.0": d}, axes[1], tau=None, colors=["#000000"],
                                          giant={"<k> = 3.0": 3000.0})
    panel_letter(axes[0], "b")
    panel_letter(axes[1], "c")
    return fig


@COMPARE
def test_finite_size_figure():
    """Extended Data Fig. 7a,d and Fig. 4c: curves per N, both branches of chi, a collapse."""
    fig, axes = new_figure(10, 3.2, ncols=3)
    t = _ring_table()
    percolation.finite_size_curves(t, "S1", axes[0], eta_c=2.11)
    percolation.susceptibility_distance(t, axes[1], eta_c_eff=2.15)
    percolation.collapse(t, axes[2], eta_c=2.11, observable="S1")
    percolation.collapse(t, axes[2], eta_c=2.11, observable="S2")
    for a, letter in zip(axes, ("a", "d", "c")):
        panel_letter(a, letter)
    return fig


@COMPARE
def test_network_and_spectrum_figure():
    """Fig. 2a (components packed, not one blob) and an Extended Data Fig. 9 panel with bands."""
    fig, axes = new_figure(8, 3.6, ncols=2)
    edges = [(i, i + 1) for i in range(0, 30)] + [(i, (i * 7) % 30) for i in range(30)]
    edges += [(40 + 3 * j, 41 + 3 * j) for j in range(8)] + [(41 + 3 * j, 42 + 3 * j) for j in range(8)]
    edges = [(a, b) for a, b in edges if a != b]
    networks.network_drawing((80, np.array(edges)), axes[0], seed=1, iterations=50)
    spectra.spectrum_pair({"all": _spectrum(1.2), "largest": _spectrum(1.6)}, axes[1], title="ring CP")
    panel_letter(axes[0], "a")
    panel_letter(axes[1], "d")
    return fig


@COMPARE
def test_carc_threshold_figure():
    """The report's C-arc figure (issue 19): eta_c(theta) of criteria a, b with error bars beside the
    ring line and band; k_1/2(theta) with its linear fit, the ring line, DEM bounds as arrows and one
    bracketed DEM k_1/2 with its bar."""
    from tanglenet.plotting.carc import carc_threshold_panels

    theta = np.array([0.0, 20, 46, 72, 98, 112, 151])
    thr = {c: pd.DataFrame({"theta": theta, "eta_c_mean": 2.15 - s * theta / 150, "eta_c_mean_err": 0.04})
           for c, s in (("a", 0.33), ("b", 0.25))}
    kh = pd.DataFrame({"theta": theta, "k_half_hopf": 2.24 + 0.0001 * theta ** 2 + 0.01 * theta,
                       "k_half_within": 2.24 + 0.012 * theta})
    dem = pd.DataFrame({"theta": [20.0, 46.0, 72.0, 112.0], "k_half": [2.15, 2.75, 3.3, 3.02],
                        "k_lower": [2.15, 2.70, np.nan, 3.02], "k_upper": [np.nan, 3.02, 3.3, np.nan],
                        "kind": ["lower", "interpolated", "upper", "lower"]})
    return carc_threshold_panels(thr, kh, ring_eta_c=(2.1072, 0.001, "ring (Hopf) CP model"), dem_bounds=dem,
                                 dem_note="DEM: synthetic bounds and one bracketed value for the image test.")
