"""Single-pass (Newman-Ziff) sweeps: exact prefix checks, wrapping, convolution, statistics."""

from collections import deque

import numpy as np
import pytest
from scipy import stats

from tanglenet.clusters import label_clusters
from tanglenet.geometry import Box, random_unit_vectors
from tanglenet.models import excluded_volume, links_of
from tanglenet.random import make_rng
from tanglenet.sweep import (_convolve, box_for_sweep, convolve_fixed_density, sample_sweep,
                             sweep_configuration, wrapping_of, wrapping_probability)


def _config(model, n, eta_max, periodic, seed):
    box = box_for_sweep(model, n, eta_max, periodic=periodic)
    g = make_rng(seed)
    pos = g.random((n, 3)) * np.asarray(box.lengths)
    nrm = random_unit_vectors(n, rng=g) if model != "sphere" else None
    return box, pos, nrm


def _bfs_wrap(pos, edges, L):
    """Independent wrapping test: unwrap each cluster by BFS; an inconsistent link winds the torus."""
    n = len(pos)
    adj = [[] for _ in range(n)]
    for a, b in edges:
        s = -np.rint((pos[b] - pos[a]) / L).astype(int)
        adj[a].append((b, s))
        adj[b].append((a, -s))
    img = [None] * n
    union = 0
    has_all = False
    for r in range(n):
        if img[r] is not None:
            continue
        img[r] = np.zeros(3, int)
        q = deque([r])
        cm = 0
        while q:
            a = q.popleft()
            for b, s in adj[a]:
                if img[b] is None:
                    img[b] = img[a] + s
                    q.append(b)
                else:
                    w = img[a] + s - img[b]
                    for d in range(3):
                        if w[d] != 0:
                            cm |= 1 << d
        union |= cm
        has_all |= cm == 7
    return union, has_all


@pytest.mark.parametrize("model,periodic", [("ring", False), ("ring", True), ("sphere", True), ("disk", False)])
def test_every_prefix_matches_direct_labelling(model, periodic):
    """Exact: s1, s2, sum s^2 and M of the first m objects equal a direct labelling, every m."""
    box, pos, nrm = _config(model, 300, 3.0, periodic, 11)
    sw = sweep_configuration(model, pos, nrm, box=box)
    e = links_of(model, pos, nrm, box=box)
    for m in range(1, 301):
        sub = e[(e[:, 0] < m) & (e[:, 1] < m)]
        _, sizes = label_clusters(m, sub)
        s = np.sort(sizes)[::-1]
        assert sw.largest[m] == s[0]
        assert sw.second[m] == (s[1] if len(s) > 1 else 0)
        assert sw.sum_squares[m] == int(np.sum(s.astype(np.int64) ** 2))
        assert sw.num_links[m] == len(sub)


def test_large_sweep_second_largest_uses_all_histogram_levels():
    """N = 6000 > 4096: the blocked size histogram's upper levels are exercised (exact check at 60 m)."""
    box, pos, nrm = _config("ring", 6000, 3.0, False, 5)
    sw = sweep_configuration("ring", pos, nrm, box=box)
    e = links_of("ring", pos, nrm, box=box)
    for m in np.linspace(3000, 6000, 60).astype(int):
        sub = e[(e[:, 0] < m) & (e[:, 1] < m)]
        s = np.sort(label_clusters(m, sub)[1])[::-1]
        assert (sw.largest[m], sw.second[m]) == (s[0], s[1])


def test_first_wrapping_matches_independent_bfs():
    """First wrapping events of the sweep agree with a BFS unwrapping of every prefix."""
    box, pos, nrm = _config("ring", 350, 3.0, True, 3)
    sw = sweep_configuration("ring", pos, nrm, box=box)
    e = links_of("ring", pos, nrm, box=box)
    L = box.lengths[0]
    fw = sw.first_wrap
    assert fw["any"] > 0
    for m in range(200, 351, 3):
        sub = e[(e[:, 0] < m) & (e[:, 1] < m)]
        union, has_all = _bfs_wrap(pos[:m], sub, L)
        assert (union != 0) == (0 < fw["any"] <= m)
        for d, key in enumerate("xyz"):
            assert bool((union >> d) & 1) == (0 < fw[key] <= m)
        assert has_all == (0 < fw["all"] <= m)
        w = wrapping_of(pos[:m], sub, box=box)
        assert w["wrap_any"] == (union != 0) and w["wrap_all"] == has_all


