"""Lifting clusters out of the container (issue 6): the gap criterion (pure) and small LAMMPS runs."""

import importlib
import json
import re

import numpy as np
import pandas as pd
import pytest

from tanglenet.dem.lift import LiftConfig, cluster_shape, hook_eccentricity, lifted_set


def test_gap_criterion_triggers_at_1_1_d():
    """Hook (index 0) and a particle hanging from it above a pile of two: complete only once the
    hanging particle's bottom is more than 1.1 d above the pile's top (3.0 here)."""
    tops = np.array([12.0, 0.0, 3.0, 2.5])
    for gap, expect in ((1.09, None), (1.11, [0, 1])):
        bottoms = np.array([6.0, 3.0 + gap, 0.0, 0.0])
        tops[1] = bottoms[1] + 6.0  # overlaps the hook's height range: it hangs from it
        got = lifted_set(bottoms, tops, 0, gap=1.1)
        assert (got is None) if expect is None else (got.tolist() == expect)
    # the hook alone above the rest
    assert lifted_set([10.0, 0.0], [11.0, 1.0], 0, gap=1.1).tolist() == [0]
    assert lifted_set([1.5, 0.0], [2.5, 1.0], 0, gap=1.1) is None
    # nothing left below: measured from the floor
    assert lifted_set([1.2], [2.2], 0, gap=1.1, floor=0.0).tolist() == [0]
    assert lifted_set([1.0], [2.0], 0, gap=1.1, floor=0.0) is None


def test_cluster_shape_and_eccentricity():
    spheres = np.array([[[0, 0, 0], [3, 4, 0]], [[0, 0, 10], [0, 0, 11]]], dtype=float)
    lz, w = cluster_shape(spheres)
    assert lz == pytest.approx(12.0) and w == pytest.approx(6.0)
    assert hook_eccentricity(4, [[0, 1], [1, 2], [2, 3]], 0) == 3
    assert hook_eccentricity(4, [[0, 1], [1, 2], [2, 3]], 1) == 2
    assert hook_eccentricity(3, [], 0) == 0


def _lift_in_progress(tmp_path, *, pull: bool):
    """A run folder of 6 particles whose lift at t = 0.5 s has lifted clusters of 2 and 1 and, with
    ``pull``, committed a pull half-way: hook mol 4 rising at 1.5 d/tau with mol 5 below it (rising at
    1.2), mol 6 at rest.  Files only, as a lift writes them."""
    from tanglenet.dem.portable import write_bodies
    from tanglenet.io import write_json

    run = tmp_path / "run"
    (run / "snapshots").mkdir(parents=True)
    pd.DataFrame({"particle": range(6), "mol": range(1, 7)}).to_parquet(run / "snapshots" / "t0.500000.parquet")
    ls = {"t": 0.5, "lift": dict(LiftConfig().__dict__), "done": False, "restart": "restart/x.restart",
          "clusters": [{"row": {"size": 2, "steps": 1000, "wall_s": 10.0}}, {"row": {"size": 1, "steps": 500,
                                                                                     "wall_s": 4.0}}]}
    if pull:
        ls["pull"] = {"hook_mol": 4, "steps": 700, "checks": 12, "wall_s": 30.0, "max_rise": 500.0,
                      "physical": True, "restart": "restart/lift_t0.500000_pull.restart"}
        z = np.array([[0, 0, 20.0], [0, 0, 9.0], [0, 0, 3.0]])
        v = np.array([[0, 0, 1.5], [0, 0, 1.2], [0, 0, 0.0]])
        write_bodies(run / "restart" / "lift_t0.500000_pull.bodies.parquet", [4, 5, 6],
                     {"com": z, "rot": np.zeros((3, 3)), "v": v, "omega": np.zeros((3, 3))},
                     step=9, box=([-9, -9, -9], [9, 9, 99]), num_spheres=26, source="test")
    write_json(run / "lift_t0.500000" / "lift_state.json", ls)
    return run


