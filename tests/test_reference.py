"""The table of paper and literature values (tanglenet.reference) is the only place they are written."""

import ast
import math
from pathlib import Path

import pytest

from tanglenet import reference
from tanglenet.fss import EXPONENTS_3D, LITERATURE

SRC = Path(reference.__file__).parent

#: Literals that are paper or literature values: no module but reference.py may write them.
REFERENCE_LITERALS = {2.11, 0.41, 1.80, 2.64, 2.19, 2.15, 2.74, 2.27, 0.876, 0.418, 1.793, 2.189, 2.7351, 0.9614,
                      2.1072, 2.302}


def test_every_reference_has_a_kind_and_a_source():
    for key, ref in reference.REFERENCES.items():
        assert ref.kind in ("paper", "literature", "exact", "measured"), key
        assert key.split(".")[0] in ("paper", "lit", "exact", "measured"), key
        assert ref.source.strip(), key
        assert math.isfinite(ref.value), key
        assert ref.error is None or ref.error >= 0, key


def test_derived_tables_are_the_reference_values():
    assert EXPONENTS_3D["nu_bar"] == 3 * reference.value("lit.nu")
    assert LITERATURE["sphere"]["eta_c"] == reference.value("lit.eta_c_sphere")
    assert LITERATURE["disk"]["eta_c"] == pytest.approx(0.9614 * 0.75 * math.pi)
    assert reference.PAPER_EXPONENTS == {"beta": 0.41, "gamma": 1.80, "nu_bar": 2.64}
    rows = reference.report_references()
    assert rows["eta_c_ring"][0] == 2.11 and rows["eta_c_ring"][1] is None
    assert rows["C_k2_sphere"] == (None, 15 / 32, reference.REFERENCES["lit.C_k2_sphere"].source)


def test_unknown_key_names_the_known_ones():
    with pytest.raises(KeyError, match="paper.eta_c_ring"):
        reference.value("paper.nonsense")


def _float_literals(path: Path):
    """Float constants of a module, except axis limits (``ax.set_xlim(1.8, 2.5)`` is no reference)."""
    tree = ast.parse(path.read_text())
    limits = {id(c) for node in ast.walk(tree) if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr in ("set_xlim", "set_ylim") for c in ast.walk(node)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, float) and id(node) not in limits:
            yield node.lineno, node.value


def test_no_module_but_reference_writes_a_paper_or_literature_value():
    found = []
    for path in sorted(SRC.rglob("*.py")):
        if path.name == "reference.py":
            continue
        for line, v in _float_literals(path):
            if v in REFERENCE_LITERALS:
                found.append(f"{path.relative_to(SRC)}:{line} {v}")
    assert not found, "paper/literature values outside tanglenet.reference: " + ", ".join(found)
