"""systems.drm_drake: Drake's M(q) and Jacobians against the hand-derived
planar-arm formulas, row selection, reduced coordinates, the null-space
property through Drake's forward dynamics, and a humanoid-sized chain."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from models.fourlink import FourLinkParams, add_planar_arm, link_tip_frames, paper_configuration
from systems import drm
from systems.drm_drake import DrmEvaluator, LinkPoint, row_indices
from test_drm_reference import mass_matrix, tip_jacobian, two_link_mass_matrix


def build(params, num_links, time_step=0.0):
    plant = MultibodyPlant(time_step=time_step)
    model = add_planar_arm(plant, params, num_links)
    plant.Finalize()
    return plant, model, plant.CreateDefaultContext()


def evaluator_for(plant, model, params, num_links, link_numbers, **kwargs):
    tips = link_tip_frames(plant, model, params, num_links)
    return DrmEvaluator(
        plant,
        task=LinkPoint(*tips[-1], name="hand"),
        links=[LinkPoint(*tips[k - 1], name=f"link{k}") for k in link_numbers],
        **kwargs,
    )


def test_two_link_mass_matrix_and_jacobian_match_closed_form():
    params = FourLinkParams(length=0.4, mass=1.5, com_fraction=0.3, link_inertia=0.02)
    plant, model, context = build(params, 2)
    ev = evaluator_for(plant, model, params, 2, [1])
    lc = 0.3 * 0.4
    for q in ([0.3, 1.1], [-1.2, 2.4], [2.0, -0.5]):
        plant.SetPositions(context, q)
        mats = ev.CalcMatrices(context)
        ref_M = two_link_mass_matrix(q[1], 1.5, 1.5, 0.4, lc, lc, 0.02, 0.02)
        np.testing.assert_allclose(mats.M, ref_M, rtol=1e-12, atol=1e-14)
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        J_hand = 0.4 * np.array([[-s1 - s12, -s12], [c1 + c12, c12]])
        J_1 = 0.4 * np.array([[-s1, 0.0], [c1, 0.0]])
        np.testing.assert_allclose(mats.J_task, J_hand, atol=1e-14)
        np.testing.assert_allclose(mats.J_links[0], J_1, atol=1e-14)


def test_fourlink_matrices_and_indices_match_closed_form():
    params = FourLinkParams()
    plant, model, context = build(params, 4)
    ev = evaluator_for(plant, model, params, 4, [1, 2, 3])
    rng = np.random.default_rng(11)
    for q in [paper_configuration(1.0, 2.0), paper_configuration(2.5, 0.4), rng.uniform(-3, 3, 4)]:
        plant.SetPositions(context, q)
        mats = ev.CalcMatrices(context)
        M = mass_matrix(q, 0.3, 1.0, 0.5, 0.3**2 / 12)
        np.testing.assert_allclose(mats.M, M, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(mats.J_task, tip_jacobian(q, 0.3, 4), atol=1e-14)
        for i, k in enumerate((1, 2, 3)):
            np.testing.assert_allclose(mats.J_links[i], tip_jacobian(q, 0.3, k), atol=1e-14)
        got = ev.Calc(context)
        want = drm.evaluate(M, tip_jacobian(q, 0.3, 4), np.stack([tip_jacobian(q, 0.3, k) for k in (1, 2, 3)]))
        np.testing.assert_allclose(got.drm.measure, want.drm.measure, rtol=1e-10)
        np.testing.assert_allclose(got.rm.measure, want.rm.measure, rtol=1e-10)
        assert float(got.drmsi) == pytest.approx(float(want.drmsi), rel=1e-10)


def test_row_selection():
    assert row_indices(("x", "y")) == (3, 4)
    assert row_indices(("pitch", "x", "z")) == (1, 3, 5)
    assert row_indices(("rz", "x", "y")) == (2, 3, 4)
    with pytest.raises(ValueError, match="unknown"):
        row_indices(("x", "w"))
    with pytest.raises(ValueError, match="repeated"):
        row_indices(("ry", "pitch"))
    params = FourLinkParams()
    plant, model, context = build(params, 4)
    q = paper_configuration(1.0, 1.5)
    plant.SetPositions(context, q)
    ev = evaluator_for(plant, model, params, 4, [2], rows=("rz", "x", "y", "z"))
    mats = ev.CalcMatrices(context)
    np.testing.assert_allclose(mats.J_task[0], np.ones(4))  # planar: hand yaw rate = sum of joint rates
    np.testing.assert_allclose(mats.J_task[1:3], tip_jacobian(q, 0.3, 4), atol=1e-14)
    np.testing.assert_allclose(mats.J_task[3], 0.0, atol=1e-15)  # no motion out of the plane
    np.testing.assert_allclose(mats.J_links[0, 0], [1, 1, 0, 0])  # link 2 yaw rate
    # different rows for the links than for the task
    ev2 = evaluator_for(plant, model, params, 4, [2], rows=("rz", "x", "y"), link_rows=("x", "y"))
    assert ev2.CalcMatrices(context).J_links.shape == (1, 2, 4)


def test_reduced_coordinates_through_T():
    # A velocity map v = T v_c: here joints 3 and 4 are coupled (q4' = 2 q3'),
    # a 3-coordinate chain. M_c = T^T M T and J_c = J T.
    params = FourLinkParams()
    plant, model, context = build(params, 4)
    q = paper_configuration(1.2, 0.7)
    plant.SetPositions(context, q)
    T = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 2]], dtype=float)
    ev = evaluator_for(plant, model, params, 4, [1, 2], T=T)
    mats = ev.CalcMatrices(context)
    M = mass_matrix(q, 0.3, 1.0, 0.5, 0.0075)
    np.testing.assert_allclose(mats.M, T.T @ M @ T, rtol=1e-12)
    np.testing.assert_allclose(mats.J_task, tip_jacobian(q, 0.3, 4) @ T, atol=1e-14)
    # 3 coordinates, 2-D task: one redundant DOF -> every link ellipsoid is at most a segment
    res = ev.Calc(context)
    assert res.drm.rank.tolist() == [1, 1]
    # per-call T overrides the constructor's
    full = ev.CalcMatrices(context, T=np.eye(4))
    assert full.M.shape == (4, 4)
    with pytest.raises(ValueError, match="T must be"):
        ev.CalcMatrices(context, T=np.eye(3))


def test_null_space_torque_through_drake_forward_dynamics():
    # Physics check of eqs 11-15 with Drake's own dynamics (continuous plant,
    # damping, non-zero velocity): adding the actuation P l1 leaves the hand
    # acceleration unchanged and changes link 2's tip acceleration by Lambda_2 l1.
    params = FourLinkParams()
    plant, model, context = build(params, 4)
    ev = evaluator_for(plant, model, params, 4, [2])
    rng = np.random.default_rng(12)
    q = paper_configuration(1.4, 1.9)
    v = rng.normal(size=4)
    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    mats = ev.CalcMatrices(context)
    P = drm.null_space_torque_projector(mats.J_task, mats.M)
    Lam = drm.dynamic_reconfiguration_matrix(mats.J_links[0], mats.J_task, mats.M)
    u0 = rng.normal(size=4)

    def accelerations(u):
        plant.get_actuation_input_port().FixValue(context, u)
        vdot = plant.EvalTimeDerivatives(context).get_vector().CopyToVector()[4:]
        return mats.J_task @ vdot, mats.J_links[0] @ vdot  # + Jdot v, equal for both torques

    hand0, link0 = accelerations(u0)
    for _ in range(3):
        l1 = rng.normal(size=4)
        hand1, link1 = accelerations(u0 + P @ l1)
        np.testing.assert_allclose(hand1, hand0, atol=1e-10)
        np.testing.assert_allclose(link1 - link0, Lam @ l1, atol=1e-10)
        assert np.linalg.norm(link1 - link0) > 1e-3  # the shape really changes


def test_humanoid_sized_chain_20_dof_17_links():
    # A 20-DOF planar chain (the size of the support-rooted humanoid), 17
    # intermediate links (2..18), plus the two end links 1 and 19.
    params = FourLinkParams(length=0.1, mass=3.0)
    plant, model, context = build(params, 20)
    assert plant.num_velocities() == 20
    links = list(range(2, 19))
    ev = evaluator_for(plant, model, params, 20, links + [1, 19])
    rng = np.random.default_rng(13)
    q = rng.uniform(-1.0, 1.0, 20)
    plant.SetPositions(context, q)
    res = ev.Calc(context)
    mats = ev.CalcMatrices(context)
    assert mats.M.shape == (20, 20) and mats.J_links.shape == (19, 2, 20)
    np.testing.assert_allclose(mats.M, mass_matrix(q, 0.1, 3.0, 0.5, 3.0 * 0.01 / 12), rtol=1e-10, atol=1e-12)
    assert res.drm.rank.tolist() == [2] * 17 + [1, 1]  # links 1 and n-1 are segments
    assert np.all(res.drm.measure > 0)
    # batch over positions equals one at a time
    Q = rng.uniform(-1.0, 1.0, (3, 20))
    batch = ev.CalcAtPositions(context, Q)
    for k in range(3):
        plant.SetPositions(context, Q[k])
        np.testing.assert_allclose(batch.drm.measure[k], ev.Calc(context).drm.measure, rtol=1e-9)


def test_evaluator_rejects_bad_setup():
    params = FourLinkParams()
    plant = MultibodyPlant(0.0)
    model = add_planar_arm(plant, params, 4)
    with pytest.raises(ValueError, match="finalized"):
        DrmEvaluator(plant, task=LinkPoint(plant.world_frame()), links=[LinkPoint(plant.world_frame())])
    plant.Finalize()
    frame = plant.GetBodyByName("link4", model).body_frame()
    with pytest.raises(ValueError, match="at least one"):
        DrmEvaluator(plant, task=LinkPoint(frame), links=[])
    with pytest.raises(ValueError, match="p_FQ"):
        LinkPoint(frame, np.zeros(2))
