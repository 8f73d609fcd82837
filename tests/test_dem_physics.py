"""Threads are speed only: the default DEM input on 1 and on 2 OpenMP threads agree (slow, ~10 min).

Another thread count is another trajectory (force sums in another order, amplified by the
chaotic dynamics), so the check is statistical: four seeds of N = 100 at theta = 20 and 112 deg,
each poured, settled and shaken 0.3 s, once on one thread and once with ``accelerator = "omp",
threads = 2`` (``fix rigid/small/omp``); at t = 0, 0.15, 0.3 s the packing heights (mean, 95th
percentile), the shaken kinetic energy, <k> and S1 are compared by Welch's test with a Bonferroni
threshold and a binomial check of how many comparisons fall below p = 0.05
(:mod:`tanglenet.dem.validation`).  The comparisons of contact stiffness, time step and pour at
N = 500 (docs/dem.md, "Speed") are ``python -m tanglenet.dem.validation --n 500 ...``.
"""

import pytest

from tanglenet.dem.engine import LammpsMissing, import_lammps

try:
    import_lammps()
except LammpsMissing as exc:  # pragma: no cover
    pytest.skip(f"LAMMPS is not installed ({exc})", allow_module_level=True)

from tanglenet.dem import DemConfig  # noqa: E402
from tanglenet.dem.validation import compare_inputs, comparison_table, run_pairs  # noqa: E402

pytestmark = [pytest.mark.dem, pytest.mark.slow]


def test_two_threads_give_the_same_packings_statistically(tmp_path):
    common = dict(n=100, times=(0.0, 0.15, 0.3), observables=None, dump=False)
    rows_a, rows_b = run_pairs(DemConfig(**common), DemConfig(**common, accelerator="omp", threads=2),
                               (20.0, 112.0), 4, tmp_path, jobs=1, entropy=20261218)
    table = comparison_table(rows_a, rows_b)
    verdict = compare_inputs(table)
    print(table.to_string())
    print(verdict)
    assert verdict["comparisons"] == 2 * (3 * 4 + 2)   # 2 angles x (3 times x 4 quantities + KE at 2 times)
    assert verdict["agree"], verdict["worst"]
