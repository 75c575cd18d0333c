"""numpy.linalg's LAPACK kernels (and einsum's) without numpy's Python wrappers, for small matrices.

``np.linalg.solve``, ``np.linalg.svd`` and ``np.linalg.inv`` check their
arguments, pick a gufunc of ``numpy.linalg._umath_linalg`` and call it inside
an ``errstate`` context: some 15-30 us per call on this project's machines,
which for the DRM monitor's 3 x 3 to 17 x 17 matrices is as much as LAPACK's
own work. The functions here call the same gufuncs directly, so they give the
same numbers bit for bit. ``np.einsum`` likewise parses its arguments in
Python before it calls its C kernel (``c_einsum``; about 6 of the 10 us of
the DRM monitor's row norms): :func:`einsum` calls the kernel.

The gufuncs are private numpy API. They are used only if they exist and, on a
test matrix at import, give exactly the public functions' results; otherwise
these functions call the public ones (:data:`AVAILABLE` says which). Without
the ``errstate`` a LAPACK failure (a singular matrix, an SVD that does not
converge) gives NaN or infinity instead of ``LinAlgError``: callers check
their results for finite values.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["AVAILABLE", "solve_into", "svd_reduced", "inv", "einsum"]


class _Kernels(NamedTuple):
    """The gufuncs behind ``solve``, ``svd(full_matrices=False)`` and ``inv``."""

    solve: object
    svd_s: object
    inv: object


def _kernels() -> _Kernels | None:
    """The gufuncs if they exist and reproduce the public functions exactly, else None."""
    try:
        from numpy.linalg import _umath_linalg
        kernels = _Kernels(_umath_linalg.solve, _umath_linalg.svd_s, _umath_linalg.inv)
    except (ImportError, AttributeError):
        return None
    rng = np.random.default_rng(12)
    a = rng.standard_normal((2, 3, 7))
    spd = a[0].T @ a[0] + 7.0 * np.eye(7)
    try:
        u, s, vh = kernels.svd_s(a, signature="d->ddd")
        public = np.linalg.svd(a, full_matrices=False)
        same = (np.array_equal(u, public.U) and np.array_equal(s, public.S)
                and np.array_equal(vh, public.Vh)
                and np.array_equal(kernels.solve(spd, a[1].T, signature="dd->d"),
                                   np.linalg.solve(spd, a[1].T))
                and np.array_equal(kernels.inv(spd[:3, :3], signature="d->d"),
                                   np.linalg.inv(spd[:3, :3])))
    except Exception:          # another numpy's private API: use the public functions
        return None
    return kernels if same else None


_KERNELS = _kernels()

AVAILABLE = _KERNELS is not None
"""True if the gufuncs are called directly (else the public numpy.linalg functions)."""


def _c_einsum():
    """numpy's C einsum if it exists and reproduces ``np.einsum`` exactly, else ``np.einsum``."""
    try:
        from numpy._core.multiarray import c_einsum
    except ImportError:
        try:
            from numpy.core.multiarray import c_einsum
        except ImportError:
            return np.einsum
    a = np.random.default_rng(13).standard_normal((2, 5, 2, 17))
    try:
        same = np.array_equal(c_einsum("...ij,...ij->...i", a, a), np.einsum("...ij,...ij->...i", a, a))
    except Exception:          # another numpy's private API: use the public function
        return np.einsum
    return c_einsum if same else np.einsum


einsum = _c_einsum()
"""``np.einsum`` without its Python wrapper (no ``optimize``, ``out`` only by keyword)."""


def solve_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out[...] = np.linalg.solve(a, b)`` for square ``a`` (..., n, n) and ``b`` (..., n, k)."""
    if _KERNELS is None:
        out[...] = np.linalg.solve(a, b)
    else:
        _KERNELS.solve(a, b, signature="dd->d", out=out)


def svd_reduced(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.linalg.svd(a, full_matrices=False)``: (U, S, Vh) of a stack (..., m, n)."""
    if _KERNELS is None:
        return tuple(np.linalg.svd(a, full_matrices=False))
    return _KERNELS.svd_s(a, signature="d->ddd")


def inv(a: np.ndarray) -> np.ndarray:
    """``np.linalg.inv(a)`` of a square stack (..., n, n)."""
    if _KERNELS is None:
        return np.linalg.inv(a)
    return _KERNELS.inv(a, signature="d->d")
