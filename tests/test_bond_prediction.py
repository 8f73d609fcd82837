"""Which in-container links are mechanical bonds: tanglenet.dem.results.bond_prediction.

A hand-built "lift" of four C-particles (theta = 72 deg, D = 8.8 d): pair (0, 1) is Hopf-linked
with each arc through the other's material (an arc link), pair (2, 3) is Hopf-linked but circle 2
pierces disk 3 in particle 2's gap (not an arc link; tests/test_carc.py has the same geometry at
D = 1).  The lifted clusters are set by hand, so every precision and recall is known exactly.
"""

import json

import numpy as np
import pandas as pd
import pytest

from tanglenet.dem.results import BOND_CRITERIA, bond_prediction

D = 8.8
R = D / 2


def _write(tmp_path, clusters, lifted_edges):
    run = tmp_path / "run"
    (run / "snapshots").mkdir(parents=True)
    (run / "networks").mkdir()
    lift = run / "lift_t1.000000"
    lift.mkdir()
    (run / "manifest.json").write_text(json.dumps({"params": {"theta": 72.0, "ring_diameter": D,
                                                              "num_spheres": None}}))
    centres = np.array([[0, 0, 0], [R, 0, 0], [100, 0, 0], [100 + R, 0, 0]], dtype=float)
    normals = np.array([[0, 0, 1], [0, 1, 0], [0, 0, 1], [0, 1, 0]], dtype=float)
    # opening directions: 0 faces away from the crossing, 1 too; 2's gap is where circle 2 pierces disk 3
    openings = np.array([[-1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]], dtype=float)
    com = centres - 0.3 * openings        # the centre of mass lies away from the gap
    snap = pd.DataFrame({"particle": range(4), "mol": range(1, 5), **{k: centres[:, i] for i, k in enumerate("xyz")},
                         **{k: normals[:, i] for i, k in enumerate(("nx", "ny", "nz"))},
                         **{k: com[:, i] for i, k in enumerate(("com_x", "com_y", "com_z"))}})
    snap.to_parquet(run / "snapshots" / "t1.000000.parquet")
    pd.DataFrame({"i": [0, 2], "j": [1, 3]}).to_parquet(run / "networks" / "t1.000000.parquet")
    members = pd.DataFrame({"cluster": clusters, "particle": range(4), "mol": range(1, 5),
                            "x": centres[:, 0], "y": centres[:, 1], "z": centres[:, 2],
                            "nx": normals[:, 0], "ny": normals[:, 1], "nz": normals[:, 2]})
    members.to_parquet(lift / "members.parquet")
    e = np.asarray(lifted_edges, dtype=np.int64).reshape(-1, 2)
    pd.DataFrame({"cluster": [clusters[i] for i in e[:, 0]], "i": e[:, 0], "j": e[:, 1]}).to_parquet(
        lift / "edges.parquet")
    sizes = np.bincount(clusters)
    pd.DataFrame({"cluster": range(len(sizes)), "size": sizes}).to_csv(lift / "clusters.csv", index=False)
    (lift / "summary.json").write_text(json.dumps({"t": 1.0, "n": 4, "S1": float(sizes.max() / 4), "mean_degree":
                                                   2 * len(e) / 4, "cluster_sizes": sizes.tolist()}))
    return lift


def test_the_arc_link_is_the_bond_and_the_threaded_pair_falls_apart(tmp_path):
    # lifted: {0, 1} with their link, 2 and 3 apart
    table = bond_prediction(_write(tmp_path, [0, 0, 1, 2], [[0, 1]])).set_index("criterion")
    assert list(table.index) == list(BOND_CRITERIA)
    hopf, a, b = (table.loc[c] for c in BOND_CRITERIA)
    assert hopf.hopf_links == 2 and hopf.kept == 2 and a.kept == 1 and b.kept == 1
    assert hopf.co_member_rate == 0.5 and hopf.precision_co_member == 0.5 and hopf.recall_co_member == 1.0
    for crit in (a, b):
        assert crit.precision_co_member == 1.0 and crit.recall_co_member == 1.0
        assert crit.precision_survives == 1.0 and crit.recall_survives == 1.0
    assert hopf.precision_co_member_se == pytest.approx(np.sqrt(0.25 / 2))


def test_a_threaded_pair_lifted_together_counts_against_the_arc_criterion(tmp_path):
    # all four come up in one cluster; only the arc-linked pair is still linked after the lift
    table = bond_prediction(_write(tmp_path, [0, 0, 0, 0], [[0, 1]])).set_index("criterion")
    hopf, a = table.loc["hopf"], table.loc["a"]
    assert hopf.co_member_rate == 1.0 and hopf.survives_rate == 0.5
    assert a.precision_co_member == 1.0 and a.recall_co_member == 0.5      # missed the co-lifted threaded pair
    assert a.precision_survives == 1.0 and a.recall_survives == 1.0


def test_a_particle_in_no_lifted_cluster_is_an_error(tmp_path):
    lift = _write(tmp_path, [0, 0, 1, 2], [[0, 1]])
    m = pd.read_parquet(lift / "members.parquet")
    m[m.particle != 3].to_parquet(lift / "members.parquet")
    (lift / "summary.json").write_text((lift / "summary.json").read_text())   # (a new version for the cache)
    with pytest.raises(ValueError, match="1 particle\\(s\\) of the snapshot are in no lifted cluster"):
        bond_prediction(lift)
