"""systems.drm: the mathematics of section 1 pinned by closed forms,
sampling and the null-space property (no Drake here)."""

import math

import numpy as np
import pytest

from systems import drm
from test_drm_reference import mass_matrix, tip_jacobian, two_link_mass_matrix

L = 0.3
MASS = 1.0
F = 0.5
INERTIA = MASS * L**2 / 12


def fourlink(q):
    M = mass_matrix(q, L, MASS, F, INERTIA)
    J = [tip_jacobian(q, L, k) for k in (1, 2, 3, 4)]
    return M, J


def paper_q(q2, q4):
    return np.array([-q2 / 2, q2, -(q2 + q4) / 2, q4])


# --- c_m ----------------------------------------------------------------------


def test_unit_ball_volume_closed_forms():
    assert drm.unit_ball_volume(0) == 1.0
    assert drm.unit_ball_volume(1) == pytest.approx(2.0, rel=1e-15)
    assert drm.unit_ball_volume(2) == pytest.approx(math.pi, rel=1e-15)
    assert drm.unit_ball_volume(3) == pytest.approx(4 * math.pi / 3, rel=1e-15)
    assert drm.unit_ball_volume(4) == pytest.approx(math.pi**2 / 2, rel=1e-15)
    # eq 24 agrees with the Gamma-function form pi^(m/2) / Gamma(m/2 + 1)
    for m in range(1, 10):
        assert drm.unit_ball_volume(m) == pytest.approx(math.pi ** (m / 2) / math.gamma(m / 2 + 1), rel=1e-13)
    np.testing.assert_allclose(drm.unit_ball_volume(np.array([[1, 2], [3, 4]])), [[2, math.pi], [4 * math.pi / 3, math.pi**2 / 2]])
    with pytest.raises(ValueError):
        drm.unit_ball_volume(-1)


# --- 2-link closed forms ----------------------------------------------------------
# Two links l1, l2, masses m1, m2, COM at lc1, lc2, inertias I1, I2.
# J_hand = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]], det J = l1 l2 sin q2.
# J_1 (tip of link 1) = l1 [(-s1, c1), 0].
P2 = dict(m1=1.3, m2=0.7, l1=0.4, l2=0.3, lc1=0.15, lc2=0.12, I1=0.02, I2=0.01)


def two_link(q1, q2):
    p = P2
    M = two_link_mass_matrix(q2, p["m1"], p["m2"], p["l1"], p["lc1"], p["lc2"], p["I1"], p["I2"])
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    l1, l2 = p["l1"], p["l2"]
    J_hand = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    J_1 = np.array([[-l1 * s1, 0.0], [l1 * c1, 0.0]])
    Minv = np.array([[M[1, 1], -M[0, 1]], [-M[1, 0], M[0, 0]]]) / (M[0, 0] * M[1, 1] - M[0, 1] ** 2)  # adjugate
    return M, Minv, J_hand, J_1


@pytest.mark.parametrize("q1,q2", [(0.3, 1.1), (-1.0, 2.5), (2.0, -0.4)])
def test_two_link_yoshikawa_dynamic_manipulability(q1, q2):
    M, _, J_hand, _ = two_link(q1, q2)
    # Square case: sqrt(det(J M^-2 J^T)) = |det J| / det M = l1 l2 |sin q2| / det M
    expected = P2["l1"] * P2["l2"] * abs(math.sin(q2)) / np.linalg.det(M)
    assert drm.dynamic_manipulability(J_hand, M, scale=1.0) == pytest.approx(expected, rel=1e-12)
    assert drm.dynamic_manipulability(J_hand, M) == pytest.approx(100.0**2 * expected, rel=1e-12)
    # and equals the definition with M^T M
    direct = math.sqrt(np.linalg.det(J_hand @ np.linalg.inv(M.T @ M) @ J_hand.T))
    assert drm.dynamic_manipulability(J_hand, M, scale=1.0) == pytest.approx(direct, rel=1e-10)


