"""Saved seeds give the same configurations, sweeps and tables as before the one-draw refactor.

tests/data/golden_draws.json holds digests (sha256 of the arrays, or the rows themselves) computed
with the code of commit c11fcf5, where models, sweep, spanning and the sweep store each drew the
objects themselves.  Since then one function draws them (:func:`tanglenet.models.draw_configuration`);
these must not change by a single bit for the same seed.

One deliberate change since: in session 13 (issue 21) the cos and sin of the normals' azimuth became
:func:`tanglenet.parallel_random.sincos_2pi` (IEEE arithmetic, the same bits on every platform)
instead of the C library's, so the seeded normals of rings and disks differ from c11fcf5's in their
last bits.  Their links and centres are pinned to c11fcf5's digests still (``sample/*/links``: the
same edges), their normals to session 13's (``sample/*/normals``), and
:func:`test_normals_are_the_c_library_ones_to_the_last_bits` bounds how far they moved.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from tanglenet.ensembles import NZSpec, _nz_sample, run_trial
from tanglenet.fss import excluded_volume_mc
from tanglenet.models import sample
from tanglenet.spanning import spanning_sweep
from tanglenet.sweep import sample_sweep

GOLDEN = json.loads((Path(__file__).parent / "data" / "golden_draws.json").read_text())


def _digest(*arrays) -> str:
    m = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        m.update(str(a.dtype).encode())
        m.update(a.tobytes())
    return m.hexdigest()[:16]


@pytest.mark.parametrize("model,n,eta,periodic", [("ring", 3000, 2.1, False), ("sphere", 2000, 2.7, True),
                                                  ("disk", 2500, 2.3, False), ("er", 1000, 2.0, False)])
def test_sample_draws_the_saved_configuration_and_links(model, n, eta, periodic):
    s = sample(model, n, eta, periodic=periodic, rng=np.random.SeedSequence(20261213, spawn_key=(1,)))
    e = s.edges[np.lexsort((s.edges[:, 1], s.edges[:, 0]))]
    if s.normals is None:
        assert _digest(e, *[a for a in (s.positions,) if a is not None]) == GOLDEN[f"sample/{model}"]
    else:
        assert _digest(e, s.positions) == GOLDEN[f"sample/{model}/links"]  # c11fcf5's edges and centres
        assert _digest(s.normals) == GOLDEN[f"sample/{model}/normals"]     # session 13's normals


def test_normals_are_the_c_library_ones_to_the_last_bits():
    """The seeded normals against those of the C library's cos and sin from the same uniforms (the
    draw before session 13): within 8e-16 per component (the old angle 2 pi u alone was rounded by up to
    4.4e-16), most of them differing, and all of unit length to 4e-16."""
    from tanglenet.geometry import random_unit_vectors

    u = np.random.default_rng(20261213).random((200_000, 2))
    new = random_unit_vectors(len(u), rng=np.random.default_rng(20261213))
    cos_t = 2.0 * u[:, 0] - 1.0
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    phi = 2.0 * np.pi * u[:, 1]
    old = np.column_stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t])
    assert np.array_equal(new[:, 2], old[:, 2])
    assert np.abs(new - old).max() < 8e-16
    assert 0.2 < np.mean(new[:, :2] != old[:, :2]) < 0.9
    assert np.abs(np.linalg.norm(new, axis=1) - 1.0).max() < 4e-16


@pytest.mark.parametrize("model,periodic", [("ring", True), ("sphere", False), ("disk", True)])
def test_single_pass_sweep_gives_the_saved_curves(model, periodic):
    sw = sample_sweep(model, 4000, periodic=periodic, rng=np.random.SeedSequence(7, spawn_key=(2,)))
    got = _digest(sw.largest, sw.second, sw.sum_squares, sw.num_links) + json.dumps(sw.first_wrap, sort_keys=True)
    assert got == GOLDEN[f"sweep/{model}"]


@pytest.mark.parametrize("model", ["ring", "sphere", "disk"])
def test_spanning_store_and_trial_rows_are_the_saved_ones(model):
    assert json.dumps(spanning_sweep(model, 3000, max_density=3.0, rng=np.random.SeedSequence(5)),
                      sort_keys=True) == GOLDEN[f"span/{model}"]
    row, _ = run_trial((model, True, 1500, 2.2), 3, 4, 99, observables=("clustering",))
    row = {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in row.items()}
    assert json.dumps(row, sort_keys=True) == GOLDEN[f"trial/{model}"]
    spec = NZSpec(model=model, ns=(800, 1600), samples=2, periodic=False, densities=(1.0, 2.0, 2.5))
    curves, info = _nz_sample(spec, 1, 1, 4242)
    info.pop("seconds")
    got = _digest(curves.drop(columns=["ensemble"]).to_numpy(np.float64)) + json.dumps(info, sort_keys=True,
                                                                                     default=float)
    assert got == GOLDEN[f"nz/{model}"]
    assert repr(excluded_volume_mc(model, samples=20000, rng=3)["excluded_volume"]) == GOLDEN[f"vex/{model}"]
