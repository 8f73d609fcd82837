"""The Examples sections of the public API run as doctests (part of the default suite, so CI runs them)."""

import doctest
import importlib

import pytest

MODULES = ["tanglenet.models", "tanglenet.sweep", "tanglenet.fss", "tanglenet.stats", "tanglenet.shapes",
           "tanglenet.observables"]


@pytest.mark.parametrize("name", MODULES)
def test_examples_in_docstrings_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
    assert result.attempted > 0
