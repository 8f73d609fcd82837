"""Eccentricity within a budget (tanglenet.eccentricity): exact when it closes, else stratified sampling."""

import numpy as np
import pytest

from tanglenet import observables as ob
from tanglenet.eccentricity import budgeted_eccentricities
from tanglenet.models import sample


@pytest.fixture(scope="module")
def ring_graph():
    return ob.build_graph(4000, sample("ring", 4000, 4.0, rng=1).edges)


def test_unlimited_budget_is_the_exact_bounding(ring_graph):
    ex = ob.eccentricities(ring_graph)
    b = ob.eccentricities(ring_graph, time_budget=1e6)
    assert b.method == "exact" and b.mean == ex.mean and b.stopped_by is None
    assert np.array_equal(b.values, ex.values) and np.array_equal(b.nodes, ex.nodes)


def test_path_exact_and_bracket():
    r = budgeted_eccentricities(ob.build_graph(5, [(0, 1), (1, 2), (2, 3), (3, 4)]), max_bfs=100)
    assert r.method == "exact" and r.mean == pytest.approx(3.2) and r.mean_lower == r.mean_upper == r.mean


@pytest.mark.parametrize("max_bfs", [0, 5, 20, 100])
def test_stopped_bounding_then_sampling(ring_graph, max_bfs):
    exact = ob.eccentricities(ring_graph).mean
    r = ob.eccentricities(ring_graph, max_bfs=max_bfs, num_sources=200, rng=3)
    assert r.method == "bounding+sampled" and r.stopped_by == "max_bfs" and r.num_bounding_bfs == max_bfs
    assert r.num_bfs == max_bfs + 200
    assert r.mean_lower <= exact <= r.mean_upper                  # certain
    assert r.mean >= r.mean_lower                                  # the difference estimator: by construction
    assert abs(r.mean - exact) < 4 * r.stderr                     # 4 standard errors
    again = ob.eccentricities(ring_graph, max_bfs=max_bfs, num_sources=200, rng=3)
    assert again.mean == r.mean                                   # reproducible from the seed


def test_stratification_shrinks_the_error(ring_graph):
    """More bounding BFS resolve more nodes exactly: the bracket and the standard error shrink."""
    rs = [ob.eccentricities(ring_graph, max_bfs=k, num_sources=200, rng=3) for k in (0, 20, 100)]
    widths = [r.mean_upper - r.mean_lower for r in rs]
    assert widths[0] > widths[1] > widths[2] and rs[2].stderr < rs[0].stderr
    assert rs[0].num_resolved == 0 < rs[1].num_resolved < rs[2].num_resolved


def test_zero_time_budget_and_compute_observables_keys(ring_graph):
    d = ob.compute_observables(ring_graph, observables="eccentricity_mean", eccentricity_budget=0.0,
                               num_sources=100, rng=5, methods=True)
    assert d["eccentricity_method"] == "bounding+sampled" and d["methods"] == {"eccentricity_mean": "bounding+sampled"}
    lo, hi = d["eccentricity_bounds"]
    assert lo <= d["eccentricity_mean"] <= hi and d["eccentricity_stderr"] > 0 and d["eccentricity_entropy"] == 5


def test_bad_budget():
    g = ob.build_graph(3, [(0, 1), (1, 2)])
    with pytest.raises(ValueError, match="time_budget"):
        ob.eccentricities(g, time_budget=-1)
    with pytest.raises(ValueError, match="num_sources"):
        ob.eccentricities(g, max_bfs=0, num_sources=1)


def test_sampling_budget_keeps_at_least_min_sources(ring_graph):
    sub, nodes = ob.largest_cluster(ring_graph)
    r = budgeted_eccentricities(sub, nodes, max_bfs=3, num_sources=500, sample_budget=0.0, min_sources=40, rng=2)
    assert r.method == "bounding+sampled" and r.stopped_by == "max_bfs"   # the first stage's stop
    assert 40 <= r.num_sources < 500 and r.num_bfs == 3 + r.num_sources
    exact = ob.eccentricities(ring_graph).mean
    assert r.mean_lower <= exact <= r.mean_upper and abs(r.mean - exact) < 4 * r.stderr