def test_lift_progress_reads_a_lift_in_progress(tmp_path, capsys):
    """`lift_progress` / `tanglenet dem progress`: the completed clusters summed, the committed pull's rise
    (checks x check_every = 12 x 0.25 d) and its hanging chain from the bodies table; a missing lift is named."""
    from tanglenet.cli.main import main
    from tanglenet.dem.lift import lift_progress
    from tanglenet.dem.run import DemError

    run = _lift_in_progress(tmp_path, pull=True)
    p = lift_progress(run)
    assert (p["t"], p["n"], p["clusters"], p["particles_lifted"], p["largest"], p["steps"]) == (0.5, 6, 2, 3, 2, 1500)
    assert p["wall_s"] == pytest.approx(14.0) and not p["done"]
    q = p["pull"]
    assert (q["hook_mol"], q["steps"], q["rise"], q["hook_z"], q["hanging"]) == (4, 700, 3.0, 20.0, 2)
    assert (q["hanging_bottom"], q["rest_top"]) == (9.0, 3.0)
    assert lift_progress(run, t=0.5) == p
    with pytest.raises(DemError, match=r"no lift at t = 2.0 s .*lift_t0.500000"):
        lift_progress(run, t=2.0)
    assert main(["dem", "progress", str(run)]) == 0
    out = capsys.readouterr().out
    assert "2 clusters, 3 of 6 particles lifted" in out and "2 particles rising with it" in out
    assert main(["dem", "progress", str(run), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["pull"]["rise"] == 3.0
    # between pulls (no pull committed): no pull reported
    assert lift_progress(_lift_in_progress(tmp_path / "b", pull=False))["pull"] is None
    assert main(["dem", "progress", str(tmp_path / "nothing")]) != 0
    assert "holds no lift" in capsys.readouterr().err


@pytest.mark.parametrize("bad", [{"speed": 0}, {"speed": -1}, {"gap": 0}, {"check_every": float("nan")}])
def test_lift_config_bad_input(bad):
    with pytest.raises(ValueError, match="lift parameter"):
        LiftConfig(**bad)


# --------------------------------------------------------------------------------- LAMMPS
def _lammps():
    from tanglenet.dem.engine import LammpsMissing, import_lammps

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(f"LAMMPS is not installed ({exc})")


def _settled_pair(tmp_path, linked):
    from test_dem import _pair_placements

    from tanglenet.dem import DemConfig, run_dem

    cfg = DemConfig(theta=20.0, n=2, seed=1, times=(0.0,), bottom_diameter=30.0, pour_diameter_D=3.0,
                    settle_ke=1e-3, observables=None, dump=False)
    out = tmp_path / ("linked" if linked else "unlinked")
    run_dem(cfg, out, progress=False, placements=_pair_placements(linked))
    return out


@pytest.mark.dem
def test_linked_pair_lifts_together_unlinked_does_not(tmp_path):
    """Hooked at the top particle: a Hopf-linked (threaded) pair comes up as one cluster of 2; of
    an unlinked pair the hooked particle is pulled up alone (an isolated particle lifts alone)."""
    _lammps()
    from tanglenet.dem.lift import lift_clusters

    res = lift_clusters(_settled_pair(tmp_path, True), progress=False)
    assert res.summary["cluster_sizes"] == [2]
    c = res.clusters.iloc[0]
    assert c.num_links == 1 and c.hook_eccentricity == 1 and c.steps > 0
    assert c.L_z > 8.8  # hanging one below the other
    assert res.summary["S1"] == 1.0 and res.summary["mean_degree"] == 1.0
    res = lift_clusters(_settled_pair(tmp_path, False), progress=False)
    assert res.summary["cluster_sizes"] == [1, 1]
    assert res.clusters.iloc[0].steps > 0 and res.clusters.iloc[0].num_links == 0
    assert res.summary["S1"] == 0.5 and res.summary["chi"] == 0.5 and res.summary["mean_degree"] == 0.0


@pytest.mark.dem
def test_a_pull_that_never_completes_stops_at_the_physical_bound(tmp_path, monkeypatch):
    """With no max_rise a pull gives up only past the length of a chain of every particle left
    ((n + 10)(D + d) above the hook's start): here a completion test that never fires stands for a
    fault; the hook of the linked pair (D = 8.8 d, d = 1) then rises 12 x 9.8 d plus its height,
    no more, and the error says so."""
    _lammps()
    lift_mod = importlib.import_module("tanglenet.dem.lift")  # tanglenet.dem.lift is the function tn.dem.lift
    from tanglenet.dem import DemError

    run = _settled_pair(tmp_path, True)
    rises = []
    pull = lift_mod._Lift._pull

    def spy(self, p, max_rise):
        rises.append(max_rise)
        return pull(self, p, max_rise)

    monkeypatch.setattr(lift_mod._Lift, "_pull", spy)
    monkeypatch.setattr(lift_mod, "lifted_set", lambda *a, **k: None)
    with pytest.raises(DemError, match="more than the length of every particle left in a chain"):
        lift_mod.lift_clusters(run, progress=False)
    assert len(rises) == 1 and 12 * 9.8 < rises[0] < 12 * 9.8 + 30.0


@pytest.mark.dem
def test_lift_a_poured_run_sizes_sum_to_n_and_resume(tmp_path):
    """A poured, shaken run of 8 particles: lifted sizes sum to N; a lift killed after its first
    cluster resumes after it and gives the same clusters as one lift in one go."""
    _lammps()
    from test_dem import SMALL

    from tanglenet.dem import DemConfig, DemError, run_dem
    from tanglenet.dem.lift import lift_clusters
    from tanglenet.dem.run import Interrupted

    cfg = DemConfig(**dict(SMALL, theta=20.0, n=8, times=(0.0, 0.02), dump=False))
    a, b = tmp_path / "a", tmp_path / "b"
    run_dem(cfg, a, progress=False)
    import shutil

    shutil.copytree(a, b)
    shutil.copytree(a, tmp_path / "c")
    whole = lift_clusters(a, progress=False)
    assert sum(whole.summary["cluster_sizes"]) == 8 and len(whole.summary["cluster_sizes"]) > 1, whole.summary
    members = pd.read_parquet(whole.out / "members.parquet")
    assert sorted(members.particle) == list(range(8))
    summary = json.loads((whole.out / "summary.json").read_text())
    assert summary["in_container"]["mean_degree"] >= 0 and summary["t"] == 0.02
    with pytest.raises(Interrupted):
        lift_clusters(b, progress=False, stop_after=1)
    state = json.loads((b / "lift_t0.020000" / "lift_state.json").read_text())
    assert len(state["clusters"]) == 1 and not state["done"]
    resumed = lift_clusters(b, progress=False)
    assert resumed.summary["cluster_sizes"] == whole.summary["cluster_sizes"]
    for path in sorted((b / "lift_t0.020000").glob("*.json")):  # strict JSON (issue 17)
        json.loads(path.read_text(), parse_constant=lambda token: pytest.fail(f"bare {token} in {path}"))
    assert {"lift_state.json", "summary.json", "lift_config.json"} <= {p.name for p in (b / "lift_t0.020000").glob("*.json")}
    # a pull that gives up (max_rise too short for any cluster to clear the 1.1 d gap) is an error
    # naming the remedy; the lift then resumes with a larger max_rise, to the same clusters
    with pytest.raises(DemError, match=r"rose max_rise = 0.5 d .*--max-rise"):
        lift_clusters(tmp_path / "c", progress=False, config=LiftConfig(max_rise=0.5))
    state = json.loads((tmp_path / "c" / "lift_t0.020000" / "lift_state.json").read_text())
    assert state["clusters"] == [] and not state["done"] and state["lift"]["max_rise"] == 0.5
    again = lift_clusters(tmp_path / "c", progress=False)
    assert again.summary["cluster_sizes"] == whole.summary["cluster_sizes"]
    # bad input: other lift parameters on resume, a run that was never shaken, a missing time
    with pytest.raises(ValueError, match="other parameters"):
        lift_clusters(b, progress=False, config=LiftConfig(speed=1.0))
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="manifest"):
        lift_clusters(tmp_path / "empty", progress=False)
    with pytest.raises(DemError, match="no snapshot at t"):
        lift_clusters(a, t=5.0, progress=False)


@pytest.mark.dem
def test_near_wall_group_is_exact(tmp_path):
    """The funnel wall fix on the near-wall spheres only (``wall_shell``, the default) gives the
    lift of the wall fix on every sphere bit for bit (a poured run of 8 in a 20 d funnel: the
    particles touch floor and side); during a pull most spheres are outside the group; a sphere
    that reaches the wall from outside the group is an error; a resume may change wall_shell."""
    _lammps()
    from test_dem import SMALL

    from tanglenet.dem import DemConfig, DemError, run_dem
    from tanglenet.dem.lift import _Lift, lift_clusters
    from tanglenet.dem.run import Interrupted

    cfg = DemConfig(**dict(SMALL, theta=20.0, n=8, times=(0.0, 0.02), dump=False))
    src = tmp_path / "run"
    run_dem(cfg, src, progress=False)
    every = lift_clusters(_copy_run(src, tmp_path / "all"), progress=False, config=LiftConfig(wall_shell=None))
    b = _copy_run(src, tmp_path / "shell")
    with pytest.raises(Interrupted):
        lift_clusters(b, progress=False, config=LiftConfig(wall_shell=3.0), stop_after=1)
    near = lift_clusters(b, progress=False)             # resumed with the default 2 d
    assert near.summary["cluster_sizes"] == every.summary["cluster_sizes"]
    assert _members(near) == _members(every)
    for col in ("steps", "L_z", "W"):
        assert near.clusters[col].tolist() == every.clusters[col].tolist(), col   # exact, not approx

    job = _Lift(_copy_run(src, tmp_path / "count"), None, LiftConfig(), False, None)
    job._setup(job.snap["restart"], relax=True)          # (at rest on the floor and the side)
    r = job.run
    try:
        mols, sph = r.sphere_array()
        assert (r.wall_distance(sph)[0] < 0.5).sum() >= 3
        job._set_hook(int(mols[np.argmax(sph[..., 2].max(axis=1))]), len(mols))
        job._advance(200)
        r.cmd("variable nwall equal count(walled)")
        n_walled, n_all = r.lmp.extract_variable("nwall"), int(r.lmp.get_natoms())
        assert 0 < n_walled < 0.8 * n_all, (n_walled, n_all)
        calls = []
        true_distance = type(r).wall_distance

        def far_at_first(self, x):   # the group is set as if every sphere were far from the wall
            d, above = true_distance(self, x)
            calls.append(1)
            return (np.full_like(d, 10.0), above) if len(calls) == 1 else (d, above)

        r.wall_distance = far_at_first.__get__(r)
        with pytest.raises(DemError, match=r"reached the funnel wall from outside the near-wall group"):
            job._advance(10)
    finally:
        r.close()


@pytest.mark.parametrize("bad", [0.5, 0.0, -1.0, float("nan"), True, "2"])
def test_wall_shell_bad_values(bad):
    message = r"wall_shell must be None or a finite number of d > 0.75.*got " + re.escape(repr(bad))
    with pytest.raises(ValueError, match=message):
        LiftConfig(wall_shell=bad)


# --------------------------------------------------------------------------------- efficient mode
@pytest.mark.parametrize("bad, message", [
    ({"mode": "fast"}, "mode must be one of 'plain', 'efficient', got 'fast'"),
    ({"mode": None}, "mode must be one of 'plain', 'efficient', got None"),
    ({"freeze_distance": 0}, "freeze_distance must be finite and > 0, got 0"),
    ({"freeze_distance": -2.0}, "freeze_distance must be finite and > 0, got -2.0"),
    ({"freeze_distance": True}, "freeze_distance must be finite and > 0, got True"),
    ({"freeze_margin": float("inf")}, "freeze_margin must be finite and > 0, got inf"),
    ({"freeze_distance": 1.0, "freeze_margin": 1.0},
     "freeze_margin = 1.0 D must be smaller than freeze_distance = 1.0"),
    ({"exclude_frozen_pairs": 1}, "exclude_frozen_pairs must be True or False, got 1"),
    ({"move_tol": 0.0}, "move_tol must be finite and > 0, got 0.0"),
])
def test_lift_config_bad_freeze_parameters(bad, message):
    """Bad efficient-mode parameters: a ValueError naming the parameter and the bad value."""
    import re

    with pytest.raises(ValueError, match=re.escape("lift parameter " + message)):
        LiftConfig(**bad)


def test_surface_gaps_and_moving_particles():
    """Gaps are the smallest sphere-to-sphere distance to an involved particle less d (exact
    small cases); a particle moves when a sphere moved more than move_tol or is faster than
    speed_max."""
    from tanglenet.dem.lift import moving_particles, surface_gaps

    # four particles of two spheres (d = 1) along x, one 30 d below
    spheres = np.array([[[0.0, 0, 0], [1.0, 0, 0]],
                        [[4.0, 0, 0], [5.0, 0, 0]],
                        [[0.0, 0, -30.0], [0.0, 0, -29.0]],
                        [[1.0, 3.0, 0], [1.0, 4.0, 0]]])
    g = surface_gaps(spheres, [0])
    np.testing.assert_allclose(g, [-1.0, 2.0, 28.0, 2.0])
    g = surface_gaps(spheres, np.array([False, True, False, False]), sphere_diameter=0.5)
    np.testing.assert_allclose(g, [2.5, -0.5, np.hypot(4, 29) - 0.5, np.hypot(3, 3) - 0.5])
    # the nearest pair of spheres, not of centres: a long particle beside a short one
    g = surface_gaps(spheres, [1, 3])
    np.testing.assert_allclose(g, [2.0, -1.0, np.sqrt(1 + 9 + 29 ** 2) - 1.0, -1.0])
    with pytest.raises(ValueError, match="at least one involved"):
        surface_gaps(spheres, [])
    x0 = np.zeros((3, 2, 3))
    x = x0.copy()
    x[1, 1, 2] = 0.2            # particle 1: one sphere moved 0.2 d
    v = np.zeros_like(x)
    v[2] = 0.1                   # particle 2: every sphere at speed sqrt(3) * 0.1 = 0.173
    assert moving_particles(x, x0, v, move_tol=0.1, speed_max=0.17).tolist() == [False, True, True]
    assert moving_particles(x, x0, v, move_tol=0.3, speed_max=0.18).tolist() == [False, False, False]


def _spread_placements(theta=20.0):
    """A Hopf-linked pair in the middle of a wide floor and three flat particles 18 d (ring centres)
    around it: every pull leaves some particles far from everything that moves."""
    from test_dem import _pair_placements
    from scipy.spatial.transform import Rotation

    from tanglenet.dem.particles import build_c_particle

    com_body = build_c_particle(theta).centre_of_mass
    rot = Rotation.from_rotvec([0, 0, np.pi])
    rv = rot.as_rotvec()
    flat = [(tuple(np.array(c) + rot.apply(com_body)), tuple(rv / np.linalg.norm(rv)), 180.0)
            for c in ((-18.0, 0.0, 1.0), (0.0, 18.0, 1.0), (0.0, -18.0, 1.0))]
    return _pair_placements(True, theta) + flat


@pytest.fixture(scope="module")
def spread_run(tmp_path_factory):
    _lammps()
    from tanglenet.dem import DemConfig, run_dem

    cfg = DemConfig(theta=20.0, n=5, seed=1, times=(0.0,), bottom_diameter=50.0, pour_diameter_D=3.0,
                    settle_ke=1e-3, observables=None, dump=False)
    out = tmp_path_factory.mktemp("spread") / "run"
    run_dem(cfg, out, progress=False, placements=_spread_placements())
    return out


#: a freeze distance small enough that the particles of the spread run get frozen
SPREAD_FREEZE = dict(freeze_distance=0.4, freeze_margin=0.2)


def _copy_run(src, dst):
    import shutil

    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("lift_*"))
    for p in (dst / "restart").glob("lift_*"):
        p.unlink()
    return dst


