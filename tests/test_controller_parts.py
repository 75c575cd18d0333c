"""Each named part of the augmented controller alone, on a hand-made tick; the joint-PD driver.

The parts (systems/controller_parts.py) are checked against closed forms or
a second method (a welded reference model, the plant's own forward
kinematics), without the controller system around them.
"""

import dataclasses
import math

import numpy as np
import pytest

from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.multibody.plant import MultibodyPlant

from controller_fixture import welded_gravity_torques
from models.humanoid import add_humanoid, standing_positions
from systems.controller_parts import (
    GravityCompensation, GravityCompensationConfig, HeadSpeedDamping, HeadSpeedDampingConfig,
    HumanoidLayout, KneePd, KneePdConfig,
    PushOff, PushOffConfig, SoleClip, SoleClipConfig, SwingAnkleLevel, SwingAnkleLevelConfig,
    SupportKneeSpring, SupportKneeSpringConfig, SwingLegPlanner, SwingLegPlannerConfig,
    TrunkUpright, TrunkUprightConfig)
from systems.gait_state import FootEvidence, GaitStateParams, initial_report
from systems.joint_pd import (
    JOINT_PD_GROUPS, JointPdDriverConfig, JointPdGains, apply_joint_pd_driver)
from systems.support_rooted import SupportRootedDynamics
from systems.vls_law import Tick


@pytest.fixture(scope="module")
def model():
    plant, humanoid, _ = _free()
    return plant, humanoid, HumanoidLayout(plant, humanoid), SupportRootedDynamics(plant, humanoid)


def _free():
    plant = MultibodyPlant(time_step=1e-3)
    humanoid = add_humanoid(plant)
    plant.Finalize()
    return plant, humanoid, None


