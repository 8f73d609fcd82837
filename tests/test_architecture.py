"""The layers of the package (pyproject.toml, [tool.importlinter]) hold: no upward imports, no
cycles, internal imports at module level, and a core that loads no optional extra.

The imports are read with ast (module level and inside functions), so the checks do not depend
on import-linter; where it is installed (the ``test`` extra) its own run of the contracts is a
test too.
"""

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import tanglenet

SRC = Path(tanglenet.__file__).parent
PYPROJECT = SRC.parents[1] / "pyproject.toml"

#: Files another engineer is changing now (the DEM engine); their function-local imports of the
#: package are counted here and stay until that work lands.
FROZEN_LOCAL_IMPORTS = {"dem/run.py": 11, "dem/worker.py": 5, "dem/lift.py": 1,
                        # spectral and eccentricity import observables: kept out of its top level
                        "observables.py": 4}

CORE = ("geometry", "neighbors", "clusters", "shapes", "models", "observables", "sweep", "spanning", "ensembles",
        "fss", "experiment", "io", "random", "reference", "stats", "compiled")
EXTRAS = ("matplotlib", "mpl_toolkits", "dask", "distributed", "lammps", "networkx", "plotly", "igraph")

#: Modules whose name is also a function of the public API, bound over the module attribute
#: (``tn.sweep``, ``tn.dem.run``, ``tn.dem.lift``): ``import tanglenet.sweep as m`` and
#: ``from tanglenet import sweep`` would give the function; import from them by name instead.
SHADOWED = {"tanglenet.sweep": "sweep", "tanglenet.dem.run": "run", "tanglenet.dem.lift": "lift"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path):
    """(target module, line, is_local) of every tanglenet import in a file."""
    mod = _module_name(path)
    package = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
    tree = ast.parse(path.read_text())
    local = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
             for n in ast.walk(f) if isinstance(n, (ast.Import, ast.ImportFrom))}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
                names = [f"{target}.{a.name}" for a in node.names] if not node.module else []
            else:
                target, names = node.module or "", []
            for t in [target] + names:
                if t.startswith("tanglenet"):
                    yield _existing(t), node.lineno, id(node) in local
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("tanglenet"):
                    yield _existing(a.name), node.lineno, id(node) in local


def _existing(name: str) -> str:
    """The longest prefix of a dotted name that is a module of the package (``from .x import f`` -> x)."""
    parts = name.split(".")
    while len(parts) > 1:
        rel = Path(*parts[1:])
        if (SRC / rel).with_suffix(".py").exists() or (SRC / rel / "__init__.py").exists():
            return ".".join(parts)
        parts.pop()
    return "tanglenet"


def _files():
    return sorted(SRC.rglob("*.py"))


def _layers() -> list[list[str]]:
    config = tomllib.loads(PYPROJECT.read_text())["tool"]["importlinter"]["contracts"][0]
    return [[m.strip().strip("()") for m in layer.split("|")] for layer in config["layers"]]


def _owner(module: str, layers) -> tuple[int, str] | None:
    for i, layer in enumerate(layers):
        for m in layer:
            if module == m or module.startswith(m + "."):
                return i, m
    return None


def test_every_import_goes_down_the_layers():
    layers = _layers()
    bad = []
    for path in _files():
        src = _owner(_module_name(path), layers)
        if src is None:
            continue
        for target, line, _ in _imports(path):
            dst = _owner(target, layers)
            if dst is None or dst[1] == src[1]:
                continue
            if dst[0] < src[0] or (dst[0] == src[0]):
                bad.append(f"{path.relative_to(SRC)}:{line} {src[1]} -> {target}")
    assert not bad, "imports against the layers: " + "; ".join(bad)


def test_no_import_cycles_between_modules():
    graph = {}
    for path in _files():
        mod = _module_name(path)
        graph.setdefault(mod, set()).update(t for t, _, local in _imports(path) if not local and t != mod
                                            and not mod.startswith(t + "."))  # a package's own __init__
    seen, stack, cycles = set(), [], []

    def visit(m):
        if m in stack:
            cycles.append(stack[stack.index(m):] + [m])
            return
        if m in seen:
            return
        seen.add(m)
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            visit(t)
        stack.pop()

    for m in sorted(graph):
        visit(m)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_internal_imports_are_at_module_level():
    """Only optional extras (matplotlib, Dask, LAMMPS, networkx, scipy parts) may be imported inside a function."""
    local = {}
    for path in _files():
        n = sum(1 for _, _, is_local in _imports(path) if is_local)
        if n:
            local[str(path.relative_to(SRC))] = n
    assert local == FROZEN_LOCAL_IMPORTS


def test_no_import_takes_a_shadowed_module_as_an_attribute():
    """``import tanglenet.sweep as m`` / ``from tanglenet import sweep`` would bind the API function, not the module."""
    bad = []
    for path in list(_files()) + sorted((SRC.parents[1] / "tests").glob("*.py")):
        in_src = SRC in path.parents
        mod = _module_name(path) if in_src else ""
        package = (mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]) if in_src else []
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                bad += [f"{path.name}:{node.lineno} import {a.name} as {a.asname}" for a in node.names
                        if a.name in SHADOWED and a.asname]
            elif isinstance(node, ast.ImportFrom):
                base = (".".join(package[:len(package) - node.level + 1] + ([node.module] if node.module else []))
                        if node.level else (node.module or ""))
                bad += [f"{path.name}:{node.lineno} from {base} import {a.name}" for a in node.names
                        if f"{base}.{a.name}" in SHADOWED and not path.name == "__init__.py"]
    assert not bad, "a shadowed module taken as an attribute (import from it by name): " + "; ".join(bad)


def test_importing_the_core_loads_no_optional_extra():
    code = ("import sys\n" + "".join(f"import tanglenet.{m}\n" for m in CORE if (SRC / f"{m}.py").exists()
                                     or (SRC / m).is_dir())
            + f"print(sorted(m for m in sys.modules if m.split('.')[0] in {EXTRAS!r} or m.startswith("
              "('tanglenet.plotting', 'tanglenet.dem', 'tanglenet.study', 'tanglenet.cli'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_import_linter_contracts_are_kept():
    importlinter_cli = pytest.importorskip("importlinter.cli")
    assert importlinter_cli.lint_imports(config_filename=str(PYPROJECT), no_cache=True) == 0