def _members(res):
    m = pd.read_parquet(res.out / "members.parquet")
    return [sorted(g.particle) for _, g in m.groupby("cluster")]


@pytest.mark.dem
def test_efficient_lift_freezes_and_matches_plain(spread_run, tmp_path):
    """Same snapshot, plain and efficient lifts: the efficient one freezes particles (far from the
    pulled pair and from each later hook) and lifts the same clusters, particle for particle, in the
    same order; plain freezes nothing.  A lift cannot change mode on resume."""
    from tanglenet.dem.lift import lift_clusters

    plain = lift_clusters(_copy_run(spread_run, tmp_path / "plain"), progress=False,
                          config=LiftConfig(mode="plain", **SPREAD_FREEZE))
    eff = lift_clusters(_copy_run(spread_run, tmp_path / "eff"), progress=False,
                        config=LiftConfig(mode="efficient", **SPREAD_FREEZE))
    assert plain.summary["cluster_sizes"][0] == 2 and sum(plain.summary["cluster_sizes"]) == 5
    assert eff.summary["cluster_sizes"] == plain.summary["cluster_sizes"]
    assert _members(eff) == _members(plain)
    assert eff.clusters.num_frozen.iloc[0] == 3 and eff.clusters.num_frozen.max() > 0
    assert eff.summary["num_frozen"] > 0 and eff.summary["freeze_breaches"] == 0
    assert plain.clusters.num_frozen.sum() == 0 and plain.summary["num_frozen"] == 0
    csv = pd.read_csv(eff.out / "clusters.csv")
    assert {"num_frozen", "num_frozen_end", "num_unfreezes", "freeze_breaches"} <= set(csv.columns)
    with pytest.raises(ValueError, match="mode: stored 'efficient', given 'plain'"):
        lift_clusters(tmp_path / "eff", progress=False, config=LiftConfig(mode="plain", **SPREAD_FREEZE))


