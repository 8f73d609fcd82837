"""C-particle templates, the funnel, DEM parameters and ring frames: pure Python, no LAMMPS."""

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from tanglenet.dem.config import TIME_UNIT_S, DemConfig
from tanglenet.dem.container import Funnel, build_funnel, fill_height
from tanglenet.dem.inputs import build_layout, molecule_file_text
from tanglenet.dem.particles import PAPER_SPHERE_COUNTS, build_c_particle, default_num_spheres, ring_frames
from tanglenet.dem.run import in_container_network, lammps_seeds, validate_placements
from tanglenet.geometry import fit_circle


@pytest.mark.parametrize("theta,m", sorted(PAPER_SPHERE_COUNTS.items()))
def test_paper_particles(theta, m):
    """The paper's ten particles (Methods): sphere count, touching neighbours, opening, circle R = D/2."""
    p = build_c_particle(theta)
    assert p.num_spheres == m == default_num_spheres(theta)
    x = p.positions
    gaps = np.linalg.norm(np.diff(x, axis=0), axis=1)
    np.testing.assert_allclose(gaps, gaps[0], rtol=1e-12)           # evenly spaced along the arc
    assert abs(gaps[0] - 1.0) < 0.005                                 # touching (gap < 0.5 % d)
    assert np.all(np.linalg.norm(x[:, None] - x[None], axis=2)[~np.eye(m, dtype=bool)] > 0.999)  # no overlaps
    centre, normal, radius = fit_circle(x)
    assert radius == pytest.approx(4.4, abs=1e-9)                     # D/2 with D = 8.8 d
    np.testing.assert_allclose(centre, 0.0, atol=1e-9)
    assert abs(abs(normal[2]) - 1.0) < 1e-12                          # normal perpendicular to the arc plane
    assert np.allclose(x[:, 2], 0.0)
    # opening: angle between the end spheres' centres minus one pitch = theta
    a0, a1 = np.arctan2(x[0, 1], x[0, 0]), np.arctan2(x[-1, 1], x[-1, 0])
    gap_angle = (np.degrees(a0 - a1)) % 360.0
    assert gap_angle - np.degrees(p.pitch) == pytest.approx(theta, abs=1e-9)


@pytest.mark.parametrize("bad", [0, 180, -5, 200, float("nan")])
def test_theta_outside_range(bad):
    with pytest.raises(ValueError, match="theta"):
        build_c_particle(bad)
    with pytest.raises(ValueError, match="theta"):
        DemConfig(theta=bad)


@pytest.mark.parametrize("theta,m", [(72, 10), (72, 30), (20, 2), (20, 25.5)])
def test_sphere_count_that_does_not_close_the_arc(theta, m):
    with pytest.raises(ValueError, match="spheres"):
        build_c_particle(theta, m)


def test_off_table_angle_gets_touching_count():
    p = build_c_particle(85.0)
    assert abs(p.neighbour_distance - 1.0) < 0.02


def test_ring_frames_of_rotated_particles():
    """Centre and normal from first/middle/last sphere follow any rigid motion of the template."""
    p = build_c_particle(46)
    rots = Rotation.random(20, random_state=np.random.default_rng(5))
    shifts = np.random.default_rng(6).normal(size=(20, 3)) * 30
    x = np.einsum("nij,mj->nmi", rots.as_matrix(), p.positions) + shifts[:, None]
    c, n = ring_frames(x, p)
    np.testing.assert_allclose(c, shifts, atol=1e-9)
    np.testing.assert_allclose(n, rots.apply([0, 0, 1]), atol=1e-9)


def test_hand_placed_linked_and_unlinked_pairs():
    """Two C-particles threaded through each other's ring are Hopf-linked; side by side they are not."""
    p = build_c_particle(20)
    r = p.ring_radius
    # A: the template itself (ring centre at the origin, normal +z); B: ring in the xz plane, its centre on A's rim at (R, 0, 0)
    rb = Rotation.from_euler("x", 90, degrees=True)
    b = rb.apply(p.positions) + [r, 0, 0]
    c, n = ring_frames(np.stack([p.positions, b]), p)
    assert in_container_network(c, n, ring_radius=r).tolist() == [[0, 1]]
    # unlinked: the same B moved beyond A's rim
    b2 = rb.apply(p.positions) + [2.5 * r, 0, 0]
    c, n = ring_frames(np.stack([p.positions, b2]), p)
    assert len(in_container_network(c, n, ring_radius=r)) == 0


def test_funnel_volume_and_fill_height():
    f = Funnel(34.0, 30.0, 60.0)
    z = 25.0
    assert fill_height(f, float(f.volume_below(z))) == pytest.approx(z)
    assert f.top_radius == pytest.approx(17 + 60 * np.tan(np.radians(30)))
    cyl = Funnel(10.0, 0.0, 10.0)
    assert cyl.volume_below(4.0) == pytest.approx(np.pi * 25 * 4)
    pts = np.array([[0, 0, 1.0], [0, 0, -0.1], [30, 0, 1.0], [17.3, 0, 1.0]])
    assert f.contains(pts, margin=0.5).tolist() == [True, False, False, False]


def test_container_bad_input():
    with pytest.raises(ValueError, match="do not fit"):
        build_funnel(bottom_diameter=34, half_angle=30, height=10, min_top_diameter=40, fill_volume=1e6)
    with pytest.raises(ValueError, match="half_angle"):
        build_funnel(bottom_diameter=34, half_angle=85, height=None, min_top_diameter=40, fill_volume=1e3)
    with pytest.raises(ValueError, match="do not fit"):
        build_layout(DemConfig(n=500, container_height=15.0))


