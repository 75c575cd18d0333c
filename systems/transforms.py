"""Products of pydrake's RigidTransform and RotationMatrix without pydrake's Python shape wrapper.

pydrake binds ``RigidTransform.multiply`` and ``RotationMatrix.multiply``
(and ``@``, the same function) through a Python wrapper,
``pydrake.common._common_extra._wrap_to_match_input_shape``, that reshapes a
vector result to the shape of the vector given (a (3, 1) column stays a
column). For a transform times a transform, a rotation times a rotation or
either times a (3,) vector there is nothing to reshape, and the wrapper is
most of the product's cost: about 1.4 against 6.4 us per product on this
project's 2-core machine, eight to ten products in every 3 ms control update
(eq. 30 and the pose sensor), 7 % of the update's time.

:func:`transform` and :func:`rotate` call the bound C++ method that the
wrapper calls (its ``__wrapped__``, set by ``functools.wraps``): the same
C++ product, so the same numbers bit for bit. They are used only if that
attribute exists and, at import, gives exactly the public method's results
for the three kinds of product; otherwise they are the public methods
(:data:`AVAILABLE` says which). Give them (3,) vectors, never (3, N) or
(3, 1) arrays (whose shape the wrapper would restore).
"""

from __future__ import annotations

import numpy as np

from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

__all__ = ["AVAILABLE", "transform", "rotate"]


def _unwrapped(method, same):
    """The method's bound C++ function if it reproduces ``method`` (``same(raw)``), else ``method``."""
    raw = getattr(method, "__wrapped__", None)
    if raw is None:
        return method
    try:
        return raw if same(raw) else method
    except Exception:          # another pydrake's internals: use the public method
        return method


def _test_values():
    X_AB = RigidTransform(RollPitchYaw(0.1, -0.7, 0.3), [0.2, -1.5, 0.9])
    X_BC = RigidTransform(RollPitchYaw(-0.4, 0.25, 1.1), [1.25, 0.5, -0.3])
    p = np.array([0.3, -0.2, 0.7])
    return X_AB, X_BC, p


def _same_rigid(raw) -> bool:
    X_AB, X_BC, p = _test_values()
    composed = raw(X_AB, X_BC)
    point = raw(X_AB, p)
    return (isinstance(composed, RigidTransform)
            and np.array_equal(composed.GetAsMatrix34(), X_AB.multiply(X_BC).GetAsMatrix34())
            and point.shape == (3,) and np.array_equal(point, X_AB.multiply(p)))


def _same_rotation(raw) -> bool:
    X_AB, X_BC, p = _test_values()
    R_AB, R_BC = X_AB.rotation(), X_BC.rotation()
    composed = raw(R_AB, R_BC)
    vector = raw(R_AB, p)
    return (isinstance(composed, RotationMatrix)
            and np.array_equal(composed.matrix(), R_AB.multiply(R_BC).matrix())
            and vector.shape == (3,) and np.array_equal(vector, R_AB.multiply(p)))


_RIGID_MULTIPLY = _unwrapped(RigidTransform.multiply, _same_rigid)
_ROTATION_MULTIPLY = _unwrapped(RotationMatrix.multiply, _same_rotation)

AVAILABLE = (_RIGID_MULTIPLY is not RigidTransform.multiply
             and _ROTATION_MULTIPLY is not RotationMatrix.multiply)
"""True if the bound C++ products are called directly (else the public methods)."""


def transform(X_AB: RigidTransform, other):
    """``X_AB.multiply(other)``: a RigidTransform X_AC for other = X_BC, a (3,) point p_AQ for other = p_BQ."""
    return _RIGID_MULTIPLY(X_AB, other)


def rotate(R_AB: RotationMatrix, other):
    """``R_AB.multiply(other)``: a RotationMatrix R_AC for other = R_BC, a (3,) vector v_A for other = v_B."""
    return _ROTATION_MULTIPLY(R_AB, other)
