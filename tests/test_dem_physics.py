"""The default DEM input against the first wave's, at reduced size (slow, ~10-15 min on 2 cores).

Input A: ``DemConfig.paper_stiff()`` (pair_style granular, k_n = 2e5 m g/d, dt = 5e-4 tau,
create_atoms pour); input B: the default (k_n = 2e4 m g/d, dt = 1.5e-3 tau, sequential pour).
Four seeds of N = 100 at theta = 20 and 112 deg, each poured, settled and shaken 0.3 s; at
t = 0, 0.15, 0.3 s the packing heights (mean, 95th percentile), the shaken kinetic energy, <k>
and S1 are compared by Welch's test with a Bonferroni threshold (a 5 % family-wise false alarm
rate when the inputs agree: :mod:`tanglenet.dem.validation`).  The N = 500 comparison at
t = 0, 0.5, 1 s (docs/dem.md) is ``python -m tanglenet.dem.validation --n 500``.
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


def test_default_input_agrees_with_the_first_wave_input(tmp_path):
    common = dict(n=100, times=(0.0, 0.15, 0.3), observables=None, dump=False)
    rows_a, rows_b = run_pairs(DemConfig.paper_stiff(**common), DemConfig(**common), (20.0, 112.0), 4, tmp_path,
                               jobs=2, entropy=20261218)
    table = comparison_table(rows_a, rows_b)
    verdict = compare_inputs(table)
    print(table.to_string())
    print(verdict)
    assert verdict["comparisons"] == 2 * (3 * 4 + 2)   # 2 angles x (3 times x 4 quantities + KE at 2 times)
    assert verdict["agree"], verdict["worst"]
    # the softer spring's overlaps stay small
    assert rows_b.overlap_max.max() < 0.05 and rows_b.overlap_mean.max() < 0.01