def test_hand_built_wrapping():
    """A closed chain around x wraps in x only; a small loop and a chain in a walled box never wrap."""
    L = 4.0
    box = Box.cube(L, periodic=True)
    pos = np.array([[0.5, 1, 1], [1.5, 1, 1], [2.5, 1, 1], [3.5, 1, 1], [1, 3, 3], [1.5, 3, 3], [1.2, 3.4, 3]])
    chain = [(0, 1), (1, 2), (2, 3), (0, 3)]  # 3 -> 0 crosses the boundary
    loop = [(4, 5), (5, 6), (4, 6)]
    sw = sweep_configuration("sphere", pos, None, box=box, edges=np.array(chain + loop))
    assert sw.first_wrap == {"any": 4, "x": 4, "y": -1, "z": -1, "all": -1}
    w = wrapping_of(pos, np.array(chain + loop), box=box)
    assert w["wrap_x"] and not (w["wrap_y"] or w["wrap_z"] or w["wrap_all"])
    assert wrapping_of(pos, np.array(chain), box=Box.cube(L))["wrap_any"] is False
    # wrapping in all three directions: a cube-corner chain through the diagonal images
    pos2 = np.array([[0.5, 0.5, 0.5], [3.5, 0.5, 0.5], [0.5, 3.5, 0.5], [0.5, 0.5, 3.5]])
    e2 = np.array([(0, 1), (0, 2), (0, 3)])
    # each link crosses one face; single links do not close loops
    assert sweep_configuration("sphere", pos2, None, box=box, edges=e2).first_wrap["any"] == -1


def test_poisson_and_binomial_weights():
    """The convolution equals a direct sum with scipy pmfs; constants are preserved."""
    n = 500
    g = np.random.default_rng(0)
    q = np.cumsum(g.random((2, n + 1)), axis=1)
    lam = np.array([10.0, 123.4, 300.0])
    got = _convolve(q, lam, n, False, 1.0)
    m = np.arange(n + 1)
    for i, la in enumerate(lam):
        w = stats.poisson.pmf(m, la)
        np.testing.assert_allclose(got[i], (q @ w) / w.sum(), rtol=1e-9)
    got_b = _convolve(q, lam, n, True, 0.0)
    for i, la in enumerate(lam):
        w = stats.binom.pmf(m, n, la / n)
        np.testing.assert_allclose(got_b[i], q @ w, rtol=1e-9)
    const = convolve_fixed_density(np.ones(n + 1), [0.5, 1.0], n=n, volume=100.0, excluded_volume=1.0)
    np.testing.assert_allclose(const, 1.0)
    # Poisson tail beyond N -> NaN
    assert np.isnan(_convolve(q, np.array([495.0]), n, False, 1e-9)[0, 0])


def test_wrapping_probability_closed_form():
    lam = np.array([50.0, 100.0, 150.0])
    m = np.arange(0, 1000)
    for mw in (80, 120):
        direct = [stats.poisson.pmf(m, la)[m >= mw].sum() for la in lam]
        np.testing.assert_allclose(wrapping_probability(mw, lam, 1000), direct, rtol=1e-10)
        direct_b = [stats.binom.pmf(m[:301], 300, la / 300)[m[:301] >= mw].sum() for la in lam]
        np.testing.assert_allclose(wrapping_probability(mw, lam, 300, weights="binomial"), direct_b, rtol=1e-10)


def test_same_seed_same_sweep_and_row_order_matches_sampler():
    a = sample_sweep("ring", 3000, periodic=True, rng=4)
    b = sample_sweep("ring", 3000, periodic=True, rng=4)
    assert np.array_equal(a.largest, b.largest) and a.first_wrap == b.first_wrap
    box, pos, nrm = _config("ring", 3000, 3.0, True, 4)
    c = sweep_configuration("ring", pos, nrm, box=box)
    assert np.array_equal(a.second, c.second)


