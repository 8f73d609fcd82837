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