def test_two_link_link_dynamic_manipulability_ellipsoid():
    q1, q2 = 0.5, 1.2
    M, Minv, _, J_1 = two_link(q1, q2)
    e = drm.link_dynamic_manipulability_ellipsoid(J_1, M, scale=1.0)
    # J_1 M^-1 = l1 (-s1, c1)^T (row 1 of M^-1): rank 1, sigma = l1 |row 1 of M^-1|
    assert int(e.rank) == 1
    assert e.singular_values[0] == pytest.approx(P2["l1"] * np.linalg.norm(Minv[0]), rel=1e-12)
    assert abs(e.axes[:, 0] @ np.array([-math.sin(q1), math.cos(q1)])) == pytest.approx(1.0, rel=1e-12)
    assert float(e.volume) == pytest.approx(2.0 * e.singular_values[0], rel=1e-12)  # a segment of length 2 sigma


@pytest.mark.parametrize("q1,q2", [(0.5, 1.2), (-0.8, 2.2)])
def test_two_link_rm_and_drm_with_one_dimensional_task(q1, q2):
    # Task: the hand's x coordinate only (1 row) -> one redundant DOF.
    M, Minv, J_hand, J_1 = two_link(q1, q2)
    l1, l2 = P2["l1"], P2["l2"]
    s1, s12 = math.sin(q1), math.sin(q1 + q2)
    Jx = J_hand[:1]
    # RM: joint-velocity null space of Jx is spanned by (l2 s12, -(l1 s1 + l2 s12));
    # link-1 tip speed per unit null-space rate: l1 |n_1| / |n|.
    rm_sigma = l1 * abs(l2 * s12) / math.hypot(l2 * s12, l1 * s1 + l2 * s12)
    e_rm = drm.rm_ellipsoid(J_1, Jx, scale=1.0)
    assert int(e_rm.rank) == 1
    assert e_rm.singular_values[0] == pytest.approx(rm_sigma, rel=1e-12)
    # DRM: torques with no hand-x acceleration are perpendicular to a = Jx M^-1 (a 2-vector);
    # with n the unit perpendicular, Lambda_1 = J_1 M^-1 n n^T, sigma = l1 |(M^-1 n)_1|.
    a = (Jx @ Minv)[0]
    n = np.array([-a[1], a[0]]) / np.linalg.norm(a)
    drm_sigma = l1 * abs((Minv @ n)[0])
    e_drm = drm.drm_ellipsoid(J_1, Jx, M, scale=1.0)
    assert int(e_drm.rank) == 1
    assert e_drm.singular_values[0] == pytest.approx(drm_sigma, rel=1e-12)
    assert float(e_drm.measure) == pytest.approx(drm_sigma, rel=1e-12)
    # paper scale multiplies the single singular value by 100
    assert float(drm.drm_ellipsoid(J_1, Jx, M).measure) == pytest.approx(100 * drm_sigma, rel=1e-12)
    np.testing.assert_allclose(
        drm.dynamic_reconfiguration_matrix(J_1, Jx, M), J_1 @ Minv @ np.outer(n, n), atol=1e-13
    )


def test_two_link_full_hand_task_leaves_no_reconfiguration():
    M, _, J_hand, J_1 = two_link(0.5, 1.2)
    e = drm.drm_ellipsoid(J_1, J_hand, M)
    assert int(e.rank) == 0
    assert float(e.measure) == 0.0 and float(e.volume) == 0.0


# --- null-space property -----------------------------------------------------------


