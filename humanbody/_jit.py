"""Numba compilation of the hot loops: on first use, cached on disk, no fast-math.

The kernels of [`contact.kernels`][humanbody.contact.kernels] and ``humanbody.dynamics._kernels``
are plain Python loops over arrays; [`compile_kernel`][humanbody._jit.compile_kernel] compiles one
(``nopython`` mode, no fast-math, so no reassociation and no fused multiply-adds) when it is
first asked for, so that ``import humanbody`` and the command line's ``--help`` stay quick.
Compiled code is cached next to the module (or in Numba's user cache where that is read-only):
only the first run on a machine compiles, later processes load it (the times are in
``docs/performance.md``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

ARRAY_1D, ARRAY_2D, ARRAY_3D = "float64[:]", "float64[:, :]", "float64[:, :, :]"
"""Numba types of float arrays of any layout (Pinocchio's strided views and fresh arrays share
one compiled version)."""
INDICES, FLAGS_1D, FLAGS_2D = "int64[:]", "boolean[:]", "boolean[:, :]"
"""Numba types of index and flag arrays."""


def signature(*arguments: str, returns: str = "void") -> str:
    """A Numba signature string of the given argument types."""
    return f"{returns}(" + ", ".join(arguments) + ")"


@functools.cache
def compile_kernel(function: Callable, signature: str, cache: bool = True) -> Callable:
    """``function`` compiled by Numba for ``signature`` (compiled, or loaded, on first call)."""
    import numba

    return numba.njit(signature, cache=cache, nogil=True, error_model="numpy")(function)