@pytest.mark.dem
def test_freeze_thaw_release_bookkeeping(spread_run, tmp_path):
    """The LAMMPS side of freezing: frozen particles do not move (bit for bit) and carry the body
    mass M per sphere; a thawed one is integrated again with mass 1; the release restores mass 1
    everywhere and leaves a rigid fix for the next run."""
    from tanglenet.dem.lift import _Lift

    run = _copy_run(spread_run, tmp_path / "run")
    job = _Lift(run, None, LiftConfig(mode="efficient", exclude_frozen_pairs=True, **SPREAD_FREEZE), False, None)
    job._setup(job.snap["restart"], relax=False)
    r = job.run
    m = r.layout.template.num_spheres

    def atoms():  # mol, mass, x sorted by atom id
        lmp, n = r.lmp.numpy, int(r.lmp.get_natoms())
        o = np.argsort(np.array(lmp.extract_atom("id"))[:n])
        mol = np.array(lmp.extract_atom("molecule"), dtype=np.int64)[:n][o]
        return mol, np.array(lmp.extract_atom("rmass"))[:n][o], np.array(lmp.extract_atom("x"))[:n][o]

    try:
        mols, sph = r.sphere_array()
        hook = int(mols[np.argmax(sph[..., 2].max(axis=1))])
        frozen = [3, 4, 5]
        assert hook not in frozen
        mol0, mass0, x0 = atoms()
        job._set_hook(hook, len(mols), frozen_mols=frozen)
        r.run_steps(600)
        mol, mass, x = atoms()
        sel = np.isin(mol, frozen)
        assert np.all(mass[sel] == m) and np.all(mass[~sel & (mol != hook)] == 1.0)
        assert np.array_equal(x[sel], x0[sel])            # not integrated: not a bit moved
        assert not np.allclose(x[mol == hook], x0[mol == hook])
        job._thaw([3])
        r.run_steps(600)
        mol, mass, _ = atoms()
        assert np.all(mass[mol == 3] == 1.0) and np.all(mass[np.isin(mol, [4, 5])] == m)
        assert job._frozen.tolist() == [4, 5]
        job._release([1, 2])
        mol, mass, _ = atoms()
        assert sorted(set(mol.tolist())) == [3, 4, 5] and np.all(mass == 1.0)
        r.run_steps(100)   # a rigid fix exists again
    finally:
        r.close()


