"""tanglenet.stats: error propagation of S2/S1 against a Monte Carlo of the same ratio."""

import numpy as np
import pytest

from tanglenet.stats import ratio_with_error


@pytest.mark.parametrize("a, sa, b, sb", [(1.0, 0.01, 2.0, 0.02), (-0.3, 0.005, 0.8, 0.004), (0.0, 0.01, -0.5, 0.01)])
def test_ratio_error_matches_monte_carlo_and_is_never_negative(a, sa, b, sb):
    # small relative errors: first-order propagation is exact to ~1 %; 10^6 draws, seed fixed
    rng = np.random.default_rng(20261217)
    x = rng.normal(a, sa, 1_000_000) / rng.normal(b, sb, 1_000_000)
    r, err = ratio_with_error(a, sa, b, sb)
    assert r == pytest.approx(a / b)
    assert err >= 0
    assert err == pytest.approx(np.std(x), rel=0.02)


def test_ratio_error_of_arrays_with_a_zero_numerator():
    r, err = ratio_with_error(np.array([0.0, 0.2]), np.array([0.01, 0.01]), np.array([0.5, 0.5]), np.array([0.01, 0.01]))
    assert np.all(np.isfinite(err)) and err[0] == pytest.approx(0.02)