def _stance(plant, humanoid, *, pitch=0.05, pitch_rate=0.0):
    """Right leg straight (support), left leg behind with its knee bent."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, humanoid, knee=0.0))
    for name, angle in (("left_hip", 0.25), ("left_knee", 0.3), ("base_pitch", pitch)):
        plant.GetJointByName(name).set_angle(context, angle)
    base_z = plant.GetJointByName("base_z")
    base_z.set_translation(context, base_z.get_translation(context) - 0.06)
    plant.GetJointByName("base_pitch").set_angular_rate(context, pitch_rate)
    return context


def _flat_soles_leaning(plant, humanoid):
    """Both soles flat (as the welded reference model has them), the body leaning 0.1 rad forward."""
    context = _stance(plant, humanoid, pitch=0.1)
    for name, angle in (("left_hip", 0.0), ("left_knee", 0.0), ("left_ankle", -0.1),
                        ("right_ankle", -0.1)):
        plant.GetJointByName(name).set_angle(context, angle)
    return context


def _tick(model, context, *, t=0.2, t1=0.0, swing_load=0.0, swing_contact=None,
          support_load=600.0, toe_pivot=False, swing_start_x=0.0, support_heel=True):
    plant, humanoid, _, dynamics = model
    in_contact = swing_load > 0 if swing_contact is None else swing_contact
    report = dataclasses.replace(
        initial_report(GaitStateParams(initial_support_side="right")),
        support_side="right", swing_side="left", t1=t1, toe_pivot=toe_pivot,
        evidence={"left": FootEvidence(heel_contact=in_contact, normal_force=swing_load),
                  "right": FootEvidence(heel_contact=support_heel, toe_contact=True,
                                        normal_force=support_load)})
    return Tick(t=t, x=plant.GetPositionsAndVelocities(context), plant=plant,
                plant_context=context, report=report, X_HR=RigidTransform(), dynamics=dynamics,
                head_x_reference=0.0, swing_start_x=swing_start_x)


def _row(plant, name):
    return plant.GetJointActuatorByName(name).input_start()


def test_gravity_compensation_is_the_welded_models_gravity_without_the_swing_leg(model):
    plant, humanoid, layout, _ = model
    context = _flat_soles_leaning(plant, humanoid)
    tick = _tick(model, context)
    part = GravityCompensation(GravityCompensationConfig(enabled=True, fraction=0.5), layout)
    u = np.zeros(plant.num_actuators())
    norm = part.add_to(u, tick)
    reference, tau_g = welded_gravity_torques(plant, humanoid, context, "right")
    for name in humanoid.actuated_joint_names:
        expected = 0.0 if name.startswith("left_") else -0.5 * tau_g[
            reference.GetJointByName(name).velocity_start()]
        assert u[_row(plant, name)] == pytest.approx(expected, abs=1e-9), name
    assert norm == pytest.approx(np.linalg.norm(u), rel=1e-12)
    assert norm > 10.0  # it holds real weight


def test_gravity_compensation_support_ankle_switch(model):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    u = {}
    for support_ankle in (True, False):
        part = GravityCompensation(GravityCompensationConfig(
            enabled=True, support_ankle=support_ankle), layout)
        u[support_ankle] = np.zeros(plant.num_actuators())
        part.add_to(u[support_ankle], _tick(model, context))
    ankle = _row(plant, "right_ankle")
    assert u[False][ankle] == 0.0 and abs(u[True][ankle]) > 1.0
    others = np.arange(plant.num_actuators()) != ankle
    np.testing.assert_array_equal(u[True][others], u[False][others])


@pytest.mark.parametrize("load,measured,expected_share", [
    ("weight", 200.0, 1.0), ("measured", 200.0, None), ("lesser", 5000.0, 1.0)])
def test_sole_clip_limits_from_the_sole_geometry(model, load, measured, expected_share):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    part = SoleClip(SoleClipConfig(enabled=True, fraction=0.8, heel_fraction=0.3, load=load),
                    layout)
    weight = layout.weight
    share = measured / weight if expected_share is None else expected_share
    heel, toe = -humanoid.p_FootHeel[0], humanoid.p_FootToe[0]
    ankle = _row(plant, "right_ankle")
    for demand, limit in ((+1e4, share * weight * toe * 0.8), (-1e4, -share * weight * heel * 0.3)):
        u = np.zeros(plant.num_actuators())
        u[ankle] = demand
        part.add_to(u, _tick(model, context, support_load=measured))
        assert u[ankle] == pytest.approx(limit, rel=1e-12)
    u = np.full(plant.num_actuators(), 3.0)
    part.add_to(u, _tick(model, context, support_load=measured))
    assert np.all(u == 3.0)  # within the reach: untouched


@pytest.mark.parametrize("elapsed,toe_pivot,on", [(0.10, False, False), (0.28, False, False),
                                                  (0.31, False, True), (0.05, True, True)])
def test_push_off_starts_at_its_phase_of_the_swing_path(model, elapsed, toe_pivot, on):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    # Starts 0.05 + 0.6 * 0.4 = 0.29 s after t1.
    part = PushOff(PushOffConfig(enabled=True, torque_nm=7.0, phase=0.6), layout,
                   path_duration_s=0.4, lift_delay_s=0.05)
    assert part.start_s == pytest.approx(0.29)
    u = np.zeros(plant.num_actuators())
    part.add_to(u, _tick(model, context, t=1.0 + elapsed, t1=1.0, toe_pivot=toe_pivot))
    assert u[_row(plant, "right_ankle")] == (7.0 if on else 0.0)
    assert np.count_nonzero(u) == (1 if on else 0)


def test_trailing_push_off_during_the_lift_delay_while_the_foot_touches(model):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    part = PushOff(PushOffConfig(enabled=True, torque_nm=7.0, trailing=True,
                                 trailing_torque_nm=25.0), layout,
                   path_duration_s=0.4, lift_delay_s=0.05)
    for t, touching, expected in ((0.03, True, 25.0), (0.03, False, 0.0), (0.06, True, 0.0)):
        u = np.zeros(plant.num_actuators())
        part.add_to(u, _tick(model, context, t=t, swing_load=100.0, swing_contact=touching))
        assert u[_row(plant, "left_ankle")] == expected


@pytest.mark.parametrize("in_contact", [False, True])
def test_swing_ankle_level_turns_the_sole_toward_its_target(model, in_contact):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    X_WF = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("left_foot"))
    R = X_WF.rotation().matrix()
    pitch = math.atan2(R[0, 2], R[0, 0])
    assert abs(pitch) > 0.05  # the bent swing leg tilts its sole
    part = SwingAnkleLevel(SwingAnkleLevelConfig(enabled=True, toe_up_rad=0.02, kp=300.0,
                                                 max_nm=1e3), layout)
    u = np.zeros(plant.num_actuators())
    part.add_to(u, _tick(model, context, swing_load=50.0 if in_contact else 0.0))
    expected = 0.0 if in_contact else 300.0 * (-0.02 - pitch)
    assert u[_row(plant, "left_ankle")] == pytest.approx(expected, abs=1e-9)
    clipped = SwingAnkleLevel(SwingAnkleLevelConfig(enabled=True, kp=300.0, max_nm=1.0), layout)
    u = np.zeros(plant.num_actuators())
    clipped.add_to(u, _tick(model, context))
    assert abs(u[_row(plant, "left_ankle")]) == 1.0


def test_support_knee_spring_acts_on_the_support_knee_only(model):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    knee = plant.GetJointByName("right_knee")  # the support knee of _tick
    knee.set_angle(context, 0.1)
    knee.set_angular_rate(context, -0.4)
    part = SupportKneeSpring(SupportKneeSpringConfig(
        enabled=True, stiffness_nm_per_rad=90.0, flexion_rad=0.25, damping_nms_per_rad=2.0),
        layout)
    u = np.full(plant.num_actuators(), 1.5)
    part.add_to(u, _tick(model, context))
    # -k (theta - theta_0) - d theta_dot, flexing the straighter-than-rest knee.
    expected = -90.0 * (0.1 - 0.25) - 2.0 * (-0.4)
    assert expected == pytest.approx(14.3)
    assert u[_row(plant, "right_knee")] == pytest.approx(1.5 + expected, abs=1e-12)
    others = np.delete(u, _row(plant, "right_knee"))
    assert np.all(others == 1.5)  # the swing knee (left, bent 0.3 rad) and all else untouched
    # At its rest angle and still, no torque; past it, a torque that extends.
    knee.set_angle(context, 0.25)
    knee.set_angular_rate(context, 0.0)
    assert part.torque(_tick(model, context)) == 0.0
    knee.set_angle(context, 0.45)
    assert part.torque(_tick(model, context)) == pytest.approx(-18.0)


def _welded_camera_point_x(plant, humanoid, context, p_BC, angles=None):
    """x of the camera point in the reference model welded at the right sole (its world: the sole)."""
    reference, _ = welded_gravity_torques(plant, humanoid, context, "right")
    reference_context = reference.CreateDefaultContext()
    for name in humanoid.actuated_joint_names:
        angle = plant.GetJointByName(name).get_angle(context) if angles is None else angles[name]
        reference.GetJointByName(name).set_angle(reference_context, angle)
    head = reference.GetBodyByName("head")
    return reference, reference_context, float(
        reference.EvalBodyPoseInWorld(reference_context, head).multiply(p_BC)[0])


def test_head_speed_damping_measures_the_camera_speed_from_the_encoders_alone(model):
    plant, humanoid, layout, _ = model
    context = _flat_soles_leaning(plant, humanoid)
    # Joint rates of a support leg extending and a trunk pitching forward.
    rates = {"right_ankle": 0.8, "right_knee": -0.6, "right_hip": 0.4, "waist_pitch": 0.3,
             "neck": -0.2, "left_hip": 1.1, "left_knee": -0.9}
    for name, rate in rates.items():
        plant.GetJointByName(name).set_angular_rate(context, rate)
    head = plant.GetBodyByName("head")
    p_BC = np.array([0.05, 0.0, 0.10])
    part = HeadSpeedDamping(HeadSpeedDampingConfig(
        enabled=True, damping_ns_per_m=200.0, reference_speed_mps=0.6), layout,
        head_body=head, p_BC=p_BC)
    # Independent: a central finite difference of the camera point's position
    # relative to the support sole, the reference model welded there, with
    # the joints advanced along their rates.
    h = 1e-6
    angles = {name: plant.GetJointByName(name).get_angle(context)
              for name in humanoid.actuated_joint_names}
    ahead = {n: a + h * rates.get(n, 0.0) for n, a in angles.items()}
    behind = {n: a - h * rates.get(n, 0.0) for n, a in angles.items()}
    v_expected = (_welded_camera_point_x(plant, humanoid, context, p_BC, ahead)[2]
                  - _welded_camera_point_x(plant, humanoid, context, p_BC, behind)[2]) / (2 * h)
    assert abs(v_expected) > 0.3  # the test moves the camera
    speed = part.camera_speed(_tick(model, context))
    assert speed == pytest.approx(v_expected, abs=1e-6)
    # No truth of the floating base: the base's own rates (the whole robot
    # sliding forward at 0.9 m/s, pitching at 0.5 rad/s, which the plant's
    # world velocity of the head would carry) do not reach the measure, in
    # the flat chain nor in the toe-pivot chain (whose q1 rate, the foot's
    # pitch rate, no encoder measures).
    plant.GetJointByName("base_x").set_translation_rate(context, 0.9)
    plant.GetJointByName("base_pitch").set_angular_rate(context, 0.5)
    V_WH = plant.EvalBodySpatialVelocityInWorld(context, head)
    p_HoC_W = plant.EvalBodyPoseInWorld(context, head).rotation().multiply(p_BC)
    world_speed = V_WH.translational()[0] + np.cross(V_WH.rotational(), p_HoC_W)[0]
    assert abs(world_speed - speed) > 0.5
    assert part.camera_speed(_tick(model, context)) == pytest.approx(speed, abs=1e-9)
    assert part.camera_speed(_tick(model, context, toe_pivot=True)) == pytest.approx(
        speed, abs=1e-9)
    # With the support foot still (the plant's velocities those of the chain,
    # v = T v_c), the measure is the camera point's true world speed.
    chain = _tick(model, context).chain
    plant.SetVelocities(context, chain.T @ chain.v)
    V_WH = plant.EvalBodySpatialVelocityInWorld(context, head)
    world_speed = V_WH.translational()[0] + np.cross(V_WH.rotational(), p_HoC_W)[0]
    assert world_speed == pytest.approx(speed, abs=1e-9)


def test_head_speed_damping_is_a_horizontal_force_at_the_camera_through_the_welded_jacobian(model):
    plant, humanoid, layout, _ = model
    context = _flat_soles_leaning(plant, humanoid)
    # The support leg extending and the trunk pitching forward; the base
    # translating and pitching as well (not seen by the measure).
    for name, rate in (("right_ankle", -2.4), ("right_knee", 1.6), ("waist_pitch", -1.0)):
        plant.GetJointByName(name).set_angular_rate(context, rate)
    plant.GetJointByName("base_x").set_translation_rate(context, 0.9)
    head = plant.GetBodyByName("head")
    p_BC = np.array([0.05, 0.0, 0.10])
    part = HeadSpeedDamping(HeadSpeedDampingConfig(
        enabled=True, damping_ns_per_m=200.0, reference_speed_mps=0.6), layout,
        head_body=head, p_BC=p_BC)
    tick = _tick(model, context)
    # The welded reference model: its Jacobian at the camera point.
    reference, reference_context, _ = _welded_camera_point_x(plant, humanoid, context, p_BC)
    J = reference.CalcJacobianTranslationalVelocity(
        reference_context, JacobianWrtVariable.kV, reference.GetBodyByName("head").body_frame(),
        p_BC, reference.world_frame(), reference.world_frame())
    v_joints = np.zeros(reference.num_velocities())
    for name in humanoid.actuated_joint_names:
        v_joints[reference.GetJointByName(name).velocity_start()] = \
            plant.GetJointByName(name).get_angular_rate(context)
    v_expected = float(J[0] @ v_joints)
    assert part.camera_speed(tick) == pytest.approx(v_expected, abs=1e-9)
    F = -200.0 * (v_expected - 0.6)
    assert part.force(part.camera_speed(tick)) == pytest.approx(F, abs=1e-7)
    assert F < -50.0  # faster than the reference: pushed back
    u = np.full(plant.num_actuators(), 1.5)
    part.add_to(u, tick, speed=v_expected)
    # J^T F of the reference model welded at the right sole.
    for name in humanoid.actuated_joint_names:
        expected = 0.0 if name.startswith("left_") else J[0, reference.GetJointByName(
            name).velocity_start()] * F
        assert u[_row(plant, name)] - 1.5 == pytest.approx(expected, abs=1e-7), name
    # A forward force at the head pulls back through the support ankle (dorsiflexion).
    assert abs(u[_row(plant, "right_ankle")] - 1.5) > 20.0
    # At the reference speed, no torque: the joint rates scaled to it.
    for name, rate in (("right_ankle", -2.4), ("right_knee", 1.6), ("waist_pitch", -1.0)):
        plant.GetJointByName(name).set_angular_rate(context, rate * 0.6 / v_expected)
    tick = _tick(model, context)
    assert part.camera_speed(tick) == pytest.approx(0.6, abs=1e-12)
    u = np.zeros(plant.num_actuators())
    part.add_to(u, tick, speed=part.camera_speed(tick))
    np.testing.assert_allclose(u, 0.0, atol=1e-9)


def test_head_speed_damping_low_passes_its_measure_with_the_time_constant(model):
    plant, humanoid, layout, _ = model
    context = _flat_soles_leaning(plant, humanoid)
    plant.GetJointByName("right_ankle").set_angular_rate(context, -0.7)
    head = plant.GetBodyByName("head")

    def part(tau):
        return HeadSpeedDamping(HeadSpeedDampingConfig(
            enabled=True, damping_ns_per_m=200.0, speed_filter_time_constant_s=tau), layout,
            head_body=head, p_BC=np.zeros(3))

    tick = _tick(model, context)
    measured = part(0.03).camera_speed(tick)
    assert measured > 0.5  # the ankle's rate times the head's 1.5 m lever
    # tau = 0: the raw measure, whatever came before.
    assert part(0.0).filtered_speed(-3.0, tick, 0.003) == measured
    # A step from 0 held for n ticks: 1 - (tau / (tau + T))^n of the step
    # (backward Euler); after one time constant (10 ticks of 3 ms) 61.4 %,
    # close to the continuous filter's 1 - 1/e = 63.2 %.
    filtered = part(0.03)
    v = 0.0
    for n in range(1, 31):
        v = filtered.filtered_speed(v, tick, 0.003)
        assert v == pytest.approx(measured * (1.0 - (0.03 / 0.033) ** n), rel=1e-12)
        if n == 10:
            assert v / measured == pytest.approx(0.6145, abs=1e-4)
    # Off the flat foot (on its toe: the paper's q1, which no encoder sees)
    # the filter holds its value, whatever the joints do.
    on_toe = _tick(model, context, toe_pivot=True, support_heel=False)
    assert not filtered.measure_holds(on_toe) and filtered.measure_holds(tick)
    assert filtered.filtered_speed(0.25, on_toe, 0.003) == 0.25
    assert part(0.0).filtered_speed(0.25, on_toe, 0.003) == 0.25
    with pytest.raises(ValueError, match="speed_filter_time_constant_s"):
        part(-0.01)


def test_trunk_upright_makes_the_support_hip_pd_a_pelvis_pitch_pd(model):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid, pitch=0.07, pitch_rate=-0.3)
    nu = plant.num_actuators()
    desired = np.full(2 * nu, np.nan)
    part = TrunkUpright(TrunkUprightConfig(enabled=True, pitch_rad=0.02), layout)
    tick = _tick(model, context)
    part.write_sampled(desired, tick)
    part.write_targets(desired, tick)
    hip, left_hip = plant.GetJointByName("right_hip"), plant.GetJointByName("left_hip")
    # The PD torque kp (q_d - q) + kd (v_d - v) = kp (pitch - 0.02) + kd pitch_rate.
    assert desired[_row(plant, "right_hip")] - hip.get_angle(context) == pytest.approx(0.05)
    assert desired[nu + _row(plant, "right_hip")] - hip.get_angular_rate(context) == \
        pytest.approx(-0.3)
    assert desired[_row(plant, "left_hip")] == left_hip.get_angle(context)  # passive
    assert np.isnan(desired[_row(plant, "neck")])  # not its business


@pytest.mark.parametrize("t,load,ahead_rule,expected", [
    (0.1, 0.0, False, 0.8),     # flexing, unloaded
    (0.6, 0.0, False, 0.0),     # after the flexion time: extended
    (0.1, 400.0, False, 0.15),  # loaded: the landing target
    (0.1, 0.0, True, 0.0),      # the swing foot is already past the mid-swing point
])
def test_knee_pd_targets(model, t, load, ahead_rule, expected):
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    nu = plant.num_actuators()
    part = KneePd(KneePdConfig(
        enabled=True, swing_flexion_rad=0.8, swing_duration_s=0.45, unload_fraction=0.25,
        extend_when_loaded=True, landing_flexion_rad=0.15, extend_at_mid_swing=ahead_rule,
        extend_ahead_m=-1.0), layout, path_follows_unloaded_swing=False)
    desired = np.full(2 * nu, np.nan)
    part.write_targets(desired, _tick(model, context, t=t, swing_load=load))
    assert desired[_row(plant, "left_knee")] == expected
    assert desired[nu + _row(plant, "left_knee")] == 0.0
    assert desired[_row(plant, "right_knee")] == 0.0  # support knee straight


def test_swing_leg_planner_targets_put_the_ankle_on_the_path(model):
    """Forward kinematics of the plant at the planner's hip and knee: the ankle is on the path."""
    plant, humanoid, layout, _ = model
    context = _stance(plant, humanoid)
    config = SwingLegPlannerConfig(enabled=True, duration_s=0.4, landing_ahead_m=0.2,
                                   speed_gain_s=0.0, clearance_m=0.06, press_m=0.01)
    part = SwingLegPlanner(config, layout, unload_fraction=0.25)
    start_x = float(plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("left_foot"))
                    .translation()[0])
    nu = plant.num_actuators()
    waist_x = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("waist")).translation()[0]
    for elapsed in (0.1, 0.2, 0.3):
        desired = np.full(2 * nu, np.nan)
        part.write_targets(desired, _tick(model, context, t=elapsed, swing_start_x=start_x))
        moved = _stance(plant, humanoid)
        for joint in ("left_hip", "left_knee"):
            plant.GetJointByName(joint).set_angle(moved, desired[_row(plant, joint)])
        p = plant.EvalBodyPoseInWorld(moved, plant.GetBodyByName("left_foot")).translation()
        s = elapsed / 0.4
        blend = 0.5 * (1.0 - math.cos(math.pi * s))
        expected = (start_x + blend * (waist_x + 0.2 - start_x),
                    layout.ankle_standing_height + 0.06 * math.sin(math.pi * s))
        np.testing.assert_allclose([p[0], p[2]], expected, atol=1e-9)
    # Loaded: the planner leaves the leg alone.
    desired = np.full(2 * nu, np.nan)
    part.write_targets(desired, _tick(model, context, t=0.2, swing_load=400.0,
                                      swing_start_x=start_x))
    assert np.isnan(desired[_row(plant, "left_hip")])