@pytest.mark.dem
def test_efficient_lift_resumes(spread_run, tmp_path):
    """An efficient lift killed after its first cluster resumes (the frozen set is rebuilt from the
    restart) and gives the clusters and frozen counts of a lift in one go."""
    from tanglenet.dem.lift import lift_clusters
    from tanglenet.dem.run import Interrupted

    cfg = LiftConfig(mode="efficient", **SPREAD_FREEZE)
    whole = lift_clusters(_copy_run(spread_run, tmp_path / "whole"), progress=False, config=cfg)
    b = _copy_run(spread_run, tmp_path / "resumed")
    with pytest.raises(Interrupted):
        lift_clusters(b, progress=False, config=cfg, stop_after=1)
    resumed = lift_clusters(b, progress=False, config=cfg)
    assert resumed.summary["cluster_sizes"] == whole.summary["cluster_sizes"]
    assert _members(resumed) == _members(whole)
    assert resumed.clusters.num_frozen.tolist() == whole.clusters.num_frozen.tolist()


@pytest.mark.slow
@pytest.mark.dem
def test_efficient_lift_matches_plain_on_a_poured_packing(tmp_path):
    """A poured, shaken packing of 12 particles on a wide floor (40 d): with a small freeze distance
    the efficient lift freezes particles next to the pulled ones in several pulls (and has to
    unfreeze some), with and without the frozen-frozen pair exclusion, and lifts the same clusters
    in the same order as the plain one.  (This packing's plain lift is robust: re-making the rigid
    fix every third check, a round-off perturbation, leaves its sizes unchanged; at N = 100 it does
    not, see docs/dem.md.)"""
    _lammps()
    from test_dem import SMALL

    from tanglenet.dem import DemConfig, run_dem
    from tanglenet.dem.lift import lift_clusters

    cfg = DemConfig(**dict(SMALL, n=12, bottom_diameter=40.0, times=(0.0, 0.02), dump=False))
    src = tmp_path / "run"
    run_dem(cfg, src, progress=False)
    freeze = dict(freeze_distance=0.5, freeze_margin=0.25)
    plain = lift_clusters(_copy_run(src, tmp_path / "plain"), progress=False, config=LiftConfig(mode="plain"))
    assert len(plain.summary["cluster_sizes"]) > 3 and max(plain.summary["cluster_sizes"]) > 1
    for exclude in (False, True):
        eff = lift_clusters(_copy_run(src, tmp_path / f"eff{exclude}"), progress=False,
                            config=LiftConfig(mode="efficient", exclude_frozen_pairs=exclude, **freeze))
        assert (eff.clusters.num_frozen > 0).sum() >= 3, eff.clusters
        assert eff.summary["cluster_sizes"] == plain.summary["cluster_sizes"]
        assert _members(eff) == _members(plain)