def test_fixed_m_curve_equals_independent_samples_statistically():
    """The fixed-m point m = 1000 of sweeps in a box is the model at N = 1000, eta_m (exact ensemble).

    120 sweeps vs 120 independent ``models.sample`` draws at N = 1000, eta = 2.1 (non-periodic):
    mean S1, <k> must agree within 4 combined standard errors.
    """
    from tanglenet.models import sample

    eta_max = 3.0
    n_full = int(round(1000 * eta_max / 2.1))
    nz = [sample_sweep("ring", n_full, max_density=eta_max, rng=np.random.SeedSequence(1, spawn_key=(k,)))
          for k in range(120)]
    # m with density exactly 2.1 in each box: m = 2.1 V / v_ex
    vals = np.array([[v["S1"][0], v["mean_degree"][0]] for v in
                     (s.at_numbers([int(round(2.1 * s.box.volume / s.excluded_volume))]) for s in nz)])
    ind = np.array([[x.summary.S1, x.summary.mean_degree] for x in
                    (sample("ring", 1000, 2.1, rng=np.random.SeedSequence(2, spawn_key=(k,))) for k in range(120))])
    for j in range(2):
        z = (vals[:, j].mean() - ind[:, j].mean()) / np.hypot(stats.sem(vals[:, j]), stats.sem(ind[:, j]))
        assert abs(z) < 4, (j, z)


def test_poisson_curve_equals_poisson_number_samples_statistically():
    """Converted (Poisson-weighted) curve vs independent samples with m ~ Poisson(eta V / v_ex) objects.

    Both are the grand-canonical model in the same periodic box: 150 sweeps of N = 2000 to
    eta_max = 3 vs 150 independent Poisson-number samples at eta = 1.9, 2.1, 2.3; S1, chi and
    the wrapping probability (any direction) agree within 4 combined standard errors.
    """
    eta_max, n = 3.0, 2000
    dens = np.array([1.9, 2.1, 2.3])
    curves = [sample_sweep("ring", n, max_density=eta_max, periodic=True,
                           rng=np.random.SeedSequence(3, spawn_key=(k,))).fixed_density(dens) for k in range(150)]
    box = box_for_sweep("ring", n, eta_max, periodic=True)
    lam = dens * box.volume / excluded_volume("ring")
    ind = {q: [] for q in ("S1", "chi", "wrap_any")}
    for k in range(150):
        g = make_rng(np.random.SeedSequence(4, spawn_key=(k,)))
        row = {q: [] for q in ind}
        for la in lam:
            m = int(g.poisson(la))
            pos = g.random((m, 3)) * np.asarray(box.lengths)
            nrm = random_unit_vectors(m, rng=g)
            e = links_of("ring", pos, nrm, box=box)
            s = np.sort(label_clusters(m, e)[1])[::-1]
            row["S1"].append(s[0] / m)
            row["chi"].append(np.sum(s[1:].astype(float) ** 2) / m)
            row["wrap_any"].append(float(wrapping_of(pos, e, box=box)["wrap_any"]))
        for q in ind:
            ind[q].append(row[q])
    for q in ind:
        a = np.array([c[q] for c in curves])
        b = np.array(ind[q])
        for j in range(len(dens)):
            se = np.hypot(stats.sem(a[:, j]), stats.sem(b[:, j]))
            z = (a[:, j].mean() - b[:, j].mean()) / se
            assert abs(z) < 4, (q, dens[j], z)


def test_bad_input():
    with pytest.raises(ValueError, match="unknown continuum model"):
        sample_sweep("er", 100)
    with pytest.raises(ValueError, match="positive integer"):
        sample_sweep("ring", 0)
    sw = sample_sweep("ring", 200, rng=1)
    with pytest.raises(ValueError, match="poisson"):
        sw.fixed_density([1.0], weights="gauss")
    with pytest.raises(ValueError, match="1..200"):
        sw.at_numbers([0])


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 25).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=60))))
def test_property_prefix_sizes_on_random_graphs(case):
    """For any edge list, every prefix of the sweep equals a direct labelling of the prefix graph."""
    n, pairs = case
    e = np.array([(a, b) for a, b in pairs if a != b], dtype=np.int64).reshape(-1, 2)
    pos = np.random.default_rng(n).random((n, 3)) * 10
    sw = sweep_configuration("sphere", pos, None, box=Box.cube(10.0), edges=e)
    for m in range(1, n + 1):
        sub = e[(e[:, 0] < m) & (e[:, 1] < m)] if len(e) else e
        s = np.sort(label_clusters(m, sub)[1])[::-1]
        assert (sw.largest[m], sw.second[m], sw.sum_squares[m]) == (s[0], s[1] if len(s) > 1 else 0, np.sum(s**2))


