"""Closed-form kinematics and inertia of a planar serial arm, derived by hand,
independent of Drake and of systems.drm; used as the reference by the other
DRM / 4-link tests, and checked here against itself (finite differences,
kinetic energy, the textbook 2-link M(q))."""

import numpy as np

# --- Hand-derived planar n-link arm (joint axes along z, links along x) ------
# Absolute angle of link k: theta_k = q_1 + ... + q_k.
# Tip of link k:   p_k = sum_{j<=k} l (cos theta_j, sin theta_j).
# COM of link k:   c_k = p_{k-1} + lc (cos theta_k, sin theta_k),  lc = f l.
# d p_k / d q_c = sum_{j=c}^{k} l (-sin theta_j, cos theta_j)   (c <= k, else 0)
# d c_k / d q_c = sum_{j=c}^{k-1} l (-sin theta_j, cos theta_j) + lc (-sin theta_k, cos theta_k)
# link k's angular velocity = sum_{c<=k} q_c'.
# M = sum_k  m J_ck^T J_ck + I_k w_k^T w_k   (kinetic energy 1/2 q'^T M q').


def absolute_angles(q):
    return np.cumsum(np.asarray(q, dtype=float), axis=-1)


def tip_positions(q, length):
    """(..., n, 2) tip of every link."""
    th = absolute_angles(q)
    steps = length * np.stack([np.cos(th), np.sin(th)], axis=-1)
    return np.cumsum(steps, axis=-2)


def tip_jacobian(q, length, k):
    """(..., 2, n) Jacobian of the tip of link k (1-based) w.r.t. joint rates."""
    th = absolute_angles(q)
    n = th.shape[-1]
    perp = length * np.stack([-np.sin(th), np.cos(th)], axis=-2)  # (..., 2, n): column j = l(-s_j, c_j)
    J = np.zeros(th.shape[:-1] + (2, n))
    for c in range(k):
        J[..., :, c] = perp[..., :, c:k].sum(axis=-1)
    return J


def com_jacobian(q, length, com_fraction, k):
    th = absolute_angles(q)
    n = th.shape[-1]
    perp = np.stack([-np.sin(th), np.cos(th)], axis=-2)
    J = np.zeros(th.shape[:-1] + (2, n))
    for c in range(k):
        J[..., :, c] = length * perp[..., :, c : k - 1].sum(axis=-1) + com_fraction * length * perp[..., :, k - 1]
    return J


def mass_matrix(q, length, mass, com_fraction, inertia):
    q = np.asarray(q, dtype=float)
    n = q.shape[-1]
    M = np.zeros(q.shape[:-1] + (n, n))
    for k in range(1, n + 1):
        Jc = com_jacobian(q, length, com_fraction, k)
        w = np.zeros(n)
        w[:k] = 1.0
        M += mass * np.swapaxes(Jc, -1, -2) @ Jc + inertia * np.outer(w, w)
    return M


def two_link_mass_matrix(q2, m1, m2, l1, lc1, lc2, I1, I2):
    """The textbook 2-link arm (e.g. Spong): relative angles, COM at lc."""
    c2 = np.cos(q2)
    m11 = I1 + I2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
    m12 = I2 + m2 * (lc2**2 + l1 * lc2 * c2)
    m22 = I2 + m2 * lc2**2
    return np.array([[m11, m12], [m12, m22]])


# --- Self-checks of the reference -------------------------------------------


def test_reference_tip_jacobian_matches_finite_differences():
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, 5)
    h = 1e-6
    for k in range(1, 6):
        J = tip_jacobian(q, 0.3, k)
        fd = np.zeros((2, 5))
        for c in range(5):
            dq = np.zeros(5)
            dq[c] = h
            fd[:, c] = (tip_positions(q + dq, 0.3)[k - 1] - tip_positions(q - dq, 0.3)[k - 1]) / (2 * h)
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_reference_mass_matrix_reduces_to_textbook_two_link():
    for q2 in (0.0, 0.7, -2.1):
        M = mass_matrix([0.4, q2], 0.3, 1.0, 0.35, 0.02)
        ref = two_link_mass_matrix(q2, 1.0, 1.0, 0.3, 0.35 * 0.3, 0.35 * 0.3, 0.02, 0.02)
        np.testing.assert_allclose(M, ref, rtol=1e-13, atol=1e-15)


def test_reference_mass_matrix_is_kinetic_energy():
    # 1/2 v^T M v equals the sum of translational and rotational kinetic
    # energies of the links computed from COM velocities by finite differences.
    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, 4)
    v = rng.normal(size=4)
    length, mass, f, inertia = 0.3, 1.0, 0.5, 0.0075
    h = 1e-6

    def coms(qq):
        tips = np.vstack([np.zeros(2), tip_positions(qq, length)])
        th = absolute_angles(qq)
        return tips[:-1] + f * length * np.stack([np.cos(th), np.sin(th)], axis=-1)

    vc = (coms(q + h * v) - coms(q - h * v)) / (2 * h)
    omega = np.cumsum(v)
    energy = 0.5 * mass * np.sum(vc**2) + 0.5 * inertia * np.sum(omega**2)
    M = mass_matrix(q, length, mass, f, inertia)
    np.testing.assert_allclose(0.5 * v @ M @ v, energy, rtol=1e-8)
