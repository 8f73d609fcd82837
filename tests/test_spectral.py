"""Kernel-polynomial spectra (tanglenet.spectral) against the exact ones; the memory guard."""

import numpy as np
import pytest

from tanglenet import observables as ob
from tanglenet import spectral as spc
from tanglenet.models import sample
from tanglenet.resources import InsufficientMemoryError, require_memory


def test_jackson_kernel_and_bin_integrals_of_exact_moments():
    g = spc.jackson_kernel(200)
    assert g[0] == pytest.approx(1.0) and np.all(np.diff(g) < 0) and 0 <= g[-1] < 1e-3
    # exact moments of known eigenvalues: the masses sum to the count and sit in the right bins
    lam = np.array([-0.7, -0.3, -0.3, 0.05, 0.52, 0.52, 0.52, 0.9])
    mu = np.cos(np.outer(np.arange(200), np.arccos(lam))).sum(axis=1)
    edges = np.linspace(-1, 1, 11)
    counts = spc.chebyshev_bin_counts(mu * g, edges)
    assert counts.sum() == pytest.approx(lam.size, abs=1e-9)
    assert np.allclose(counts, np.histogram(lam, bins=edges)[0], atol=0.05)


def test_bounds_contain_the_spectrum():
    s = sample("sphere", 600, 3.0, rng=5)
    ev = ob.adjacency_eigenvalues(600, s.edges)
    lo, hi = spc.spectral_bounds(ob.adjacency_matrix(600, s.edges), rng=1)
    assert hi >= ev[-1] - 1e-9 and hi <= ev[-1] * 1.001     # Collatz-Wielandt: an upper bound, tight
    assert lo >= ev[0] - 1e-9 and lo <= ev[0] + 0.3         # a Ritz value: inside, close


def test_twin_peaks_are_exact_weights():
    """Star K_{1,5} (4 open-twin zeros) and K_6 (5 closed-twin -1s), all through the KPM path."""
    edges = np.array([(0, i) for i in range(1, 6)] + [(6 + i, 6 + j) for i in range(6) for j in range(i + 1, 6)])
    k = spc.kpm_spectral_density(12, edges, small_max=0, rng=1)
    assert k.method == "kpm" and k.num_deflated == 9 and k.num_kpm_nodes == 12
    assert k.peak_weights == {"0": 4 / 12, "-1": 5 / 12}
    i0 = np.searchsorted(k.bins, 0.0) - 1
    i1 = np.searchsorted(k.bins, -1.0) - 1
    # the other eigenvalues (+-sqrt 5, 5) are > 1 away: their kernel tails put < 1e-3 in these bins
    assert k.density[i0] == pytest.approx(4 / 12 / 0.2, abs=1e-3)
    assert k.density[i1] == pytest.approx(5 / 12 / 0.2, abs=1e-3)
    assert np.sum(k.density * np.diff(k.bins)) == pytest.approx(1.0, abs=1e-9)


def test_small_clusters_are_exact():
    s = sample("ring", 3000, 1.5, rng=2)          # below the threshold: only small clusters
    g = ob.build_graph(3000, s.edges)
    k = spc.kpm_spectral_density(g, small_max=10**6, rng=1)
    ex = ob.spectral_density(ob.adjacency_eigenvalues(g), bins=k.bins)
    assert k.num_kpm_nodes == 0 and np.array_equal(k.density, ex.density) and not k.stderr.any()


def _compare(model, n, density, seed, rng):
    s = sample(model, n, density, rng=seed)
    g = ob.build_graph(n, s.edges)
    ev = ob.adjacency_eigenvalues(g)
    ex = ob.spectral_density(ev)
    k = spc.kpm_spectral_density(g, bins=ex.bins, rng=rng)
    return ev, ex, k


# Measured (seeds 1-3 of the KPM vectors; docs/observables.md): max per-bin error 0.003-0.007 in
# P(lambda), rms 0.001-0.002; counted peak weights 96-99 % (0) and 87-93 % (-1) of the exact.
@pytest.mark.parametrize("model, density, seed", [("ring", 2.11, 1), ("sphere", 3.0, 1),
                                                  pytest.param("ring", 4.0, 1, marks=pytest.mark.slow)])