@settings(max_examples=15, deadline=None)
@given(st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1)), st.integers(0, 10_000))
def test_property_wrapping_is_translation_invariant(shift, seed):
    """Translating every ring by the same vector (mod L) leaves the links and wrapping events unchanged."""
    box, pos, nrm = _config("ring", 300, 3.0, True, seed)
    L = box.lengths[0]
    moved = (pos + np.asarray(shift) * L) % L
    a = sweep_configuration("ring", pos, nrm, box=box).first_wrap
    b = sweep_configuration("ring", moved, nrm, box=box).first_wrap
    assert a == b


def _bfs_first_wrap(pos, edges, lengths):
    """First-wrap numbers of objects (any, x, y, z, all) from a BFS unwrapping of every prefix."""
    first = {k: -1 for k in ("any", "x", "y", "z", "all")}
    for m in range(1, len(pos) + 1):
        sub = edges[(edges[:, 0] < m) & (edges[:, 1] < m)] if len(edges) else edges
        union, has_all = _bfs_wrap(pos[:m], sub, np.asarray(lengths))
        for key, hit in (("any", union != 0), ("x", union & 1), ("y", union & 2), ("z", union & 4),
                         ("all", has_all)):
            if hit and first[key] < 0:
                first[key] = m
    return first


@settings(max_examples=100, deadline=None)
@given(st.integers(2, 40), st.floats(0.5, 3.0), st.tuples(*[st.floats(0.3, 6.0)] * 3),
       st.tuples(*[st.floats(-50.0, 50.0)] * 3), st.floats(0.0, 0.5), st.integers(0, 2**32 - 1))
def test_property_sweep_wrapping_matches_bfs_on_random_graphs(n, links_per_object, lengths, origin, outside, seed):
    """Exact: the sweep's first-wrap events equal a BFS unwrapping of every prefix, for any edge list.

    Random links between points of a periodic box with any lengths and origin, a fraction of
    the points outside the box: every branch of the image-shift computation (bins decide, bins
    undecided, object outside the box) and of the offset bookkeeping (path halving, merges)
    meets the independent BFS, which applies s = -rint(dr / L) to every link directly.
    """
    g = np.random.default_rng(seed)
    e = g.integers(0, n, (int(links_per_object * n), 2))
    e = e[e[:, 0] != e[:, 1]]
    frac = g.random((n, 3))
    away = g.random(n) < outside
    frac[away] = g.uniform(-1.5, 2.5, (int(away.sum()), 3))
    pos = np.asarray(origin) + frac * np.asarray(lengths)
    box = Box(lengths, periodic=True, origin=origin)
    sw = sweep_configuration("sphere", pos, None, box=box, edges=e)
    assert sw.first_wrap == _bfs_first_wrap(pos, e, lengths)


def test_wrapping_far_from_the_origin_uses_the_formula():
    """A box corner 1e8 lengths from the origin (no bins: r - origin is too coarse): same events as BFS."""
    g = np.random.default_rng(2)
    n, lengths, origin = 40, (1.0, 1.5, 2.0), (1e8, -3e8, 0.0)
    e = g.integers(0, n, (60, 2))
    e = e[e[:, 0] != e[:, 1]]
    pos = np.asarray(origin) + g.random((n, 3)) * np.asarray(lengths)
    sw = sweep_configuration("sphere", pos, None, box=Box(lengths, periodic=True, origin=origin), edges=e)
    assert sw.first_wrap == _bfs_first_wrap(pos, e, lengths)
    assert sw.first_wrap["any"] > 0


def test_image_shift_from_bins_equals_formula_at_bin_edges():
    """The bin shortcut gives -rint(dr / L) bit for bit, including points on and next to bin edges."""
    from tanglenet.sweep import _BINS_UNKNOWN, _face_bins, _image_shift

    L = 7.3
    lengths = np.array([L, 2.9, 0.7])
    origin = np.array([-3.1, 0.0, 12.5])
    edges = [k * lengths / 8 for k in range(9)]
    xs = []
    for c in edges:
        xs += [c, np.nextafter(c, -np.inf), np.nextafter(c, np.inf)]
    xs = np.array(xs)
    g = np.random.default_rng(0)
    pts = np.vstack([xs, g.random((200, 3)) * lengths, [-0.0, -0.0, -0.0]]) + origin
    checked = 0
    for a in range(len(pts)):
        ca = _face_bins(pts, a, origin, lengths)
        for b in range(len(pts)):
            cb = _face_bins(pts, b, origin, lengths)
            for d in range(3):
                want = -int(np.rint((pts[b, d] - pts[a, d]) / lengths[d]))
                if (ca | cb) & _BINS_UNKNOWN:
                    continue
                got = _image_shift(((cb >> 3 * d) & 7) - ((ca >> 3 * d) & 7), pts, a, b, d, lengths)
                assert got == want, (a, b, d)
                checked += 1
    assert checked > 100_000


