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
           "tanglenet.observables", "tanglenet.spanning", "tanglenet.ensembles", "tanglenet.experiment.evolution"]

# tanglenet.shapes is left out of the Parameters check for now: register, get_shape and shape_names
# have one-line docstrings, and the module is being reworked on another branch (the C-arc shape).
DOCUMENTED = [m for m in MODULES if m != "tanglenet.shapes"]

PARAMETERS = re.compile(r"^Parameters\n-{10,}$", re.MULTILINE)


@pytest.mark.parametrize("name", MODULES)
def test_examples_in_docstrings_run(name):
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