def test_null_space_torque_leaves_hand_acceleration_unchanged():
    rng = np.random.default_rng(3)
    M, (J1, J2, J3, J4) = fourlink(paper_q(1.1, 2.0))
    r_nd = rng.normal(size=2)
    tau0 = drm.least_norm_torque(J4, M, r_nd)
    P = drm.null_space_torque_projector(J4, M)
    Lam2 = drm.dynamic_reconfiguration_matrix(J2, J4, M)
    base2 = drm.least_norm_link_acceleration(J2, J4, M, r_nd)
    Minv = np.linalg.inv(M)
    np.testing.assert_allclose(J4 @ Minv @ tau0, r_nd, atol=1e-12)  # eq 10 met
    for _ in range(20):
        l1 = rng.normal(size=4)
        tau = tau0 + P @ l1  # eq 11
        np.testing.assert_allclose(J4 @ Minv @ tau, r_nd, atol=1e-12)  # hand unchanged
        np.testing.assert_allclose(J2 @ Minv @ tau, base2 + Lam2 @ l1, atol=1e-12)  # eqs 12, 15
    # the least-norm torque is orthogonal to the null-space torques
    assert abs(tau0 @ (P @ rng.normal(size=4))) < 1e-12
    # and Lambda_2 is not trivially zero: link 2 can be reconfigured
    assert np.linalg.matrix_rank(Lam2) == 2


# --- sampling: eq 17 ------------------------------------------------------------------


def _unit_samples(rng, count, dim):
    x = rng.normal(size=(count, dim))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def test_sampled_torques_fill_the_drm_ellipsoid():
    rng = np.random.default_rng(4)
    M, (_, J2, _, J4) = fourlink(paper_q(1.3, 0.9))
    e = drm.drm_ellipsoid(J2, J4, M)
    assert int(e.rank) == 2
    Lam = e.matrix
    l1 = _unit_samples(rng, 40000, 4)
    x = l1 @ Lam.T
    # quadratic form of eq 17 computed independently with numpy's pinv
    Lp = np.linalg.pinv(Lam)
    quad = np.einsum("si,ij,sj->s", x, Lp.T @ Lp, x)
    np.testing.assert_allclose(e.quadratic_form(x), quad, rtol=1e-9, atol=1e-12)
    assert quad.max() <= 1.0 + 1e-9  # all inside
    assert quad.max() > 0.995  # the boundary is reached
    # ... in every direction: the extreme of each principal coordinate is its semi-axis
    coords = x @ e.axes
    np.testing.assert_allclose(np.abs(coords).max(axis=0), e.singular_values, rtol=0.02)
    # samples strictly inside the ball stay strictly inside
    inner = 0.5 * l1 @ Lam.T
    assert e.quadratic_form(inner).max() <= 0.25 + 1e-9
    # DRMM and volume from the scaled singular values
    s = e.singular_values
    assert float(e.measure) == pytest.approx(100 * s[0] * 100 * s[1], rel=1e-12)
    assert float(e.volume) == pytest.approx(math.pi * 100 * s[0] * 100 * s[1], rel=1e-12)
    np.testing.assert_allclose(e.radii, 100 * s)


def test_rank_deficient_case_gives_a_segment():
    # Link 1 of the planar arm (and link n-1) can only move on a circle: rank 1 (eq 19).
    rng = np.random.default_rng(5)
    M, (J1, _, J3, J4) = fourlink(paper_q(0.8, 1.7))
    for J in (J1, J3):
        e = drm.drm_ellipsoid(J, J4, M)
        assert int(e.rank) == 1 and e.singular_values[1] < 1e-12 * e.singular_values[0]
        x = _unit_samples(rng, 20000, 4) @ e.matrix.T
        u = e.axes[:, 0]
        off_line = x - np.outer(x @ u, u)
        assert np.abs(off_line).max() < 1e-12  # all on the line through u
        np.testing.assert_allclose(e.project(x), x, atol=1e-12)  # x already in the range (dr* = dr)
        # (the extreme of one coordinate of a unit 4-vector is approached slowly: 1 - O(N^-2/3))
        assert e.quadratic_form(x).max() <= 1.0 + 1e-9
        assert e.quadratic_form(x).max() == pytest.approx(1.0, abs=1e-2)
        assert np.abs(x @ u).max() == pytest.approx(e.singular_values[0], rel=1e-2)
        assert float(e.measure) == pytest.approx(100 * e.singular_values[0], rel=1e-12)
        assert float(e.volume) == pytest.approx(2 * 100 * e.singular_values[0], rel=1e-12)  # c_1 = 2
        assert e.radii[1] == 0.0


