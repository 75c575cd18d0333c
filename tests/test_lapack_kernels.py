"""systems.lapack_kernels: numpy.linalg's gufuncs without the wrappers give the public functions' numbers."""

import numpy as np

from systems import lapack_kernels


def test_kernels_give_the_public_functions_numbers_bit_for_bit():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((17, 17))
    spd = a @ a.T + 17 * np.eye(17)
    b = rng.standard_normal((17, 13))
    out = np.empty((17, 13))
    lapack_kernels.solve_into(spd, b, out)
    np.testing.assert_array_equal(out, np.linalg.solve(spd, b))
    transposed = rng.standard_normal((2, 17, 3))
    strided = transposed.swapaxes(-1, -2)                     # (2, 3, 17), not contiguous
    for mine, public in zip(lapack_kernels.svd_reduced(strided),
                            np.linalg.svd(np.ascontiguousarray(strided), full_matrices=False)):
        np.testing.assert_array_equal(mine, public)
    block = spd[:3, :3]
    np.testing.assert_array_equal(lapack_kernels.inv(block), np.linalg.inv(block))
    np.testing.assert_array_equal(lapack_kernels.inv(a[::2, ::2][:3, :3]), np.linalg.inv(a[::2, ::2][:3, :3]))


def test_a_singular_matrix_gives_non_finite_numbers_not_garbage():
    """Without numpy's errstate a LAPACK failure is not an exception: callers check for finite results."""
    singular = np.ones((3, 3))
    if lapack_kernels.AVAILABLE:
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert not np.isfinite(lapack_kernels.inv(singular)).all()


def test_einsum_kernel_gives_np_einsum_numbers_bit_for_bit():
    """The DRM monitor's row norms (and another contraction) through einsum's C kernel."""
    rng = np.random.default_rng(2)
    rows = rng.standard_normal((2, 2, 5, 2, 17))
    np.testing.assert_array_equal(lapack_kernels.einsum("...ij,...ij->...i", rows, rows),
                                  np.einsum("...ij,...ij->...i", rows, rows))
    a, x = rng.standard_normal((4, 3, 7)), rng.standard_normal((4, 3))
    np.testing.assert_array_equal(lapack_kernels.einsum("...rk,...r->...k", a, x),
                                  np.einsum("...rk,...r->...k", a, x))
    # The C kernel is the one np.einsum calls without `optimize` (numpy 1.26 and 2.x).
    assert lapack_kernels.einsum is not np.einsum