def test_joint_pd_driver_sets_the_gains_before_finalize():
    plant = MultibodyPlant(time_step=1e-3)
    humanoid = add_humanoid(plant)
    config = JointPdDriverConfig(gains={"left_knee": JointPdGains(kp=150.0, kd=5.0),
                                        "neck": JointPdGains(kp=200.0, kd=10.0)})
    names = apply_joint_pd_driver(plant, humanoid.model_instance, config)
    assert names == ("left_knee", "neck")
    plant.Finalize()
    gains = plant.GetJointActuatorByName("left_knee").get_controller_gains()
    assert (gains.p, gains.d) == (150.0, 5.0)
    assert not plant.GetJointActuatorByName("right_knee").has_controller()
    with pytest.raises(ValueError, match="before the plant is finalized"):
        apply_joint_pd_driver(plant, humanoid.model_instance, config)


def test_joint_pd_driver_groups_zero_entries_and_a_joint_named_twice():
    plant = MultibodyPlant(time_step=1e-3)
    humanoid = add_humanoid(plant)
    config = JointPdDriverConfig(gains={
        "knees": JointPdGains(kp=308.0, kd=10.0), "hips": JointPdGains(kp=0.0, kd=0.0),
        "neck": JointPdGains(kp=200.0, kd=10.0)})
    names = apply_joint_pd_driver(plant, humanoid.model_instance, config)
    # The group expands to its joints; a zero entry puts no PD on its joints.
    assert set(names) == {"left_knee", "right_knee", "neck"}
    assert set(JOINT_PD_GROUPS["knees"]) == {"left_knee", "right_knee"}
    plant.Finalize()
    for name in ("left_knee", "right_knee"):
        gains = plant.GetJointActuatorByName(name).get_controller_gains()
        assert (gains.p, gains.d) == (308.0, 10.0)
    for name in ("left_hip", "right_hip", "waist_pitch"):
        assert not plant.GetJointActuatorByName(name).has_controller()
    twice = JointPdDriverConfig(gains={"posture": JointPdGains(kp=1.0),
                                       "neck": JointPdGains(kp=2.0)})
    with pytest.raises(ValueError, match=r"joint_pd.gains.neck: joint 'neck' is already given "
                                         r"by joint_pd.gains.posture"):
        twice.joint_gains()
