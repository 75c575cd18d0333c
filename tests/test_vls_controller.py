"""The VLS controller (systems.vls_law.VlsLaw and its augmented subclass) against eq. 30-33 computed independently (welded reference models)."""

import dataclasses
import math

import numpy as np
import pytest

from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from models.humanoid import add_humanoid, standing_positions
from controller_fixture import fixed_controller, welded_gravity_torques
from systems.gait_state import GaitStateParams, initial_report
from systems.controller_parts import (
    GravityCompensationConfig, KneePdConfig, SupportKneeSpringConfig, SwingAnkleLevelConfig,
    TrunkUprightConfig)
from systems.vls_controller import (
    AugmentedVlsController, VlsControllerConfig, feedforward_torques, make_vls_controller,
    sagittal_pose_error)
from systems.vls_law import VlsLaw

X_WR = RigidTransform([6.0, 0.0, 1.55])


def _posture(plant, humanoid):
    """A generic standing posture (bent knees, arms and trunk off zero), both soles flat."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, humanoid, knee=0.4))
    for name, angle in (("waist_pitch", 0.1), ("upper_body_pitch", -0.05), ("neck", 0.08),
                        ("waist_roll", 0.05), ("left_shoulder", -0.3), ("right_elbow", -0.4)):
        joint = plant.GetJointByName(name)
        joint.set_angle(context, angle)
    rng = np.random.default_rng(1)
    plant.SetVelocities(context, 0.1 * rng.standard_normal(plant.num_velocities()))
    return context


def _controller(plant, humanoid, support_rooted, config, report, context, X_HR, t):
    return fixed_controller(plant, humanoid, support_rooted, config, report, context, X_HR,
                            X_WR, t)


def _report(support, t1=0.0, toe_pivot=False):
    base = initial_report(GaitStateParams(initial_support_side=support))
    return dataclasses.replace(base, support_side=support,
                               swing_side="left" if support == "right" else "right",
                               t1=t1, toe_pivot=toe_pivot)


def _reference_jacobian(plant, humanoid, context, support, toe_pivot):
    """Head (pitch, x, z) Jacobian of a separately built model rooted at the support foot."""
    ref = MultibodyPlant(time_step=0.0)
    ref_h = add_humanoid(ref, weld_foot=support, toe_pivot=toe_pivot)
    ref.Finalize()
    rc = ref.CreateDefaultContext()
    for name in humanoid.actuated_joint_names:
        ref.GetJointByName(name).set_angle(rc, plant.GetJointByName(name).get_angle(context))
    head = ref.GetBodyByName("head")
    J = ref.CalcJacobianSpatialVelocity(rc, JacobianWrtVariable.kV, head.body_frame(),
                                        np.zeros(3), ref.world_frame(), ref.world_frame())
    J = J[[1, 3, 5], :]
    names = list(humanoid.actuated_joint_names) + (["toe_pivot"] if toe_pivot else [])
    columns = {n: ref.GetJointByName(n).velocity_start() for n in names}
    # The welded model's world differs from the free one by a translation only
    # (both soles flat): rows (pitch, x, z) in world axes are the same.
    return J, columns


def _paper_dpsi(plant, context, config):
    """dpsi from the plant's own head pose and the desired pose, without the sensor path."""
    head = plant.GetBodyByName("head")
    X_WH = plant.EvalBodyPoseInWorld(context, head)
    x_d = X_WH.translation()[0] + config.desired_head_lead_m
    R_WHd = RotationMatrix.MakeYRotation(config.desired_head_pitch_rad)
    R_err = R_WHd.multiply(X_WH.rotation().inverse())  # H -> Hd, world axes
    aa = R_err.ToAngleAxis()
    w = aa.axis() * aa.angle()
    p_err = np.array([x_d, 0.0, config.desired_head_height_m]) - X_WH.translation()
    return np.array([w[1], p_err[0], p_err[2]]), X_WH