@pytest.mark.dem
def test_box_grows_when_the_hook_nears_its_top(spread_run, tmp_path, monkeypatch):
    """A sphere that nears a side or the top of the simulation box widens it there (``run 0`` +
    ``change_box``) and the lift goes on: forced here on every face at the first stretch by a huge
    margin; the clusters are the ones of a lift without growth, the box ends wider and taller by
    box_growth D, and the growths are counted in lift_state.json."""
    lift_mod = importlib.import_module("tanglenet.dem.lift")  # tanglenet.dem.lift is the function tn.dem.lift
    from tanglenet.dem.lift import lift_clusters

    ref = lift_clusters(_copy_run(spread_run, tmp_path / "ref"), progress=False)
    grow = lift_mod._Lift._grow_box

    def grow_once(self, spheres):
        if self.box_growths or getattr(self, "_grown", False):
            return grow(self, spheres)
        self._box_margin, self._grown = 1.0e4, True     # every face is "near", once
        try:
            return grow(self, spheres)
        finally:
            del self._box_margin

    monkeypatch.setattr(lift_mod._Lift, "_grow_box", grow_once)
    grown = lift_clusters(_copy_run(spread_run, tmp_path / "grown"), progress=False)
    assert _members(grown) == _members(ref)
    state = json.loads((grown.out / "lift_state.json").read_text())
    assert state["box_growths"] > 0
    manifest = json.loads((spread_run / "manifest.json").read_text())["layout"]
    lo, hi = np.array(state["box"][0]), np.array(state["box"][1])
    g = 10.0 * 8.8   # box_growth D
    np.testing.assert_allclose(lo[:2], np.array(manifest["box_lo"][:2]) - g)
    np.testing.assert_allclose(hi, np.array(manifest["box_hi"]) + g)
    assert lo[2] == manifest["box_lo"][2]
    with pytest.raises(ValueError, match="box_growth"):
        LiftConfig(box_growth=0.0)


