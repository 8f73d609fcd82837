"""The Examples sections of the public API run as doctests (part of the default suite, so CI runs them)."""

import doctest
import importlib

import pytest

MODULES = ["tanglenet.models", "tanglenet.sweep", "tanglenet.fss", "tanglenet.stats", "tanglenet.shapes",
           "tanglenet.observables", "tanglenet.api", "tanglenet.view", "tanglenet.experiment.api",
           pytest.param("tanglenet.dem.api", marks=pytest.mark.dem)]  # the public API: every entry has an example


@pytest.mark.parametrize("name", MODULES)
def test_examples_in_docstrings_run(name):
    if name == "tanglenet.dem.api":
        engine = importlib.import_module("tanglenet.dem.engine")
        try:
            engine.import_lammps()
        except engine.LammpsMissing as exc:  # pragma: no cover - CI has the extra
            pytest.skip(f"LAMMPS is not installed ({exc})")
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
    assert result.attempted > 0
