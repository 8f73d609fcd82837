"""The Examples sections of the public API run as doctests (part of the default suite, so CI runs them).

Every public function (a function named in ``__all__``) of these modules also keeps a numpydoc
Parameters section, so the documentation does not drift back.
"""

import doctest
import importlib
import inspect
import re

import pytest

MODULES = ["tanglenet.models", "tanglenet.sweep", "tanglenet.fss", "tanglenet.stats", "tanglenet.shapes",
           "tanglenet.observables", "tanglenet.spanning", "tanglenet.ensembles", "tanglenet.experiment.evolution",
           "tanglenet.api", "tanglenet.view", "tanglenet.experiment.api",
           pytest.param("tanglenet.dem.api", marks=pytest.mark.dem)]  # the public API: every entry has an example

# tanglenet.shapes is left out of the Parameters check for now: register, get_shape and shape_names
# have one-line docstrings.
DOCUMENTED = ["tanglenet.models", "tanglenet.sweep", "tanglenet.fss", "tanglenet.stats", "tanglenet.observables",
              "tanglenet.spanning", "tanglenet.ensembles", "tanglenet.experiment.evolution"]

PARAMETERS = re.compile(r"^Parameters\n-{10,}$", re.MULTILINE)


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


@pytest.mark.parametrize("name", DOCUMENTED)
def test_public_functions_have_parameters_section(name):
    module = importlib.import_module(name)
    missing = [f for f in module.__all__
               if inspect.isfunction(getattr(module, f)) and not PARAMETERS.search(inspect.getdoc(getattr(module, f)) or "")]
    assert not missing, f"public functions of {name} without a numpydoc Parameters section: {', '.join(missing)}"