def test_kpm_matches_the_exact_histogram_at_n4000(model, density, seed):
    ev, ex, k = _compare(model, 4000, density, seed, rng=7)
    err = k.density - ex.density
    assert np.max(np.abs(err)) < 0.015 and np.sqrt(np.mean(err**2)) < 0.004
    for lam in (0.0, -1.0):
        b = np.searchsorted(ex.bins, lam) - 1
        assert abs(err[b]) < 0.01
        exact_weight = np.mean(np.abs(ev - lam) < 1e-8)
        counted = k.peak_weights[str(int(lam))]
        share = 0.95 if lam == 0 else 0.8     # measured: 96-99 % of the 0 peak, 87-93 % of the -1 peak
        assert share * exact_weight <= counted <= exact_weight + 1e-12   # a lower bound, most of the peak
    # the statistical part: stderr is of the size of the spread between two seeds
    k2 = spc.kpm_spectral_density(ob.build_graph(4000, sample(model, 4000, density, rng=seed).edges),
                                  bins=ex.bins, rng=8)
    spread = np.sqrt(np.mean((k.density - k2.density) ** 2) / 2)
    assert 0.3 < spread / np.sqrt(np.mean(k.stderr**2)) < 3


def test_auto_dispatch_and_compute_observables_report_the_method():
    s = sample("ring", 2000, 4.0, rng=3)
    sd = ob.adjacency_spectrum(2000, s.edges)            # largest cluster < 4096: exact
    assert not hasattr(sd, "method")
    sd = ob.adjacency_spectrum(2000, s.edges, exact_max=500, rng=4)
    assert sd.method == "kpm" and sd.entropy == 4
    d = ob.compute_observables(2000, s.edges, observables="spectrum,S1", spectrum_exact_max=500, rng=4,
                               methods=True)
    assert d["methods"] == {"spectrum": "kpm", "S1": "exact"}
    assert d["spectrum"]["method"] == "kpm" and d["spectrum"]["entropy"] == 4 and d["spectrum"]["spawn_key"] == [1]
    assert len(d["spectrum"]["stderr"]) == len(d["spectrum"]["density"])
    again = ob.compute_observables(2000, s.edges, observables="spectrum", spectrum_exact_max=500, rng=4)
    assert again["spectrum"]["density"] == d["spectrum"]["density"]   # reproducible from the seed
    with pytest.raises(ValueError, match="method must be"):
        ob.adjacency_spectrum(2000, s.edges, method="lanczos")


def test_bad_options():
    with pytest.raises(ValueError, match="num_vectors"):
        spc.kpm_spectral_density(3, [(0, 1), (1, 2)], num_vectors=1)
    with pytest.raises(ValueError, match="part"):
        spc.kpm_spectral_density(3, [(0, 1), (1, 2)], part="giant")


def test_dense_spectrum_of_a_huge_cluster_is_refused_up_front(monkeypatch):
    """A 10^5-node path: 149 GiB for the dense matrix; refused before allocating, naming the way out."""
    import tanglenet.resources as res

    monkeypatch.setattr(res, "available_memory", lambda: 8 * 2**30)
    n = 100_000
    edges = np.column_stack([np.arange(n - 1), np.arange(1, n)])
    with pytest.raises(InsufficientMemoryError, match=r"cluster of 100000 nodes needs about 149\.0 GiB.*kpm"):
        ob.adjacency_eigenvalues(n, edges, max_cluster_size=None)
    with pytest.raises(ValueError, match="max_cluster_size = 20000.*kpm"):
        ob.adjacency_eigenvalues(n, edges)
    with pytest.raises(InsufficientMemoryError, match="8.0 GiB available"):
        require_memory(10 * 2**30, "x", "y")
    require_memory(2**30, "x", "y")  # fits


def test_zero_multiplicity_bound_is_exact_on_paths_and_a_lower_bound():
    """Paths: nullity 1 (odd n) or 0 (even n), found by leaf removal where twins see nothing."""
    for n in range(2, 9):
        e = np.column_stack([np.arange(n - 1), np.arange(1, n)])
        assert spc.zero_multiplicity_bound(n, e) == n % 2
    for seed in range(6):
        s = sample("er", 300, 1.0 + 0.5 * seed, rng=seed)
        ev = ob.adjacency_eigenvalues(300, s.edges)
        bound = spc.zero_multiplicity_bound(300, s.edges)
        exact = int(np.sum(np.abs(ev) < 1e-8))
        assert ob.symmetric_motifs(300, s.edges).predicted_zero <= bound <= exact