@pytest.mark.dem
def test_a_particle_that_falls_out_is_recorded_alone(spread_run, tmp_path, monkeypatch):
    """A particle that leaves the container over the rim falls past the floor with nothing to stop
    it (a real run lost atoms through the box bottom this way): once it is entirely below the floor
    it is deleted and recorded as a cluster of one (``spilled``), and the lift goes on; sizes still
    sum to N.  Staged here by moving a floor particle below the floor after the relax."""
    lift_mod = importlib.import_module("tanglenet.dem.lift")  # tanglenet.dem.lift is the function tn.dem.lift
    from tanglenet.dem.lift import lift_clusters

    relax = lift_mod._Lift._relax
    thrown = []

    def relax_then_throw(self):
        steps = relax(self)
        mols, sph = self.run.sphere_array()
        tops = sph[..., 2].max(axis=1)
        low = int(np.argmin(tops))
        thrown.append(int(mols[low]))
        self.run.cmds([f"group out molecule {thrown[0]}",
                       f"displace_atoms out move 0 0 {float(self.zf - tops[low] - 2.0)!r} units box",
                       "group out delete"])
        self.run._pre = True
        return steps

    monkeypatch.setattr(lift_mod._Lift, "_relax", relax_then_throw)
    res = lift_clusters(_copy_run(spread_run, tmp_path / "spill"), progress=False)
    sizes = res.summary["cluster_sizes"]
    assert sum(sizes) == 5 and res.summary["num_spilled"] == 1
    spilled = res.clusters[res.clusters.spilled.astype(bool)]
    assert len(spilled) == 1 and spilled["size"].iloc[0] == 1 and spilled.hook_mol.iloc[0] == thrown[0]
    assert spilled.steps.iloc[0] == 0 and spilled.num_frozen.iloc[0] == 0 and not res.clusters.isna().any().any()
    assert not res.clusters.spilled.astype(bool).iloc[-1]
    assert sorted(pd.read_parquet(res.out / "members.parquet").particle) == list(range(5))


