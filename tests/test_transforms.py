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
    X_AC = transforms.transform(X_AB, X_BC)
    assert isinstance(X_AC, RigidTransform)
    np.testing.assert_array_equal(X_AC.GetAsMatrix34(), X_AB.multiply(X_BC).GetAsMatrix34())
    p_AQ = transforms.transform(X_AB, p_BQ)
    assert p_AQ.shape == (3,)
    np.testing.assert_array_equal(p_AQ, X_AB.multiply(p_BQ))
    R_AB, R_BC = X_AB.rotation(), X_BC.rotation()
    R_AC = transforms.rotate(R_AB, R_BC)
    assert isinstance(R_AC, RotationMatrix)
    np.testing.assert_array_equal(R_AC.matrix(), R_AB.multiply(R_BC).matrix())
    v_A = transforms.rotate(R_AB, p_BQ)
    assert v_A.shape == (3,)
    np.testing.assert_array_equal(v_A, R_AB.multiply(p_BQ))


def test_a_product_is_the_composition_of_the_two_frames():
    """Independent of pydrake's product: the 4 x 4 homogeneous matrices multiplied."""
    rng = np.random.default_rng(9)
    X_AB, X_BC = _random_transform(rng), _random_transform(rng)
    np.testing.assert_allclose(transforms.transform(X_AB, X_BC).GetAsMatrix4(),
                               X_AB.GetAsMatrix4() @ X_BC.GetAsMatrix4(), atol=1e-14)
    p = np.array([0.5, -1.0, 2.0])
    np.testing.assert_allclose(transforms.rotate(X_AB.rotation(), p), X_AB.rotation().matrix() @ p,
                               atol=1e-14)
