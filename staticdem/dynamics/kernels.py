"""Reductions that stay out of BLAS.

A 1-D ``a @ b`` or ``np.linalg.norm`` goes through OpenBLAS, whose threads cost far
more than the arithmetic for the vectors of one time step: measured on 2 loaded
cores, ``a @ b`` of 11 000 doubles took 0.3 ms with the default threading against
3 us single-threaded. ``np.einsum`` without ``optimize`` never calls BLAS.
"""

from __future__ import annotations

import numpy as np


def vdot(a: np.ndarray, b: np.ndarray) -> float:
    """sum(a * b) over all entries of two arrays of the same shape."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.einsum("i,i->", a.ravel(), b.ravel()))


def norm(a: np.ndarray) -> float:
    """The Euclidean norm of all entries."""
    return float(np.sqrt(vdot(a, a)))
