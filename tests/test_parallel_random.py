"""Block-spawned random streams: the same numbers for any thread count."""

import numpy as np
import pytest

from tanglenet.parallel_random import block_random, block_unit_vectors


@pytest.mark.parametrize("n", [1, 1000, 200_003])
def test_same_values_for_any_thread_count(n):
    ref = block_random(n, 3, entropy=42, spawn_key=(7,), block_size=4096, threads=1)
    for threads in (2, 3, 8):
        assert np.array_equal(block_random(n, 3, entropy=42, spawn_key=(7,), block_size=4096, threads=threads), ref)
    assert ref.shape == (n, 3) and 0.0 <= ref.min() and ref.max() < 1.0


def test_blocks_are_their_own_spawned_streams():
    a = block_random(10, 2, entropy=5, block_size=4, threads=2)
    b2 = np.random.Generator(np.random.PCG64(np.random.SeedSequence(5, spawn_key=(2,)))).random((2, 2))
    assert np.array_equal(a[8:10], b2)
    assert not np.array_equal(block_random(10, 2, entropy=6, block_size=4), a)   # the entropy matters


def test_uniform_statistics_and_unit_vectors():
    """Mean 1/2 and variance 1/12 within 5 standard errors; unit vectors of norm 1 and mean ~0."""
    n = 300_000
    u = block_random(n, 1, entropy=1, threads=2).ravel()
    assert abs(u.mean() - 0.5) < 5 * np.sqrt(1 / 12 / n)
    assert abs(u.var() - 1 / 12) < 5 * np.sqrt(1 / 180 / n)
    v = block_unit_vectors(n, entropy=2, threads=2)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0)
    assert np.all(np.abs(v.mean(axis=0)) < 5 * np.sqrt(1 / 3 / n))


def test_bad_arguments():
    with pytest.raises(ValueError, match="block_size"):
        block_random(10, entropy=1, block_size=0)
    with pytest.raises(ValueError, match="n >= 0"):
        block_random(-1, entropy=1)


def _exact_cos_sin_2pi(v: float) -> tuple[float, float]:
    """cos and sin of 2 pi v for the double v, from 40-digit decimal arithmetic (Taylor series of the
    exact angle, pi to 50 digits): a reference independent of the platform's C library."""
    from decimal import Decimal, localcontext

    with localcontext() as ctx:
        ctx.prec = 40
        x = 2 * Decimal("3.14159265358979323846264338327950288419716939937510") * Decimal(v)
        c = s = Decimal(0)
        term = Decimal(1)   # x^k / k!
        for k in range(120):
            if k % 4 == 0:
                c += term
            elif k % 4 == 1:
                s += term
            elif k % 4 == 2:
                c -= term
            else:
                s -= term
            term = term * x / (k + 1)
        return float(c), float(s)


def test_sincos_2pi_against_the_exact_values():
    """cos and sin of 2 pi v by :func:`sincos_2pi` within 2e-16 of the exact values (a 40-digit decimal
    reference), exact at the quarter turns, and the sign pattern of each quarter right next to its
    ends; the C library's cos(2 pi v) is off by up to 4.4e-16 there (the rounded angle)."""
    from tanglenet.parallel_random import sincos_2pi

    assert sincos_2pi(0.0) == (1.0, 0.0)
    assert sincos_2pi(0.25) == (0.0, 1.0)
    assert sincos_2pi(0.5) == (-1.0, -0.0)
    assert sincos_2pi(0.75) == (-0.0, -1.0)
    assert sincos_2pi(1.0) == (1.0, 0.0)
    eps = 2.0 ** -40
    for q, (sc, ss) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):   # signs inside quarter q
        for v in (q / 4 + eps, (q + 1) / 4 - eps, q / 4 + 0.125):
            c, s = sincos_2pi(v)
            assert np.sign(c) == sc and np.sign(s) == ss, (v, c, s)
    v = np.random.default_rng(4).random(3000)
    v[:8] = [1e-300, 0.125, 0.375, 0.625, 0.875, np.nextafter(0.25, 0.0), np.nextafter(0.5, 1.0),
             np.nextafter(1.0, 0.0)]
    got = np.array([sincos_2pi(float(x)) for x in v])
    ref = np.array([_exact_cos_sin_2pi(float(x)) for x in v])
    assert np.abs(got - ref).max() < 2e-16
    libm = np.column_stack([np.cos(2 * np.pi * v), np.sin(2 * np.pi * v)])
    assert np.abs(libm - ref).max() > 2e-16   # the reference tells the two apart