def _winding_chains(image_q):
    """Two chains of 2100 objects from object 0 along x (steps of L/3, L = 3: one image every 3
    objects), and one last object at x = 0.25 linked to the first chain's object at x = 2.25 in
    image 511 (so it lies in image 512) and to the second chain's object at x = 0.25 in image
    ``image_q``."""
    chain = np.tile([0.25, 1.25, 2.25], 700)
    x = np.concatenate([chain, chain, [0.25]])
    pos = np.column_stack([x, np.full(len(x), 1.5), np.full(len(x), 1.5)])
    k = len(chain)
    e = [(i, i + 1) for i in range(k - 1)] + [(0, k)] + [(k + i, k + i + 1) for i in range(k - 1)]
    e += [(3 * 511 + 2, 2 * k), (k + 3 * image_q, 2 * k)]
    return pos, np.array(e)


@pytest.mark.parametrize("image_q,winds", [(512, False), (511, True)])
def test_wrapping_with_image_offsets_beyond_the_packed_range(image_q, winds):
    """Exact: chains that wind 700 times around x, so image offsets to the root leave the 10-bit
    range -512..511 of the compact node records (the pass is redone with 21-bit fields); the loop
    closed by the last object, through offsets 511 and 512, winds once in x (or not at all), as a
    BFS unwrapping finds."""
    pos, e = _winding_chains(image_q)
    n = len(pos)
    box = Box.cube(3.0, periodic=True)
    sw = sweep_configuration("sphere", pos, None, box=box, edges=e)
    hit = n if winds else -1
    assert sw.first_wrap == {"any": hit, "x": hit, "y": -1, "z": -1, "all": -1}
    assert _bfs_wrap(pos, e, 3.0) == ((1 if winds else 0), False)
    assert _bfs_wrap(pos[: n - 1], e[e.max(axis=1) < n - 1], 3.0) == (0, False)


def test_packed_offsets_round_trip():
    """Node offsets pack into fields of 10 (int32 records) or 21 bits (int64) exactly when they fit."""
    from tanglenet.sweep import _fits_packed, _pack_offset, _unpack_offset

    g = np.random.default_rng(1)
    for width, dtype in ((10, np.int32), (21, np.int64)):
        half = 1 << (width - 1)
        edge = [0, 1, -1, half - 1, -half, half, -half - 1, 3 * half, -(2**31 - 1)]
        vals = edge + list(g.integers(-2 * half, 2 * half, 20))
        for o in [tuple(int(v) for v in g.choice(vals, 3)) for _ in range(500)]:
            fits = all(-half <= v < half for v in o)
            assert _fits_packed(*o, width) == fits
            if fits:
                v = np.array(_pack_offset(*o, width)).astype(dtype)  # stored in a record of that dtype
                assert tuple(int(x) for x in _unpack_offset(np.int64(v), width)) == o


def test_find_record_keeps_offsets_exact_under_path_halving():
    """Repeated finds on a random forest of packed records return each node's true offset to its
    root, also where path halving would sum offsets past the 10-bit fields (it then keeps the
    pointer)."""
    from tanglenet.sweep import _find_record, _pack_offset

    g = np.random.default_rng(7)
    n, width = 400, 10
    parent = np.array([-1] + [int(g.integers(0, v)) if g.random() < 0.95 else -1 for v in range(1, n)])
    off = g.integers(-300, 300, (n, 3))
    off[parent < 0] = 0
    true = np.zeros((n, 3), dtype=np.int64)
    root = np.arange(n)
    for v in range(n):  # parents precede children
        if parent[v] >= 0:
            true[v] = off[v] + true[parent[v]]
            root[v] = root[parent[v]]
    rec = np.zeros((n, 2), dtype=np.int32)
    for v in range(n):
        rec[v] = (parent[v], _pack_offset(*(int(x) for x in off[v]), width)) if parent[v] >= 0 else (-1, 0)
    assert np.abs(true).max() > 511  # some sums leave the 10-bit range
    for a in g.integers(0, n, 3000):
        r, ox, oy, oz = _find_record(rec, int(a), width)
        assert (r, ox, oy, oz) == (root[a], *true[a])