def test_projection_onto_range_for_an_explicit_rank_one_matrix():
    A = np.array([[3.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # rank 1, range = x axis
    e = drm.ellipsoid_of(A, scale=1.0)
    assert int(e.rank) == 1
    np.testing.assert_allclose(e.project([2.0, 5.0]), [2.0, 0.0])
    assert float(e.quadratic_form([3.0, 0.0])) == pytest.approx(1.0)
    assert float(e.quadratic_form([1.5, 7.0])) == pytest.approx(0.25)  # only dr* counts


def test_rank_tolerance_is_relative_and_documented_default():
    A = np.diag([1.0, 1e-12])
    assert int(drm.ellipsoid_of(A).rank) == 1
    assert int(drm.ellipsoid_of(A, rtol=1e-13).rank) == 2
    assert int(drm.ellipsoid_of(1e-6 * np.diag([1.0, 1e-4])).rank) == 2  # relative, not absolute
    assert drm.DEFAULT_RTOL == 1e-9 and drm.PAPER_SCALE == 100.0
    with pytest.raises(ValueError):
        drm.ellipsoid_of(A, rtol=0.0)
    with pytest.raises(ValueError):
        drm.ellipsoid_of(A, scale=-1.0)


# --- kinematic RM ---------------------------------------------------------------------


def test_rm_matches_joint_velocity_null_space():
    rng = np.random.default_rng(6)
    _, (_, J2, _, J4) = fourlink(paper_q(1.0, 1.0))
    e = drm.rm_ellipsoid(J2, J4, scale=1.0)
    # independent: orthonormal basis N of null(J4) from the full SVD; RM ellipsoid = image of
    # the unit ball of null-space velocities under J2 N.
    _, _, vh = np.linalg.svd(J4)
    N = vh[2:].T
    np.testing.assert_allclose(np.sort(e.singular_values), np.sort(np.linalg.svd(J2 @ N, compute_uv=False)), rtol=1e-12)
    v = N @ rng.normal(size=2)
    np.testing.assert_allclose(J4 @ v, 0.0, atol=1e-14)
    np.testing.assert_allclose(drm.reconfiguration_matrix(J2, J4) @ v, J2 @ v, atol=1e-14)


# --- shape index ------------------------------------------------------------------------


def test_shape_index_weights_and_sum():
    M, (J1, J2, J3, J4) = fourlink(paper_q(1.3, 0.9))
    J_links = np.stack([J1, J2, J3])
    ev = drm.evaluate(M, J4, J_links)
    np.testing.assert_array_equal(ev.drm.rank, [1, 2, 1])  # paper eq 26: segments at links 1 and n-1
    np.testing.assert_array_equal(ev.rm.rank, [1, 2, 1])
    s = ev.drm.singular_values
    V = [2 * 100 * s[0, 0], math.pi * 100**2 * s[1, 0] * s[1, 1], 2 * 100 * s[2, 0]]
    assert float(ev.drmsi) == pytest.approx(sum(V), rel=1e-12)  # a_i = 1 [1/m^dim]
    np.testing.assert_allclose(drm.shape_index_weights(ev.drm.rank), [1.0, 1.0, 1.0])
    np.testing.assert_allclose(drm.shape_index_weights(ev.drm.rank, unit_length=0.5), [2.0, 4.0, 2.0])
    assert float(drm.shape_index(ev.drm, weights=[1.0, 0.0, 0.0])) == pytest.approx(V[0], rel=1e-12)
    assert float(drm.shape_index(ev.drm, unit_length=0.5)) == pytest.approx(2 * V[0] + 4 * V[1] + 2 * V[2], rel=1e-12)
    # evaluate() agrees with the single-link functions
    for i, J in enumerate((J1, J2, J3)):
        assert float(ev.drm.measure[i]) == pytest.approx(float(drm.drm_ellipsoid(J, J4, M).measure), rel=1e-12)
        assert float(ev.rm.measure[i]) == pytest.approx(float(drm.rm_ellipsoid(J, J4).measure), rel=1e-12)
    assert float(ev.dynamic_manipulability) == pytest.approx(float(drm.dynamic_manipulability(J4, M)), rel=1e-12)


# --- batched == looped --------------------------------------------------------------------


def test_batched_equals_looped():
    rng = np.random.default_rng(7)
    N, n = 40, 6
    A = rng.normal(size=(N, n, n))
    M = A @ np.swapaxes(A, 1, 2) + n * np.eye(n)
    J_task = rng.normal(size=(N, 2, n))
    J_links = rng.normal(size=(N, 5, 2, n))
    J_links[3, 2] = 0.0  # a zero Jacobian in the batch: rank 0
    batch = drm.evaluate(M, J_task, J_links)
    assert batch.drm.measure.shape == (N, 5) and batch.drmsi.shape == (N,)
    assert batch.drm.rank[3, 2] == 0 and batch.drm.measure[3, 2] == 0.0
    for k in range(N):
        one = drm.evaluate(M[k], J_task[k], J_links[k])
        np.testing.assert_allclose(batch.drm.measure[k], one.drm.measure, rtol=1e-10)
        np.testing.assert_allclose(batch.rm.measure[k], one.rm.measure, rtol=1e-10)
        np.testing.assert_array_equal(batch.drm.rank[k], one.drm.rank)
        assert batch.drmsi[k] == pytest.approx(float(one.drmsi), rel=1e-10)
        for i in range(5):
            e = drm.drm_ellipsoid(J_links[k, i], J_task[k], M[k])
            assert float(e.measure) == pytest.approx(batch.drm.measure[k, i], rel=1e-10, abs=1e-300)
    # broadcasting one M over many Jacobians
    b2 = drm.drm_ellipsoid(J_links[:, 0], J_task, M[0])
    np.testing.assert_allclose(b2.measure, [float(drm.drm_ellipsoid(J_links[k, 0], J_task[k], M[0]).measure) for k in range(N)], rtol=1e-10)


def test_bad_shapes_are_rejected():
    M = np.eye(3)
    with pytest.raises(ValueError, match="columns"):
        drm.drm_ellipsoid(np.ones((2, 4)), np.ones((2, 3)), M)
    with pytest.raises(ValueError, match="square"):
        drm.dynamic_manipulability(np.ones((2, 3)), np.ones((3, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        drm.ellipsoid_of(np.array([[np.nan, 0.0]]))


def test_a_link_that_cannot_move_has_rank_zero_despite_round_off():
    # A point fixed to the base (J_i = 0 up to round-off, as on a welded
    # support foot): the rank reference is the robot's own scale (the task's
    # J_n M^-1), so round-off-sized matrices count as zero.
    rng = np.random.default_rng(8)
    M, (_, J2, _, J4) = fourlink(paper_q(1.0, 1.2))
    J_frozen = 1e-17 * rng.normal(size=(2, 4))
    for e in (drm.drm_ellipsoid(J_frozen, J4, M), drm.rm_ellipsoid(J_frozen, J4)):
        assert int(e.rank) == 0 and float(e.measure) == 0.0
    ev = drm.evaluate(M, J4, np.stack([J_frozen, J2]))
    assert ev.drm.rank.tolist() == [0, 2] and ev.rm.rank.tolist() == [0, 2]
    assert float(ev.drmsi) == pytest.approx(float(ev.drm.volume[1]), rel=1e-12)
    # a small but real motion (1e-6 of the arm's scale) still counts
    J_small = 1e-6 * J2
    assert int(drm.drm_ellipsoid(J_small, J4, M).rank) == 2


def test_reconfiguration_ellipsoids_equal_the_per_link_functions():
    """The one eq. 14 (reconfiguration_ellipsoids, used by evaluate and the
    walking monitor) gives the per-link functions' ranks and radii, also for
    a link the task freezes (rank 0) and one it leaves a segment of."""
    rng = np.random.default_rng(3)
    n = 7
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n)
    J_task = rng.standard_normal((3, n))
    J_links = rng.standard_normal((4, 2, n))
    J_links[1] = J_task[:2]                           # frozen by the task: rank 0
    J_links[2, 1] = 2.0 * J_links[2, 0] + J_task[2]   # rows dependent modulo the task
    drm_all, rm_all, link_dm, task_dm = drm.reconfiguration_ellipsoids(M, J_task, J_links)
    for i in range(4):
        expected_drm = drm.drm_ellipsoid(J_links[i], J_task, M)
        expected_rm = drm.rm_ellipsoid(J_links[i], J_task)
        assert drm_all.rank[i] == expected_drm.rank and rm_all.rank[i] == expected_rm.rank
        np.testing.assert_allclose(drm_all.radii[i], expected_drm.radii, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(rm_all.radii[i], expected_rm.radii, rtol=1e-10, atol=1e-12)
        expected_link = drm.link_dynamic_manipulability_ellipsoid(J_links[i], M)
        np.testing.assert_allclose(link_dm.radii[i], expected_link.radii, rtol=1e-12)
    assert list(drm_all.rank) == [2, 0, 1, 2] and rm_all.rank[1] == 0
    assert float(np.prod(100 * task_dm.singular_values)) == pytest.approx(
        float(drm.dynamic_manipulability(J_task, M)), rel=1e-12)
    _, _, none, _ = drm.reconfiguration_ellipsoids(M, J_task, J_links, with_link_dm=False)
    assert none is None


@pytest.mark.parametrize("rows", [1, 2, 3])
def test_left_singular_system_matches_the_svd_to_round_off(rows):
    """U and sigma from the Gram matrix's eigenvectors and the norms of U^T A, against LAPACK's SVD.

    The singular values agree to a few eps * sigma_1 (absolute), also where
    the matrix is rank deficient (where sqrt of the Gram eigenvalues would
    leave ~1e-8 * sigma_1 and the 1e-9 rank rule would count it); the axes
    agree up to sign.
    """
    rng = np.random.default_rng(rows)
    a = rng.standard_normal((6, rows, 9))
    a[0] *= 1e-6                          # small
    a[1, -1] = 0.3 * a[1, 0]              # rank deficient (rows > 1)
    a[2] = 0.0                            # zero
    a[3, :, 4:] = 0.0                     # structured
    a[4, 0] *= 1e7                        # ill conditioned
    u, s = drm._left_singular_system(a)
    u_ref, s_ref, _ = np.linalg.svd(a, full_matrices=False)
    eps = np.finfo(float).eps
    assert np.all(np.abs(s - s_ref) <= 8 * eps * s_ref[:, :1] + 1e-300)
    assert np.all(s[:, :-1] >= s[:, 1:])  # descending
    if rows > 1:
        assert s[1, -1] <= 8 * eps * s[1, 0]          # the deficient direction stays at round-off
        assert s[1, -1] <= drm.DEFAULT_RTOL * s[1, 0]  # and so does not count
    distinct = [1, 3, 4, 5]                           # axes defined (distinct nonzero sigma)
    cosines = np.abs(np.einsum("kij,kij->kj", u[distinct], u_ref[distinct]))
    assert np.all(np.abs(cosines - 1.0) < 1e-12) if rows > 1 else np.allclose(cosines, 1.0)
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", u, u), np.broadcast_to(np.eye(rows), u.shape),
                               atol=1e-14)


def _spectra_case(n=17, seed=5):
    """An SPD M, a 3-row task and five 2-row links: zero, frozen by the task,
    rows dependent modulo the task, small, generic."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n)
    J_task = rng.standard_normal((3, n))
    J_links = rng.standard_normal((5, 2, n))
    J_links[0] = 0.0                                   # cannot move: rank 0
    J_links[1] = J_task[1:]                            # frozen by the task: rank 0 (DRM and RM)
    J_links[2, 1] = 2.0 * J_links[2, 0] + J_task[2]    # rank 1 (modulo the task)
    J_links[3] *= 1e-6                                 # small but real
    return M, J_task, J_links


def test_reconfiguration_spectra_equal_the_stack_to_round_off():
    """The monitor's kernel (no matrices, closed-form 2 x 2 eigenvectors)
    gives reconfiguration_stack's ranks, task singular values (bit for bit:
    the same LAPACK call), singular values to a few eps * sigma_1 and axes up
    to sign, including links of rank 0 and 1."""
    M, J_task, J_links = _spectra_case()
    spectra = drm.reconfiguration_spectra(M, J_task, J_links)
    stack = drm.reconfiguration_stack(M, J_task, J_links)
    np.testing.assert_array_equal(spectra.rank, stack.rank)
    assert spectra.rank.tolist() == [[0, 0, 1, 2, 2], [0, 0, 1, 2, 2]]
    np.testing.assert_array_equal(spectra.task_singular_values, stack.task_singular_values)
    eps = np.finfo(float).eps
    scale = np.maximum(stack.singular_values[..., :1], stack.task_singular_values[:, None, :1])
    assert np.all(np.abs(spectra.singular_values - stack.singular_values) <= 16 * eps * scale)
    counted = np.arange(2) < stack.rank[..., None]
    relative = (np.abs(spectra.singular_values - stack.singular_values)[counted]
                / stack.singular_values[counted])
    assert np.all(relative < 1e-12)
    cosines = np.abs(np.einsum("...ij,...ij->...j", spectra.axes, stack.axes))
    assert np.all(np.abs(cosines[counted] - 1.0) < 1e-12)
    np.testing.assert_allclose(spectra.axes.swapaxes(-1, -2) @ spectra.axes,
                               np.broadcast_to(np.eye(2), spectra.axes.shape), atol=1e-15)


def test_reconfiguration_spectra_take_the_stack_where_the_kernel_does_not_apply():
    """A rank-deficient task, 3-row links and a batch go through
    reconfiguration_stack: its numbers exactly; bad input gets its errors."""
    M, J_task, J_links = _spectra_case()
    deficient = J_task.copy()
    deficient[2] = deficient[0] + deficient[1]
    rng = np.random.default_rng(6)
    cases = [(M, deficient, J_links),
             (M, J_task, rng.standard_normal((4, 3, M.shape[0]))),
             (np.stack([M, M]), np.stack([J_task, J_task]), np.stack([J_links, J_links]))]
    for case in cases:
        spectra = drm.reconfiguration_spectra(*case)
        stack = drm.reconfiguration_stack(*case)
        for name in ("axes", "singular_values", "rank", "task_singular_values"):
            np.testing.assert_array_equal(getattr(spectra, name), getattr(stack, name))
    bad = J_links.copy()
    bad[2, 0, 3] = np.nan
    with pytest.raises(ValueError, match="J_links contains non-finite"):
        drm.reconfiguration_spectra(M, J_task, bad)


def test_symmetric_2x2_eigenvectors_diagonalise():
    """The closed-form eigenvectors: orthonormal, rotations, larger eigenvalue
    first, diagonalising to round-off; the zero matrix gives the identity
    (to cos(pi/2) = 6e-17)."""
    rng = np.random.default_rng(9)
    a = rng.standard_normal((50, 2, 3))
    gram = a @ a.swapaxes(-1, -2)
    gram[0] = 0.0
    gram[1] = np.diag([2.0, 5.0])
    u = drm._symmetric_2x2_eigenvectors(gram)
    np.testing.assert_allclose(u[0], np.eye(2), rtol=0, atol=1e-16)
    d = u.swapaxes(-1, -2) @ gram @ u
    scale = np.abs(gram).max(axis=(-1, -2))
    assert np.all(np.abs(d[:, 0, 1]) <= 8 * np.finfo(float).eps * scale)
    assert np.all(d[:, 0, 0] >= d[:, 1, 1])
    np.testing.assert_allclose(np.linalg.det(u), 1.0, atol=1e-15)
    np.testing.assert_allclose(d[:, 0, 0], np.linalg.eigvalsh(gram)[:, -1], rtol=1e-14, atol=1e-300)