@pytest.mark.parametrize("support,toe_pivot", [("right", False), ("left", False), ("right", True)])
def test_head_torque_matches_eq31_with_reference_jacobian(free_model, support, toe_pivot):
    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    config = VlsControllerConfig(
        mode="paper", kp=[20.0, 290.0, 1100.0], desired_head_rule="fixed",
        desired_head_lead_m=0.12, desired_head_height_m=1.50, desired_head_pitch_rad=0.05,
        hip_feedforward_amplitude_nm=0.0, waist_feedforward_amplitude_nm=0.0)
    dpsi, X_WH = _paper_dpsi(plant, context, config)
    X_HR = X_WH.inverse().multiply(X_WR)
    controller, c = _controller(plant, humanoid, support_rooted, config,
                                _report(support, toe_pivot=toe_pivot), context, X_HR, 0.0)
    np.testing.assert_allclose(controller.GetOutputPort("head_error").Eval(c), dpsi, atol=1e-10)

    J, columns = _reference_jacobian(plant, humanoid, context, support, toe_pivot)
    tau = J.T @ (np.array(config.kp) * dpsi)
    u = controller.GetOutputPort("actuation").Eval(c)
    assert np.abs(u).max() > 5.0  # a real lifting torque, not a trivial zero
    for index in plant.GetJointActuatorIndices(humanoid.model_instance):
        actuator = plant.get_joint_actuator(index)
        expected = tau[columns[actuator.joint().name()]]
        assert u[actuator.input_start()] == pytest.approx(expected, abs=1e-8), actuator.name()
    # The swing leg is not between the support foot and the head: no torque.
    swing = "left" if support == "right" else "right"
    for joint in ("hip", "knee", "ankle"):
        row = plant.GetJointActuatorByName(f"{swing}_{joint}").input_start()
        assert u[row] == pytest.approx(0.0, abs=1e-12)


def test_pose_error_frame_and_sign():
    # Desired head 0.1 m ahead and 0.2 m above the head, same orientation;
    # the head pitched by 0.3 rad: the error in world axes is (-0.3, 0.1, 0.2).
    X_WH = RigidTransform(RotationMatrix.MakeYRotation(0.3), [1.0, 0.2, 1.3])
    X_WHd = RigidTransform(RotationMatrix(), [1.1, 0.2, 1.5])
    X_WR_tilted = RigidTransform(RollPitchYaw(0.0, 0.0, 0.4), [5.0, 1.0, 1.0])
    X_HR = X_WH.inverse().multiply(X_WR_tilted)
    X_HdR = X_WHd.inverse().multiply(X_WR_tilted)
    dpsi = sagittal_pose_error(X_HR, X_HdR, X_WR_tilted.rotation())
    np.testing.assert_allclose(dpsi, [-0.3, 0.1, 0.2], atol=1e-12)


def test_feedforward_timing_and_signs(free_model):
    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    T, A5, A11, t1 = 1.85, 20.0, 50.0, 0.7
    config = VlsControllerConfig(mode="paper", kp=[0.0, 0.0, 0.0])
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    cases = [(t1, -A5, 0.0), (t1 + T / 4, 0.0, A11), (t1 + T / 2, A5, 0.0), (t1 + 3 * T / 4, 0.0, -A11)]
    for support in ("right", "left"):
        swing = "left" if support == "right" else "right"
        sign = 1.0 if support == "right" else -1.0
        for t, hip, waist in cases:
            controller, c = _controller(plant, humanoid, support_rooted, config,
                                        _report(support, t1=t1), context, X_HR, t)
            u = controller.GetOutputPort("actuation").Eval(c)
            # "flexion": a positive tau_t5 swings the thigh forward = negative model torque.
            assert u[plant.GetJointActuatorByName(f"{swing}_hip").input_start()] == pytest.approx(
                hip, abs=1e-9)
            assert u[plant.GetJointActuatorByName(f"{support}_hip").input_start()] == pytest.approx(
                0.0, abs=1e-9)
            assert u[plant.GetJointActuatorByName("waist_roll").input_start()] == pytest.approx(
                sign * waist, abs=1e-9)
    assert feedforward_torques(t1, t1, "left", hip_amplitude=A5, waist_amplitude=A11,
                               period=T) == pytest.approx((A5, 0.0))