@pytest.mark.dem
def test_cli_dem_lift_json_and_bad_input(tmp_path, capsys):
    """`tanglenet dem lift DIR --json` on a linked pair: cluster_sizes in lift order, S1, chi and the
    lifted mean degree; a speed <= 0, a bad wall shell, a run that was never shaken and a corrupted
    restart are clear errors (exit 2) that leave the shaken run as it was."""
    _lammps()
    from tanglenet.cli.main import main

    run = _settled_pair(tmp_path, True)
    state_before = (run / "state.json").read_bytes()
    for bad, message in ((["--speed", "0"], "speed must be finite and > 0, got 0.0"),
                         (["--speed", "-1"], "speed must be finite and > 0, got -1.0"),
                         (["--wall-shell", "0.5"], "wall_shell must be None or a finite number"),
                         (["--max-rise", "0"], "max_rise must be finite and > 0, got 0.0")):
        assert main(["dem", "lift", str(run), "--no-progress", *bad]) == 2
        assert message in capsys.readouterr().err
    assert (run / "state.json").read_bytes() == state_before
    good = _copy_run(run, tmp_path / "good")
    assert main(["dem", "lift", str(good), "--no-progress", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["cluster_sizes"] == [2] and d["S1"] == 1.0 and d["chi"] == 0.0 and d["mean_degree"] == 1.0
    assert d["mode"] == "plain" and d["in_container"]["mean_degree"] == 1.0 and d["num_spilled"] == 0
    # corrupted restart of the snapshot: an error naming LAMMPS' complaint; the run folder is kept
    broken = _copy_run(run, tmp_path / "broken")
    snap = json.loads((broken / "state.json").read_text())["snapshots"][-1]["restart"]
    (broken / snap).write_bytes(b"not a restart")
    assert main(["dem", "lift", str(broken), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "tanglenet: error:" in err and "read_restart" in err, err
    assert (broken / "state.json").exists() and (broken / snap).read_bytes() == b"not a restart"
    (tmp_path / "empty").mkdir()
    assert main(["dem", "lift", str(tmp_path / "empty"), "--no-progress"]) == 2
    assert "manifest" in capsys.readouterr().err
    # a run that stopped before shaking (settled, no snapshot yet): refused, its state kept
    unshaken = _copy_run(run, tmp_path / "unshaken")
    state = json.loads((unshaken / "state.json").read_text())
    state["snapshots"] = []
    (unshaken / "state.json").write_text(json.dumps(state))
    before = (unshaken / "state.json").read_bytes()
    assert main(["dem", "lift", str(unshaken), "--no-progress"]) == 2
    assert "holds no shaken run (no snapshot in state.json)" in capsys.readouterr().err
    assert (unshaken / "state.json").read_bytes() == before and not list(unshaken.glob("lift_*"))


def test_near_wall_region_geometry():
    """The near-wall region is the funnel shrunk by wall_shell along its normals: floor raised by
    it, side moved in by it (radius less wall_shell / cos(alpha)); a shell that does not fit is an
    error naming it; without a shell only the fix group changes."""
    import math

    from test_dem import SMALL

    from tanglenet.dem import DemConfig
    from tanglenet.dem.inputs import build_layout, interaction_commands, near_wall_commands

    cfg = DemConfig(**SMALL)
    lay = build_layout(cfg)
    f = lay.funnel
    cmds = near_wall_commands(interaction_commands(cfg, lay), lay, 2.0)
    region = [c for c in cmds if c.startswith("region near_wall")][0].split()
    a = math.radians(f.half_angle)
    rlo, rhi, zlo, zhi = map(float, region[6:10])
    assert rlo == pytest.approx(f.bottom_radius + 2.0 * math.tan(a) - 2.0 / math.cos(a))
    assert rhi == pytest.approx(f.top_radius - 2.0 / math.cos(a))
    assert (zlo, zhi) == (2.0, pytest.approx(f.height)) and "side out" in " ".join(region)
    # a point 2 d from the side wall, perpendicular to it, lies on the shrunk cone
    z = 7.0
    assert f.radius_at(z) - 2.0 / math.cos(a) == pytest.approx(rlo + (rhi - rlo) * (z - zlo) / (zhi - zlo))
    assert sum(c.startswith("fix wall walled ") for c in cmds) == 1
    assert not any(c.startswith("fix wall all") for c in cmds)
    plain = near_wall_commands(interaction_commands(cfg, lay), lay, None)
    assert not any(c.startswith("region near_wall") for c in plain) and "group walled union all" in plain
    with pytest.raises(ValueError, match=r"wall_shell = 30.0 d does not fit in the funnel"):
        near_wall_commands(interaction_commands(cfg, lay), lay, 30.0)


def test_cli_warns_when_frozen_particles_were_pushed_hard(tmp_path, capsys, monkeypatch):
    """The efficient lift's text output warns when a frozen particle was pushed by more than one
    particle weight before its thaw (the freeze distance was too small), and not otherwise."""
    from tanglenet.cli import dem_cmd
    from tanglenet.cli.main import main
    lift_mod = importlib.import_module("tanglenet.dem.lift")  # tanglenet.dem.lift is the function tn.dem.lift

    summary = {"t": 0.0, "n": 2, "cluster_sizes": [1, 1], "S1": 0.5, "S2": 0.5, "chi": 0.5, "mean_degree": 0.0,
               "num_links": 0, "in_container": {"S1": 1.0, "chi": 0.0, "mean_degree": 1.0}, "num_frozen": 3,
               "num_unfreezes": 1, "freeze_breaches": 0, "thaw_force_max": 0.0, "num_spilled": 0}
    monkeypatch.setattr(dem_cmd, "_lammps_or_fail", lambda: None)
    for push, warned in ((0.4, False), (5.0, True)):
        fake = lift_mod.LiftResult(out=tmp_path, clusters=pd.DataFrame(), summary=dict(summary, thaw_force_max=push))
        monkeypatch.setattr(dem_cmd, "lift_clusters", lambda *a, **k: fake)
        assert main(["dem", "lift", str(tmp_path), "--efficient", "--no-progress"]) == 0
        out = capsys.readouterr()
        assert "largest force change at a thaw" in out.out
        assert ("warning: a frozen particle was pushed by 5 particle weights" in out.err) == warned
