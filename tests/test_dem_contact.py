"""The contact law: ``gran/hooke/history`` with our damping rates is ``pair_style granular``'s
Hooke law with ``damping coeff_restitution``, and both give the restitution the linear
spring-dashpot predicts (hand-built collisions, gravity off, a quarter of the default time
step; ~30 s)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tanglenet.dem.engine import LammpsMissing, import_lammps

try:
    import_lammps()
except LammpsMissing as exc:  # pragma: no cover - CI has the extra
    pytest.skip(f"LAMMPS is not installed ({exc})", allow_module_level=True)

from tanglenet.dem import DemConfig, build_c_particle  # noqa: E402
from tanglenet.dem.inputs import damping_rate  # noqa: E402
from tanglenet.dem.run import DemRun  # noqa: E402

pytestmark = pytest.mark.dem


def _restitution(zeta: float) -> float:
    """Exact restitution of a linear spring-dashpot contact with damping ratio zeta < 1 (the contact
    ends when the overlap returns to zero, half a damped period after it starts)."""
    return math.exp(-math.pi * zeta / math.sqrt(1 - zeta * zeta))


def _damp(e: float) -> float:
    """LAMMPS's coeff_restitution prefactor for the Hooke law: eta_n = damp sqrt(m_eff k_n)."""
    return -2 * math.log(e) / math.sqrt(math.pi ** 2 + math.log(e) ** 2)


def test_damping_rate_gives_the_restitution_of_one_contact():
    """gamma_n from :func:`damping_rate` in m_eff x'' = -k x - m_eff gamma_n x': zeta =
    gamma_n / (2 sqrt(k/m_eff)) must give back e for every mass."""
    for e in (0.2, 0.5, 0.9):
        cfg = DemConfig(restitution=e)
        for m_eff in (0.5, 13.0, 26.0):
            zeta = damping_rate(cfg, m_eff) / (2 * math.sqrt(cfg.stiffness / m_eff))
            assert _restitution(zeta) == pytest.approx(e, rel=1e-12)


#: a quarter of the default time step: at the default 5e-4 tau the restitution of the two-contact
#: collision below comes out 0.344 instead of 0.366 (6 % low; 0.3646 at dt/4, measured), i.e. the
#: default step resolves single collisions only to a few per cent (docs/dem.md)
DT = DemConfig().timestep / 4


def _placed(theta, placements, tmp_path, style, name):
    """A DemRun with hand-placed particles, gravity off, not yet stepped."""
    cfg = DemConfig(theta=theta, n=len(placements), seed=1, times=(0.0,), bottom_diameter=60.0,
                    pour_diameter_D=3.0, observables=None, contact_style=style, dump=False, timestep=DT)
    run = DemRun(cfg, tmp_path / f"{name}_{style.replace('/', '_')}", progress=False, resume=False,
                 placements=placements)
    run._check_folder()
    run._start_lammps()
    run._new_run()
    run.cmd("unfix grav")
    return run


def _body_velocities(run) -> np.ndarray:
    _, mol, _, _, v = run.gather("v")
    return np.array([v[mol == m].mean(axis=0) for m in np.unique(mol)])


def _collide(run, velocities, steps: int) -> np.ndarray:
    for k, v in enumerate(velocities, start=1):
        run.cmds([f"group g{k} molecule {k}", f"velocity g{k} set {v[0]!r} {v[1]!r} {v[2]!r}"])
    run._pre = True
    run.run_steps(steps)
    out = _body_velocities(run)
    run.close()
    return out


def test_pair_collision_same_in_both_styles_and_as_predicted(tmp_path):
    """Two flat theta = 20 deg C-particles, openings facing away, meet head-on at +-0.5 d/tau: two
    sphere pairs touch symmetrically (no torque), so the relative motion is a linear spring-dashpot
    of stiffness 2 k_n, damping 2 eta_n (eta_n = damp sqrt(M/2 k_n)) and reduced mass M/2: zeta =
    damp / sqrt(2), e = 0.366 for the paper's 0.5.  Both contact styles must give it, and the same
    velocities to 1e-9."""
    tpl = build_c_particle(20.0)
    com_b = tpl.centre_of_mass  # (the ring centre is the body-frame origin)
    z = 10.0
    flip = Rotation.from_rotvec([0, 0, math.pi])
    xb = 2 * tpl.ring_radius * math.cos(math.radians(180 - 173.4615)) + 1.25
    placements = [(tuple(np.array([0.0, 0.0, z]) + flip.apply(com_b)), (0.0, 0.0, 1.0), 180.0),
                  (tuple(np.array([xb, 0.0, z]) + com_b), (0.0, 0.0, 1.0), 0.0)]
    res = {}
    for style in ("granular", "hooke/history"):
        run = _placed(20.0, placements, tmp_path, style, "pair")
        res[style] = _collide(run, [(0.5, 0.0, 0.0), (-0.5, 0.0, 0.0)], int(0.4 / DT))
    a, b = res["granular"], res["hooke/history"]
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    e = (a[1, 0] - a[0, 0]) / 1.0
    # at dt/4 measured 0.3646 against 0.3660
    assert e == pytest.approx(_restitution(_damp(0.5) / math.sqrt(2)), rel=1e-2)
    assert abs(a[:, 1:]).max() < 1e-9  # head-on: nothing sideways


def test_wall_collision_same_in_both_styles_and_as_predicted(tmp_path):
    """A theta = 33 deg C-particle (25 spheres: one sits exactly opposite the opening) stands
    upright, opening up, and falls on the floor at 1 d/tau: one sphere touches, on the line through
    the centre of mass (no torque), so the bounce is the single-contact restitution e = 0.5 with
    m_eff = M.  Both styles must give it, and the same velocity to 1e-9."""
    tpl = build_c_particle(33.0)
    # body frame: opening on +x, normal +z.  Turn the opening to +z and the normal to +y.
    rot, _ = Rotation.align_vectors([[0, 0, 1], [0, 1, 0]], [[1, 0, 0], [0, 0, 1]])
    x = rot.apply(tpl.positions)
    bottom = x[:, 2].min()
    com = rot.apply(tpl.centre_of_mass)
    lift = 0.5 + 0.05 - bottom  # the lowest sphere 0.05 d above touching the floor
    rv = rot.as_rotvec()
    placement = [(tuple(com + np.array([0.0, 0.0, lift])), tuple(rv / np.linalg.norm(rv)),
                  float(np.degrees(np.linalg.norm(rv))))]
    res = {}
    for style in ("granular", "hooke/history"):
        run = _placed(33.0, placement, tmp_path, style, "wall")
        res[style] = _collide(run, [(0.0, 0.0, -1.0)], int(0.3 / DT))
    a, b = res["granular"], res["hooke/history"]
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    assert a[0, 2] == pytest.approx(0.5, rel=1e-2)