def test_gravity_compensation_matches_welded_reference(free_model):
    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    zero = dict(kp=[0.0, 0.0, 0.0], hip_feedforward_amplitude_nm=0.0,
                waist_feedforward_amplitude_nm=0.0)
    augmented = VlsControllerConfig(
        mode="augmented", gravity_compensation=GravityCompensationConfig(enabled=True), **zero)
    controller, c = _controller(plant, humanoid, support_rooted, augmented,
                                _report("right"), context, X_HR, 0.0)
    u = controller.GetOutputPort("actuation").Eval(c)
    ref, tau_g = welded_gravity_torques(plant, humanoid, context, "right")
    for name in humanoid.actuated_joint_names:
        expected = -tau_g[ref.GetJointByName(name).velocity_start()]
        if name.startswith("left_"):  # the swing leg keeps its weight (default)
            expected = 0.0
        row = plant.GetJointActuatorByName(name).input_start()
        assert u[row] == pytest.approx(expected, abs=1e-8), name
    assert abs(u[plant.GetJointActuatorByName("right_ankle").input_start()]) > 1.0
    # Paper mode ignores every switch.
    paper = dataclasses.replace(augmented, mode="paper")
    controller, c = _controller(plant, humanoid, support_rooted, paper,
                                _report("right"), context, X_HR, 0.0)
    np.testing.assert_allclose(controller.GetOutputPort("actuation").Eval(c), 0.0, atol=1e-12)


def test_ports_and_bad_config(free_model):
    plant, humanoid, _ = free_model
    names = {}
    for mode in ("paper", "augmented"):
        controller = make_vls_controller(
            plant=plant, humanoid=humanoid,
            config=VlsControllerConfig(mode=mode, knee_pd=KneePdConfig(enabled=True)),
            X_WR=X_WR, gait_report_model=_report("right"))
        inputs = {controller.get_input_port(i).get_name()
                  for i in range(controller.num_input_ports())}
        names[mode] = {controller.get_output_port(i).get_name()
                       for i in range(controller.num_output_ports())}
        assert inputs == {"X_HR", "gait_report", "state"}
        # mode paper is the law's system and nothing else (its switches ignored).
        assert type(controller) is (VlsLaw if mode == "paper" else AugmentedVlsController)
    assert names["paper"] == {"actuation", "head_error", "torque_terms", "desired_head"}
    assert names["augmented"] == names["paper"] | {"pd_desired_state"}
    with pytest.raises(ValueError, match="desired_head_rule"):
        make_vls_controller(plant=plant, humanoid=humanoid,
                            config=VlsControllerConfig(desired_head_rule="teleport"), X_WR=X_WR,
                            gait_report_model=_report("right"))
    with pytest.raises(ValueError, match="controller.mode"):
        make_vls_controller(plant=plant, humanoid=humanoid,
                            config=VlsControllerConfig(mode="clever"), X_WR=X_WR,
                            gait_report_model=_report("right"))


@pytest.mark.parametrize("t", [0.1, 0.6])
def test_drake_pd_desired_state(free_model, t):
    """trunk_upright, knee_pd and the posture (initial angle) targets, from hand formulas."""
    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    plant.GetJointByName("base_pitch").set_angle(context, 0.07)
    plant.GetJointByName("base_pitch").set_angular_rate(context, -0.3)
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    config = VlsControllerConfig(
        mode="augmented", trunk_upright=TrunkUprightConfig(enabled=True, pitch_rad=0.02),
        knee_pd=KneePdConfig(enabled=True, support_straight=True, swing_flexion_rad=0.8,
                             swing_duration_s=0.45))
    controller, c = _controller(plant, humanoid, support_rooted, config, _report("right"),
                                context, X_HR, t)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)
    nu = plant.num_actuators()

    def row(name):
        return plant.GetJointActuatorByName(name).input_start()

    hip = plant.GetJointByName("right_hip")
    assert desired[row("right_hip")] == pytest.approx(hip.get_angle(context) + 0.07 - 0.02)
    assert desired[nu + row("right_hip")] == pytest.approx(hip.get_angular_rate(context) - 0.3)
    left_hip = plant.GetJointByName("left_hip")
    assert desired[row("left_hip")] == pytest.approx(left_hip.get_angle(context))
    assert desired[nu + row("left_hip")] == pytest.approx(left_hip.get_angular_rate(context))
    assert desired[row("right_knee")] == 0.0
    assert desired[row("left_knee")] == (0.8 if t < 0.45 else 0.0)
    for name in ("waist_pitch", "neck", "left_shoulder"):
        assert desired[row(name)] == pytest.approx(plant.GetJointByName(name).get_angle(context))


