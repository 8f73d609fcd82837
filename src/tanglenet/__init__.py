"""tanglenet: percolation of entangled granular networks.

The public API (``import tanglenet as tn``; :mod:`tanglenet.api`, listed in docs/api.md)::

    tn.sample("ring", n=4000, eta=2.11, seed=1)   -> Network (.observables, .clusters, .to_networkx,
                                                     .to_igraph, .to_pandas, .write, .write_xyz, .view)
    tn.links(config, normals, box=...)            -> Network of your own rings
    tn.analyze(edges, n)  tn.read(folder)  tn.sweep(...)  tn.summarize(folder)  tn.threshold(folder)
    tn.dem.run(out, theta=..., n=...)  tn.dem.lift(out)  tn.experiment.summarize(table, ...)

Everything else is internal.  ``tn.dem``, ``tn.plotting`` and ``tn.study`` are loaded on first
use, so ``import tanglenet`` loads no plotting, Dask or LAMMPS.  ``tn.sweep`` is the function:
the module of single-pass sweeps is imported by name (``from tanglenet.sweep import sample_sweep``).
"""

import importlib

from ._version import __version__
from . import experiment  # tn.experiment.summarize
from .api import Clusters, Network, analyze, links, read, sample, summarize, sweep, threshold

#: subpackages with optional extras, imported on first attribute access (PEP 562)
_LAZY = ("dem", "plotting", "study", "cli")

__all__ = ["__version__", "Network", "Clusters", "sample", "links", "analyze", "read", "sweep", "summarize",
           "threshold", "dem", "experiment"]


def __getattr__(name: str):
    if name in _LAZY:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
