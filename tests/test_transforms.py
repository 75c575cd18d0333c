"""systems.transforms: RigidTransform and RotationMatrix products without pydrake's shape wrapper."""

import numpy as np
import pytest

from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from systems import transforms


def _random_transform(rng) -> RigidTransform:
    return RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)), rng.standard_normal(3))


def test_the_bound_products_are_used_on_this_pydrake():
    # Without them the module falls back to the public methods (same numbers, slower).
    assert transforms.AVAILABLE


@pytest.mark.parametrize("seed", range(5))
def test_products_equal_the_public_methods_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    X_AB, X_BC = _random_transform(rng), _random_transform(rng)
    p_BQ = rng.standard_normal(3)
    # (the module's product, the public method, A, B, the frame product's type, its matrix)
    cases = ((transforms.transform, RigidTransform.multiply, X_AB, X_BC, RigidTransform,
              RigidTransform.GetAsMatrix34),
             (transforms.rotate, RotationMatrix.multiply, X_AB.rotation(), X_BC.rotation(),
              RotationMatrix, RotationMatrix.matrix))
    for product, public, A, B, kind, as_matrix in cases:
        AB = product(A, B)
        assert isinstance(AB, kind)
        np.testing.assert_array_equal(as_matrix(AB), as_matrix(public(A, B)))
        vector = product(A, p_BQ)
        assert vector.shape == (3,)
        np.testing.assert_array_equal(vector, public(A, p_BQ))


def test_a_product_is_the_composition_of_the_two_frames():
    """Independent of pydrake's product: the 4 x 4 homogeneous matrices multiplied."""
    rng = np.random.default_rng(9)
    X_AB, X_BC = _random_transform(rng), _random_transform(rng)
    np.testing.assert_allclose(transforms.transform(X_AB, X_BC).GetAsMatrix4(),
                               X_AB.GetAsMatrix4() @ X_BC.GetAsMatrix4(), atol=1e-14)
    p = np.array([0.5, -1.0, 2.0])
    np.testing.assert_allclose(transforms.rotate(X_AB.rotation(), p), X_AB.rotation().matrix() @ p,
                               atol=1e-14)