def test_layout_pour_cylinder():
    """Pour cylinder of diameter 9 D holding N particles at volume fraction 0.05, above the funnel."""
    cfg = DemConfig(theta=20, n=500)
    lay = build_layout(cfg)
    vol = np.pi * lay.pour_radius ** 2 * (lay.pour_zhi - lay.pour_zlo)
    assert 500 * lay.template.sphere_volume / vol == pytest.approx(0.05)
    assert 2 * lay.pour_radius == pytest.approx(9 * 8.8)
    assert lay.pour_zlo > lay.funnel.height
    assert 2 * lay.funnel.top_radius >= 2 * lay.pour_radius - 1e-9
    text = molecule_file_text(lay.template)
    assert "26 atoms" in text and "Diameters" in text and "Masses" in text


def test_shaking_parameters_are_consistent():
    """A = 0.172 D at 20 Hz gives 2.44 g (the paper's "2.5 g", within 2.5 %); tau = sqrt(d/g)."""
    cfg = DemConfig()
    assert TIME_UNIT_S == pytest.approx(0.010096, rel=1e-4)
    assert cfg.amplitude == pytest.approx(1.5136)
    assert cfg.peak_acceleration_g == pytest.approx(2.44, abs=0.01)
    assert abs(cfg.peak_acceleration_g / 2.5 - 1) < 0.03
    alt = DemConfig(frequency_hz=None, peak_acceleration=2.5)
    assert alt.frequency == pytest.approx(20.26, abs=0.01)
    assert alt.peak_acceleration_g == pytest.approx(2.5)
    assert cfg.steps_for(1.0) == round(1 / TIME_UNIT_S / cfg.timestep)


@pytest.mark.parametrize("changes,match", [
    ({"n": 0}, "n"), ({"times": ()}, "times"), ({"times": (-1.0,)}, "times"), ({"restitution": 0}, "restitution"),
    ({"timestep": 0.01}, "timestep"), ({"frequency_hz": None}, "exactly one"), ({"friction": -0.1}, "friction"),
])
def test_config_bad_input(changes, match):
    with pytest.raises(ValueError, match=match):
        DemConfig(**changes)
    with pytest.raises(ValueError, match="unknown"):
        DemConfig.from_dict({"thetaa": 3})


def test_lammps_seeds_trace_back_to_entropy():
    a = lammps_seeds(123, (0, 1))
    assert a == lammps_seeds(123, (0, 1)) and a != lammps_seeds(123, (0, 2)) and a != lammps_seeds(124, (0, 1))
    assert all(1 <= s <= 900_000_000 for s in a)


def test_placements_validation():
    assert len(validate_placements([((0, 0, 1), (0, 0, 1), 0)], 1)) == 1
    with pytest.raises(ValueError, match="placements for n"):
        validate_placements([((0, 0, 1), (0, 0, 1), 0)], 2)
    with pytest.raises(ValueError, match="axis"):
        validate_placements([((0, 0, 1), (0, 0, 0), 10)], 1)


def test_dem_figures(tmp_path):
    pytest.importorskip("matplotlib")
    from tanglenet.plotting.dem import dem_panel, lifted_vs_in_container

    obs = [pd.DataFrame({"t": [0.0, 1.0, 2.0], "S1": [0.1, 0.3 + d, 0.6], "chi": [2.0, 5.0, 1.0 + d],
                         "mean_degree": [1.0, 1.5, 2.0 + d]}) for d in (0.0, 0.1)]
    fig = dem_panel({"theta = 20": obs, "one run": obs[0]}, tmp_path / "dem")
    assert (tmp_path / "dem.png").exists() and len(fig.axes) == 3
    ax = lifted_vs_in_container({"a": [{"S1": 0.5, "in_container": {"S1": 0.9}}]})
    assert ax.get_xlabel().startswith("in-container")


def test_dem_figures_take_tables_and_results_read_the_folders(tmp_path):
    """plotting/ reads no run folder (issue 15): a folder is refused, tanglenet.dem.results reads it."""
    pytest.importorskip("matplotlib")
    from tanglenet.dem.results import observables_tables
    from tanglenet.plotting.dem import observable_vs_time

    obs = pd.DataFrame({"t": [0.0, 1.0], "S1": [0.1, 0.4], "chi": [2.0, 3.0], "mean_degree": [1.0, 1.2]})
    for r in ("r0", "r1"):
        (tmp_path / r).mkdir()
        obs.assign(S1=obs["S1"] + (r == "r1") * 0.2).to_csv(tmp_path / r / "observables.csv", index=False)
    with pytest.raises(TypeError, match="observables tables"):
        observable_vs_time({"a": [tmp_path / "r0"]}, "S1")
    tables = observables_tables({"a": [tmp_path / "r0", tmp_path / "r1"], "b": obs})
    assert tables["b"] is obs and len(tables["a"]) == 2
    np.testing.assert_allclose([t["S1"].to_numpy() for t in tables["a"]], [[0.1, 0.4], [0.3, 0.6]])
    line = observable_vs_time(tables, "S1").get_lines()[0]  # mean of the two replicas
    np.testing.assert_allclose(line.get_ydata(), [0.2, 0.5])