def _swing_foot_pitch(plant, context, side):
    R = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"{side}_foot")).rotation().matrix()
    return float(np.arctan2(R[0, 2], R[0, 0]))


@pytest.mark.parametrize("support", ["left", "right"])
def test_support_knee_spring_torque(free_model, support):
    """support_knee_spring: -k (theta - theta_0) - d theta_dot on the support knee, nothing else."""
    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)  # both knees at 0.4 rad, random rates
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    report = _report(support)
    common = dict(stiffness_nm_per_rad=90.0, flexion_rad=0.25, damping_nms_per_rad=1.5)
    u = {}
    for name, enabled in (("on", True), ("off", False)):
        config = VlsControllerConfig(mode="augmented", support_knee_spring=SupportKneeSpringConfig(
            enabled=enabled, **common))
        controller, c = _controller(plant, humanoid, support_rooted, config, report, context,
                                    X_HR, 0.2)
        u[name] = np.array(controller.GetOutputPort("actuation").Eval(c))
    knee = plant.GetJointByName(f"{support}_knee")
    expected = -90.0 * (knee.get_angle(context) - 0.25) - 1.5 * knee.get_angular_rate(context)
    assert knee.get_angle(context) == pytest.approx(0.4)
    row = plant.GetJointActuatorByName(f"{support}_knee").input_start()
    assert u["on"][row] - u["off"][row] == pytest.approx(expected, abs=1e-9)
    assert np.allclose(np.delete(u["on"] - u["off"], row), 0.0, atol=1e-9)
    # Off in every shipped config: the default part config is disabled.
    assert not VlsControllerConfig().support_knee_spring.enabled


@pytest.mark.parametrize("in_contact", [False, True])
def test_swing_ankle_level_torque(free_model, in_contact):
    """swing_ankle_level: kp (-toe_up - foot pitch) on the swing ankle only, off once the foot touches."""
    from systems.gait_state import FootEvidence

    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    ankle = plant.GetJointByName("left_ankle")
    ankle.set_angle(context, ankle.get_angle(context) + 0.3)  # swing sole pitched toe-down
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    report = _report("right")
    if in_contact:
        report = dataclasses.replace(report, evidence={
            "left": FootEvidence(heel_contact=True, normal_force=30.0),
            "right": FootEvidence(heel_contact=True, toe_contact=True, normal_force=600.0)})
    common = dict(toe_up_rad=0.05, kp=300.0, max_nm=1000.0)
    on = VlsControllerConfig(mode="augmented",
                             swing_ankle_level=SwingAnkleLevelConfig(enabled=True, **common))
    off = VlsControllerConfig(mode="augmented",
                              swing_ankle_level=SwingAnkleLevelConfig(enabled=False, **common))
    u = {}
    for name, config in (("on", on), ("off", off)):
        controller, c = _controller(plant, humanoid, support_rooted, config, report,
                                    context, X_HR, 0.2)
        u[name] = np.array(controller.GetOutputPort("actuation").Eval(c))
    row = plant.GetJointActuatorByName("left_ankle").input_start()
    expected = 0.0 if in_contact else 300.0 * (-0.05 - _swing_foot_pitch(plant, context, "left"))
    assert abs(_swing_foot_pitch(plant, context, "left")) > 0.1  # a real correction is asked for
    assert u["on"][row] - u["off"][row] == pytest.approx(expected, abs=1e-9)
    others = np.delete(u["on"] - u["off"], row)
    assert np.allclose(others, 0.0, atol=1e-9)
    # The torque limit clips.
    clipped = dataclasses.replace(
        on, swing_ankle_level=dataclasses.replace(on.swing_ankle_level, max_nm=5.0))
    controller, c = _controller(plant, humanoid, support_rooted, clipped, report, context, X_HR, 0.2)
    u_clipped = np.array(controller.GetOutputPort("actuation").Eval(c))
    assert u_clipped[row] - u["off"][row] == pytest.approx(np.clip(expected, -5.0, 5.0), abs=1e-9)


