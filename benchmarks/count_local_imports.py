"""Count the function-local imports of a tanglenet tree (ast), as issue 15 measures them.

Usage (the tree is the one Python imports ``tanglenet`` from)::

    PYTHONPATH=<tree>/src python benchmarks/count_local_imports.py [--json]

Prints, over every ``src/tanglenet/**/*.py``:

* ``internal_local``: imports of tanglenet's own modules inside a function, counted as
  tests/test_architecture.py counts them (one per imported module: ``from .x import a, b`` is one,
  ``from .. import x, y`` two), with the files that hold them;
* ``local_statements``: every ``import`` / ``from ... import`` statement inside a function (any
  module: optional extras such as matplotlib, LAMMPS, Dask included), and ``all_statements``: every
  import statement of the tree.

The reading of the imports is the architecture test's own (``_imports``), so the two cannot drift.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import sys
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_architecture",
                                               Path(__file__).resolve().parents[1] / "tests" / "test_architecture.py")
arch = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(arch)


def count(src: Path = arch.SRC) -> dict:
    per_file, local_statements, all_statements = {}, 0, 0
    for path in sorted(src.rglob("*.py")):
        n = sum(1 for _, _, is_local in arch._imports(path) if is_local)
        if n:
            per_file[str(path.relative_to(src))] = n
        tree = ast.parse(path.read_text())
        funcs = [f for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))]
        local = {id(n) for f in funcs for n in ast.walk(f) if isinstance(n, (ast.Import, ast.ImportFrom))}
        local_statements += len(local)
        all_statements += sum(1 for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)))
    return {"src": str(src), "internal_local": sum(per_file.values()), "internal_local_by_file": per_file,
            "local_statements": local_statements, "all_statements": all_statements}


if __name__ == "__main__":
    res = count()
    if "--json" in sys.argv[1:]:
        print(json.dumps(res, indent=1))
    else:
        print(f"{res['src']}: {res['internal_local']} function-local imports of tanglenet modules "
              f"({', '.join(f'{k} {v}' for k, v in res['internal_local_by_file'].items())}); "
              f"{res['local_statements']} function-local import statements of {res['all_statements']} in all")
