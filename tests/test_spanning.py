"""Spanning clusters in walled boxes (tanglenet.spanning): exact small cases and an independent
brute-force check of the one-pass union-find."""

import numpy as np
import pytest

from tanglenet.clusters import label_clusters
from tanglenet.geometry import Box
from tanglenet.models import links_of
from tanglenet.fss import spanning_threshold
from tanglenet.spanning import face_bits, first_spanning, spanning_samples, spanning_sweep


def test_face_bits_follow_the_extent_of_each_shape():
    box = Box.cube(4.0)
    pos = np.array([[0.4, 2.0, 2.0], [0.6, 2.0, 2.0], [3.7, 2.0, 2.0]])
    assert list(face_bits("sphere", pos, None, box=box)) == [1, 0, 2]
    # a disk facing x has no extent along x; one facing z reaches the x faces within D/2
    nx = np.array([[1.0, 0, 0]] * 3)
    nz = np.array([[0, 0, 1.0]] * 3)
    assert list(face_bits("disk", pos, nx, box=box)) == [0, 0, 0]
    assert list(face_bits("disk", pos, nz, box=box)) == [1, 0, 2]
    with pytest.raises(ValueError, match="periodic"):
        face_bits("disk", pos, nz, box=Box.cube(4.0, periodic=True))
    with pytest.raises(ValueError, match="'cube'"):
        face_bits("cube", pos, nz, box=box)


def test_a_chain_of_spheres_spans_when_its_last_link_arrives():
    box = Box((4.0, 2.0, 2.0))
    xs = [0.4, 1.2, 2.0, 2.8, 3.6]
    order = [0, 4, 2, 1, 3]                     # the chain closes when object 3 (x = 2.8) arrives
    pos = np.array([[xs[i], 1.0, 1.0] for i in order])
    edges = links_of("sphere", pos, None, box=box)
    first = first_spanning(len(pos), edges, face_bits("sphere", pos, None, box=box))
    assert first == {"any": 5, "x": 5, "y": 0, "z": 0, "all": 0}
    # without the middle sphere it never spans
    keep = [k for k in range(5) if order[k] != 2]
    sub = pos[keep]
    first = first_spanning(len(sub), links_of("sphere", sub, None, box=box), face_bits("sphere", sub, None, box=box))
    assert first["x"] == 0 and first["any"] == 0


@pytest.mark.parametrize("model,eta", [("disk", 3.0), ("sphere", 3.5), ("ring", 2.8)])
def test_one_pass_agrees_with_labelling_every_prefix(model, eta):
    rng = np.random.default_rng(7)
    n = 300
    vex = {"disk": np.pi ** 2 / 8, "sphere": 4 * np.pi / 3, "ring": np.pi / 3}[model]
    box = Box.cube((n * vex / eta) ** (1 / 3))
    for _ in range(3):
        pos = rng.random((n, 3)) * box.lengths[0]
        nrm = rng.normal(size=(n, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        nrm = None if model == "sphere" else nrm
        edges = links_of(model, pos, nrm, box=box)
        bits = face_bits(model, pos, nrm, box=box)
        fast = first_spanning(n, edges, bits)
        slow = {k: 0 for k in fast}
        for m in range(1, n + 1):
            e = edges[(edges < m).all(axis=1)]
            labels, _ = label_clusters(m, e)
            f = np.zeros(labels.max() + 1, dtype=np.int64)
            np.bitwise_or.at(f, labels, bits[:m])
            spans = [((f >> (2 * a)) & 3) == 3 for a in range(3)]
            hits = {"x": spans[0].any(), "y": spans[1].any(), "z": spans[2].any(),
                    "any": (spans[0] | spans[1] | spans[2]).any(), "all": (spans[0] & spans[1] & spans[2]).any()}
            for k, v in hits.items():
                if v and slow[k] == 0:
                    slow[k] = m
        assert fast == slow
        assert fast["any"] > 0  # these densities span at this size: the comparison is not empty


def test_spanning_samples_are_reproducible_and_feed_the_threshold_fit():
    a = spanning_samples("sphere", [2000, 6000], [40, 20], max_density=3.6, seed=3)
    b = spanning_samples("sphere", [2000, 6000], [40, 20], max_density=3.6, seed=3)
    assert a.equals(b)
    res = spanning_threshold(a, kind="x", n_boot=20)
    assert 2.2 < res["mean"]["eta_c"] < 3.4
    with pytest.raises(ValueError, match="kind 'diagonal'"):
        spanning_threshold(a, kind="diagonal")
    with pytest.raises(ValueError, match="never spanned"):
        spanning_threshold(spanning_samples("sphere", [500, 1000], 3, max_density=0.5, seed=1), kind="x")
    with pytest.raises(ValueError, match="largest density"):
        spanning_sweep("disk", 10, max_density=-1.0)


def test_censored_sweeps_count_as_spanning_beyond_their_end():
    """A sweep cut off before it spans (first index 0) adds nothing to R_L(eta) with
    censored='beyond': cutting the sweeps at eta = 3.3 (those spanning later become 'never')
    leaves the crossings near 2.8 (spanning in all
    three directions) as they were, to the root tolerance (the cut sweeps'
    Poisson weight there is ~7 sigma away); the mean estimate, biased by the cut, is refused.
    Dropping the cut sweeps instead would move R_L and the crossings."""
    a = spanning_samples("sphere", [2000, 6000], [40, 20], max_density=3.6, seed=3)
    full = spanning_threshold(a, kind="all", n_boot=20)
    cut = a.copy()
    late = cut["first_span_all"] * cut["excluded_volume"] / cut["volume"] > 3.3
    assert late.sum() >= 1  # the cut censors something
    cut.loc[late, "first_span_all"] = 0
    with pytest.raises(ValueError, match="never spanned"):
        spanning_threshold(cut, kind="all", n_boot=20)
    part = spanning_threshold(cut, kind="all", n_boot=20, censored="beyond")
    for p, q in zip(full["crossing"]["pairs"], part["crossing"]["pairs"]):
        assert p["eta_cross"] == pytest.approx(q["eta_cross"], abs=1e-6)
    assert np.isnan(part["mean"]["eta_c"]) and "never wrapped per size" in part["mean"]["error"]
    assert [s["never"] for s in part["mean"]["per_size"]] == [int(late[cut["size"] == s].sum())
                                                           for s in sorted(cut["size"].unique())]
    dropped = spanning_threshold(cut[~late], kind="all", n_boot=20)
    assert abs(dropped["crossing"]["pairs"][0]["eta_cross"] - full["crossing"]["pairs"][0]["eta_cross"]) > 1e-4