@pytest.mark.parametrize("ahead,load,expected", [
    # feet side by side (swing foot 0 m ahead of the support foot), unloaded
    (0.01, 0.0, 0.8),    # not yet 1 cm ahead: still flexing
    (-0.01, 0.0, 0.0),   # past the mid-swing point: extend
    (0.01, 400.0, 0.0),  # loaded (>= 25 % of the weight): extend and take the load
])
def test_swing_knee_mid_swing_and_loaded_extension(free_model, ahead, load, expected):
    from systems.gait_state import FootEvidence

    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    foot_x = {side: plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"{side}_foot"))
              .translation()[0] for side in ("left", "right")}
    assert foot_x["left"] == pytest.approx(foot_x["right"], abs=1e-9)
    report = dataclasses.replace(_report("right"), evidence={
        "left": FootEvidence(heel_contact=load > 0, normal_force=load),
        "right": FootEvidence(heel_contact=True, toe_contact=True, normal_force=600.0)})
    config = VlsControllerConfig(mode="augmented", knee_pd=KneePdConfig(
        enabled=True, swing_flexion_rad=0.8, swing_duration_s=0.45, extend_at_mid_swing=True,
        extend_ahead_m=ahead, extend_when_loaded=True))
    controller, c = _controller(plant, humanoid, support_rooted, config, report, context, X_HR, 0.1)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)
    assert desired[plant.GetJointActuatorByName("left_knee").input_start()] == expected
    # Without the new switches the same inputs give D's time-only rule: flexed
    # while unloaded, the knee's own sampled state while loaded.
    plain = dataclasses.replace(config, knee_pd=dataclasses.replace(
        config.knee_pd, extend_at_mid_swing=False, extend_when_loaded=False))
    controller, c = _controller(plant, humanoid, support_rooted, plain, report, context, X_HR, 0.1)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)
    knee = plant.GetJointByName("left_knee")
    assert desired[plant.GetJointActuatorByName("left_knee").input_start()] == pytest.approx(
        0.8 if load == 0.0 else knee.get_angle(context))


@pytest.mark.parametrize("slope,assumed_ground", [(0.07, "scenario"), (-0.05, "scenario"),
                                                  (0.07, "flat"), (0.0, "scenario")])
def test_head_target_height_is_above_the_assumed_ground(free_model, slope, assumed_ground):
    """Sigma_Hd is desired_head_height_m above the ground the controller assumes.

    With assumed_ground "scenario" the controller is told the scenario's
    slope: the desired head frame sits at z = h + x_d tan(slope) (the sloped
    ground through the world origin under it), and eq. 30's height error
    changes by exactly that rise; with "flat" it stays at the world height h.
    """
    plant, humanoid, support_rooted = free_model
    context = _posture(plant, humanoid)
    config = VlsControllerConfig(
        mode="paper", desired_head_rule="fixed", desired_head_lead_m=0.35,
        desired_head_height_m=1.50, assumed_ground=assumed_ground,
        hip_feedforward_amplitude_nm=0.0, waist_feedforward_amplitude_nm=0.0)
    dpsi_flat, X_WH = _paper_dpsi(plant, context, config)
    X_HR = X_WH.inverse().multiply(X_WR)
    controller, c = fixed_controller(plant, humanoid, support_rooted, config, _report("right"),
                                     context, X_HR, X_WR, 0.0, ground_slope_rad=slope)
    x_d, z_d, pitch_d = controller.GetOutputPort("desired_head").Eval(c)
    assert x_d == pytest.approx(X_WH.translation()[0] + 0.35, abs=1e-12)
    rise = math.tan(slope) * x_d if assumed_ground == "scenario" else 0.0
    assert z_d == pytest.approx(1.50 + rise, abs=1e-12)
    expected = dpsi_flat + np.array([0.0, 0.0, rise])
    np.testing.assert_allclose(controller.GetOutputPort("head_error").Eval(c), expected,
                               atol=1e-10)
    if slope != 0.0 and assumed_ground == "scenario":
        assert abs(rise) > 0.01  # the target really moved (x_d is about 0.4 m)
