"""Serial and threaded numba builds of one kernel (the lowest layer: neighbors and clusters use it).

Each hot kernel is compiled twice: threaded (``parallel=True``) for large inputs and serial for
small ones, where starting threads costs more than the work.  numba names its on-disk cache files
after a function's qualified name, so the two builds are made from copies of the function under
different names (``<name>_par``, ``<name>_ser``); otherwise each build would load the other's
machine code from the cache.

>>> def _add_py(a, b):
...     return a + b
>>> par, ser = builds(_add_py, cache=False)
>>> par(1, 2), ser(1, 2), ser.py_func.__qualname__
(3, 3, '_add_py_ser')
"""

from __future__ import annotations

import types

import numba

__all__ = ["variant", "builds"]


def variant(func, suffix: str):
    """A copy of ``func`` whose name and qualified name end in ``suffix`` (same code, globals, defaults)."""
    g = types.FunctionType(func.__code__, func.__globals__, func.__name__ + suffix, func.__defaults__,
                           func.__closure__)
    g.__qualname__ = func.__qualname__ + suffix
    g.__doc__ = func.__doc__
    return g


def builds(func, cache: bool = True):
    """``(threaded, serial)`` numba builds of ``func``, each with its own cache name."""
    return (numba.njit(parallel=True, cache=cache)(variant(func, "_par")),
            numba.njit(cache=cache)(variant(func, "_ser")))
