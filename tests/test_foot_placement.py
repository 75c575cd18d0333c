"""Foot placement and sole terms of the VLS controller, and the pivoting initial velocity.

controller.swing_leg_planner: the swing hip and knee PD targets are checked by
forward kinematics of the plant itself (the ankle lands where the path says),
the path against its closed form; the sole limits of controller.sole_clip
against the sole's geometry and the load; the pivoting initial state
against rigid-body kinematics about the support ankle.
"""

import dataclasses
import math

import numpy as np
import pytest

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform

from controller_fixture import fixed_controller, welded_gravity_torques
from diagrams.scenario import ScenarioError, load_scenario, validate_scenario
from diagrams.walking import build_walking_diagram
from models.humanoid import standing_positions
from systems.gait_state import FootEvidence, GaitStateParams, initial_report
from systems.controller_parts import (
    GravityCompensationConfig, KneePdConfig, PushOffConfig, SoleClipConfig,
    SwingLegPlannerConfig, TrunkUprightConfig)
from systems.vls_controller import VlsControllerConfig

X_WR = RigidTransform([6.0, 0.0, 1.55])


def _stance(plant, humanoid, velocities=None):
    """Right leg straight under the body (support), left leg behind with its knee bent."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, humanoid, knee=0.0))
    for name, angle in (("left_hip", 0.25), ("left_knee", 0.3), ("base_pitch", 0.05)):
        plant.GetJointByName(name).set_angle(context, angle)
    # Pelvis 6 cm lower than on straight legs, so that the path is in reach.
    base_z = plant.GetJointByName("base_z")
    base_z.set_translation(context, base_z.get_translation(context) - 0.06)
    if velocities is not None:
        plant.SetVelocities(context, velocities)
    return context


def _evaluate(model, config, context, t, *, t1=0.0, swing_load=0.0, ground_slope_rad=0.0):
    plant, humanoid, support_rooted = model
    report = dataclasses.replace(
        initial_report(GaitStateParams(initial_support_side="right")),
        support_side="right", swing_side="left", t1=t1,
        evidence={"left": FootEvidence(heel_contact=swing_load > 0, normal_force=swing_load),
                  "right": FootEvidence(heel_contact=True, toe_contact=True, normal_force=600.0)})
    X_HR = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("head")).inverse().multiply(X_WR)
    return fixed_controller(plant, humanoid, support_rooted, config, report, context, X_HR,
                            X_WR, t, ground_slope_rad=ground_slope_rad)


def _ankle_xz(plant, context, side):
    p = plant.GetJointByName(f"{side}_ankle").frame_on_child().CalcPoseInWorld(context).translation()
    return np.array([p[0], p[2]])


def _standing_ankle_height(plant, humanoid):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, humanoid, knee=0.0))
    foot = plant.GetBodyByName("left_foot")
    heel = plant.CalcPointsPositions(context, foot.body_frame(),
                                     humanoid.p_FootHeel.reshape(3, 1), plant.world_frame())
    return float(_ankle_xz(plant, context, "left")[1] - heel[2, 0])


def _trajectory(**planner) -> VlsControllerConfig:
    """Trunk upright, knee PD and the swing-leg planner on a 0.4 s path (planner fields
    overridden by keyword)."""
    path = dict(enabled=True, duration_s=0.4, landing_ahead_m=0.2, speed_gain_s=0.1,
                reference_speed_mps=0.5, clearance_m=0.06, press_m=0.01)
    return VlsControllerConfig(
        mode="augmented", trunk_upright=TrunkUprightConfig(enabled=True),
        knee_pd=KneePdConfig(enabled=True),
        swing_leg_planner=SwingLegPlannerConfig(**dict(path, **planner)))


@pytest.mark.parametrize("elapsed,slope,assumed_ground", [
    (0.1, 0.0, "scenario"), (0.2, 0.0, "scenario"), (0.3, 0.0, "scenario"), (0.5, 0.0, "scenario"),
    (0.2, 0.06, "scenario"), (0.5, 0.06, "scenario"), (0.5, -0.06, "scenario"),
    (0.2, 0.06, "flat")])
def test_swing_foot_targets_put_the_ankle_on_the_path(free_model, elapsed, slope, assumed_ground):
    """Set the PD targets on the plant: its ankle is where the closed-form path says.

    On a slope the controller knows (assumed_ground "scenario"), the path's
    heights are above the sloped ground z = x tan(slope) under the path's x;
    with "flat" they are world heights, as on the flat ground.
    """
    plant, humanoid, _ = free_model
    v = np.zeros(plant.num_velocities())
    v[plant.GetJointByName("base_x").velocity_start()] = 0.7
    context = _stance(plant, humanoid, v)
    start = _ankle_xz(plant, context, "left")
    config = _trajectory()
    config.assumed_ground = assumed_ground
    controller, c = _evaluate(free_model, config, context, elapsed, ground_slope_rad=slope)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)

    pelvis_x = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("waist")).translation()[0]
    landing = pelvis_x + 0.2 + 0.1 * (0.7 - 0.5)
    height = _standing_ankle_height(plant, humanoid)
    s = elapsed / 0.4
    if s >= 1.0:
        expected = np.array([landing, height - 0.01])
    else:
        blend = 0.5 * (1.0 - math.cos(math.pi * s))
        expected = np.array([start[0] + blend * (landing - start[0]),
                             height + 0.06 * math.sin(math.pi * s)])
    if assumed_ground == "scenario":
        expected[1] += math.tan(slope) * expected[0]
    moved = _stance(plant, humanoid)
    for joint in ("left_hip", "left_knee"):
        plant.GetJointByName(joint).set_angle(
            moved, desired[plant.GetJointActuatorByName(joint).input_start()])
    np.testing.assert_allclose(_ankle_xz(plant, moved, "left"), expected, atol=1e-9)
    # The knee bends backward (positive), inside its range.
    assert 0.0 <= desired[plant.GetJointActuatorByName("left_knee").input_start()] < 2.0


def test_swing_foot_rates_are_the_path_derivative(free_model):
    """With the body at rest the target rates equal the finite difference of the targets."""
    plant, humanoid, _ = free_model
    context = _stance(plant, humanoid)
    config = _trajectory()
    nu = plant.num_actuators()
    rows = [plant.GetJointActuatorByName(j).input_start() for j in ("left_hip", "left_knee")]
    h = 1e-3
    controller, c = _evaluate(free_model, config, context, 0.15)
    at = controller.GetOutputPort("pd_desired_state").Eval(c)
    controller, c = _evaluate(free_model, config, context, 0.15 + h)
    later = controller.GetOutputPort("pd_desired_state").Eval(c)
    rates = at[[nu + r for r in rows]]
    np.testing.assert_allclose(rates, (later[rows] - at[rows]) / h, rtol=1e-6, atol=1e-9)
    assert np.abs(rates).max() > 0.1  # the swing is moving at mid-path


def test_swing_foot_trajectory_off_once_the_foot_is_loaded(free_model):
    plant, humanoid, _ = free_model
    context = _stance(plant, humanoid)
    config = _trajectory()
    config.knee_pd.extend_when_loaded = True
    controller, c = _evaluate(free_model, config, context, 0.2, swing_load=300.0)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)
    # Loaded: the knee rule extends the knee; the swing hip holds its own state.
    assert desired[plant.GetJointActuatorByName("left_knee").input_start()] == 0.0
    assert desired[plant.GetJointActuatorByName("left_hip").input_start()] == pytest.approx(0.25)


def test_unreachable_landing_straightens_the_leg(free_model):
    plant, humanoid, _ = free_model
    context = _stance(plant, humanoid)
    config = _trajectory(landing_ahead_m=1.5)
    controller, c = _evaluate(free_model, config, context, 0.6)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)
    assert desired[plant.GetJointActuatorByName("left_knee").input_start()] == pytest.approx(
        0.0, abs=1e-3)


def test_pivot_initial_velocity_is_a_rigid_turn_about_the_support_ankle():
    scenario = load_scenario("high_gain")
    scenario.initial.velocity_rule = "pivot_support_foot"
    scenario.initial.forward_speed_mps = 0.5
    _, handles = build_walking_diagram(scenario)
    plant = handles.plant
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, handles.humanoid.model_instance, handles.initial_state)
    support = scenario.gait.initial_support_side
    foot = plant.GetBodyByName(f"{support}_foot")
    V_foot = plant.EvalBodySpatialVelocityInWorld(context, foot)
    np.testing.assert_allclose(V_foot.get_coeffs(), 0.0, atol=1e-12)
    p_ankle = plant.GetJointByName(f"{support}_ankle").frame_on_child().CalcPoseInWorld(
        context).translation()
    waist = plant.GetBodyByName("waist")
    w = plant.EvalBodySpatialVelocityInWorld(context, waist).rotational()
    assert w[1] > 0.0
    assert plant.EvalBodySpatialVelocityInWorld(context, waist).translational()[0] == (
        pytest.approx(0.5, abs=1e-12))
    swing = handles.humanoid.other_side(support)
    for name in ("waist", "head", "upper_body", "left_hand", f"{swing}_foot"):
        body = plant.GetBodyByName(name)
        V = plant.EvalBodySpatialVelocityInWorld(context, body)
        p = plant.EvalBodyPoseInWorld(context, body).translation()
        np.testing.assert_allclose(V.rotational(), w, atol=1e-12)
        np.testing.assert_allclose(V.translational(), np.cross(w, p - p_ankle), atol=1e-12)


@pytest.mark.parametrize("change,key", [
    (lambda s: setattr(s.initial, "velocity_rule", "shove"), "initial.velocity_rule"),
    (lambda s: setattr(s.controller.trunk_upright, "enabled", False),
     "controller.swing_leg_planner.enabled"),
    (lambda s: setattr(s.controller.swing_leg_planner, "duration_s", 0.0),
     "controller.swing_leg_planner.duration_s"),
    (lambda s: setattr(s.controller.sole_clip, "load", "guess"), "controller.sole_clip.load"),
])
def test_bad_foot_placement_values_name_the_key(change, key):
    scenario = load_scenario("high_gain")
    scenario.controller.swing_leg_planner.enabled = True
    change(scenario)
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        validate_scenario(scenario)


def _total_weight(plant, humanoid):
    return plant.CalcTotalMass(plant.CreateDefaultContext(), [humanoid.model_instance]) * 9.81


def _flat_posture(plant, humanoid):
    """Both soles flat, straight legs, the body leaning 0.1 rad forward about the feet."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, humanoid, knee=0.0))
    for side in ("left", "right"):
        plant.GetJointByName(f"{side}_ankle").set_angle(context, -0.1)
    plant.GetJointByName("base_pitch").set_angle(context, 0.1)
    return context


@pytest.mark.parametrize("load_rule,support_load,heel_fraction", [
    ("weight", 600.0, -1.0), ("measured", 200.0, -1.0), ("measured", 50.0, -1.0),
    ("lesser", 200.0, -1.0), ("lesser", 2000.0, -1.0), ("weight", 600.0, 0.3)])
@pytest.mark.parametrize("pull", [+1.0, -1.0])
def test_ankle_within_sole_limits(free_model, load_rule, support_load, heel_fraction, pull):
    """The support ankle torque is clipped to -W' heel f_h .. W' toe f (W' = weight or load)."""
    plant, humanoid, _ = free_model
    context = _flat_posture(plant, humanoid)
    weight = _total_weight(plant, humanoid)
    heel, toe = -humanoid.p_FootHeel[0], humanoid.p_FootToe[0]
    # A head target far ahead (pull = +1) or behind (-1): a large ankle demand either way.
    common = dict(mode="augmented", kp=[20.0, 5000.0, 0.0], desired_head_rule="fixed",
                  desired_head_lead_m=pull * 0.5,
                  hip_feedforward_amplitude_nm=0.0, waist_feedforward_amplitude_nm=0.0)
    row = plant.GetJointActuatorByName("right_ankle").input_start()
    u = {}
    for clip in (False, True):
        config = VlsControllerConfig(sole_clip=SoleClipConfig(
            enabled=clip, fraction=0.8, load=load_rule, heel_fraction=heel_fraction), **common)
        controller, c = _evaluate(free_model, config, context, 0.0, swing_load=0.0)
        report = controller.GetInputPort("gait_report").Eval(c)
        report = dataclasses.replace(report, evidence={
            "left": FootEvidence(), "right": FootEvidence(heel_contact=True, toe_contact=True,
                                                          normal_force=support_load)})
        controller.GetInputPort("gait_report").FixValue(c, AbstractValue.Make(report))
        controller.ExecuteInitializationEvents(c)
        u[clip] = controller.GetOutputPort("actuation").Eval(c)[row]
    load = {"weight": weight, "measured": support_load,
            "lesser": min(support_load, weight)}[load_rule]
    low = -load * heel * (0.8 if heel_fraction < 0 else heel_fraction)
    high = load * toe * 0.8
    assert abs(u[False]) > max(-low, high)  # the demand is beyond the sole's reach
    assert u[True] == pytest.approx(np.clip(u[False], low, high), abs=1e-9)


def test_support_ankle_gravity_switch(free_model):
    """gravity_compensation.support_ankle=False removes exactly the ankle's gravity term."""
    plant, humanoid, _ = free_model
    context = _flat_posture(plant, humanoid)
    zero = dict(mode="augmented", kp=[0.0, 0.0, 0.0], hip_feedforward_amplitude_nm=0.0,
                waist_feedforward_amplitude_nm=0.0)
    u = {}
    for switch in (True, False):
        config = VlsControllerConfig(gravity_compensation=GravityCompensationConfig(
            enabled=True, support_ankle=switch), **zero)
        controller, c = _evaluate(free_model, config, context, 0.0)
        u[switch] = np.array(controller.GetOutputPort("actuation").Eval(c))
    ref, tau_g = welded_gravity_torques(plant, humanoid, context, "right")
    g_ankle = -tau_g[ref.GetJointByName("right_ankle").velocity_start()]
    row = plant.GetJointActuatorByName("right_ankle").input_start()
    assert abs(g_ankle) > 10.0
    assert u[True][row] == pytest.approx(g_ankle, abs=1e-8)
    assert u[False][row] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(np.delete(u[True] - u[False], row), 0.0, atol=1e-12)


@pytest.mark.parametrize("on_toe", [True, False])
def test_support_knee_free_on_toe(free_model, on_toe):
    plant, humanoid, support_rooted = free_model
    context = _stance(plant, humanoid)
    plant.GetJointByName("right_knee").set_angle(context, 0.2)
    config = VlsControllerConfig(mode="augmented", knee_pd=KneePdConfig(
        enabled=True, support_straight=True, support_straight_on_toe=on_toe))
    row = plant.GetJointActuatorByName("right_knee").input_start()
    desired = {}
    for toe_pivot in (False, True):
        controller, c = _evaluate(free_model, config, context, 0.1)
        report = controller.GetInputPort("gait_report").Eval(c)
        controller.GetInputPort("gait_report").FixValue(
            c, AbstractValue.Make(dataclasses.replace(report, toe_pivot=toe_pivot)))
        controller.ExecuteInitializationEvents(c)
        desired[toe_pivot] = controller.GetOutputPort("pd_desired_state").Eval(c)
    assert desired[False][row] == 0.0
    assert desired[True][row] == (0.0 if on_toe else pytest.approx(0.2))


@pytest.mark.parametrize("elapsed,toe_pivot,expected", [
    (0.10, False, 0.0),    # early in the swing: no push-off
    (0.30, False, 12.0),   # past 0.6 of the 0.45 s path
    (0.10, True, 12.0),    # the support foot already pivots on its toe
])
def test_support_push_off(free_model, elapsed, toe_pivot, expected):
    """push_off adds its plantarflexion to the support ankle, after the sole clip."""
    plant, humanoid, _ = free_model
    context = _flat_posture(plant, humanoid)
    common = dict(mode="augmented", sole_clip=SoleClipConfig(enabled=True),
                  kp=[20.0, 5000.0, 0.0], desired_head_rule="fixed", desired_head_lead_m=0.5,
                  swing_leg_planner=SwingLegPlannerConfig(duration_s=0.45),
                  hip_feedforward_amplitude_nm=0.0, waist_feedforward_amplitude_nm=0.0)
    row = plant.GetJointActuatorByName("right_ankle").input_start()
    u = {}
    for switch in (False, True):
        config = VlsControllerConfig(push_off=PushOffConfig(
            enabled=switch, phase=0.6, torque_nm=12.0), **common)
        controller, c = _evaluate(free_model, config, context, elapsed)
        if toe_pivot:
            report = dataclasses.replace(controller.GetInputPort("gait_report").Eval(c),
                                         toe_pivot=True)
            controller.GetInputPort("gait_report").FixValue(c, AbstractValue.Make(report))
            controller.ExecuteInitializationEvents(c)
        u[switch] = np.array(controller.GetOutputPort("actuation").Eval(c))
    weight = _total_weight(plant, humanoid)
    # The clipped torque sits at the sole's limit: the push-off goes beyond it.
    assert abs(u[False][row]) == pytest.approx(
        0.8 * weight * (humanoid.p_FootToe[0] if u[False][row] > 0 else -humanoid.p_FootHeel[0]))
    assert u[True][row] - u[False][row] == pytest.approx(expected, abs=1e-9)
    assert np.allclose(np.delete(u[True] - u[False], row), 0.0, atol=1e-12)


@pytest.mark.parametrize("profile,delay,elapsed", [
    ("sin2", 0.0, 0.1), ("sin2", 0.0, 0.3), ("sin", 0.05, 0.15), ("sin2", 0.05, 0.35)])
def test_swing_foot_vertical_profile_and_lift_delay(free_model, profile, delay, elapsed):
    """sin2: z = clearance sin^2(pi s) - press (1 - cos(pi s)) / 2; the delay shifts s."""
    plant, humanoid, _ = free_model
    context = _stance(plant, humanoid)
    start = _ankle_xz(plant, context, "left")
    config = _trajectory(vertical_profile=profile, lift_delay_s=delay)
    controller, c = _evaluate(free_model, config, context, elapsed)
    desired = controller.GetOutputPort("pd_desired_state").Eval(c)
    pelvis_x = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("waist")).translation()[0]
    landing = pelvis_x + 0.2 + 0.1 * (0.0 - 0.5)
    height = _standing_ankle_height(plant, humanoid)
    s = (elapsed - delay) / 0.4
    blend = 0.5 * (1.0 - math.cos(math.pi * s))
    z = (0.06 * math.sin(math.pi * s) ** 2 - 0.01 * blend if profile == "sin2"
         else 0.06 * math.sin(math.pi * s))
    expected = np.array([start[0] + blend * (landing - start[0]), height + z])
    moved = _stance(plant, humanoid)
    for joint in ("left_hip", "left_knee"):
        plant.GetJointByName(joint).set_angle(
            moved, desired[plant.GetJointActuatorByName(joint).input_start()])
    np.testing.assert_allclose(_ankle_xz(plant, moved, "left"), expected, atol=1e-9)


def test_lift_delay_holds_the_trailing_leg_and_its_push_off(free_model):
    """Within the delay: swing hip and knee targets = their own state; trailing push-off."""
    plant, humanoid, _ = free_model
    context = _stance(plant, humanoid)
    def config_of(*, push_off: bool, trailing: bool = False) -> VlsControllerConfig:
        config = _trajectory(lift_delay_s=0.05)
        config.push_off = PushOffConfig(enabled=push_off, torque_nm=7.0, phase=0.6,
                                        trailing=trailing)
        return config

    nu = plant.num_actuators()
    ankle = plant.GetJointActuatorByName("left_ankle").input_start()
    for trailing in (False, True):
        config = config_of(push_off=True, trailing=trailing)
        controller, c = _evaluate(free_model, config, context, 0.03, swing_load=100.0)
        desired = controller.GetOutputPort("pd_desired_state").Eval(c)
        for joint in ("left_hip", "left_knee"):
            row = plant.GetJointActuatorByName(joint).input_start()
            assert desired[row] == pytest.approx(plant.GetJointByName(joint).get_angle(context))
            assert desired[nu + row] == pytest.approx(0.0)
        u = np.array(controller.GetOutputPort("actuation").Eval(c))
        off = config_of(push_off=False)
        controller, c = _evaluate(free_model, off, context, 0.03, swing_load=100.0)
        u_off = np.array(controller.GetOutputPort("actuation").Eval(c))
        assert u[ankle] - u_off[ankle] == pytest.approx(7.0 if trailing else 0.0, abs=1e-9)
    # The new support's push-off clock starts after the delay too: at 0.05 + 0.6 * 0.4 s.
    right = plant.GetJointActuatorByName("right_ankle").input_start()
    for t, on in ((0.28, False), (0.30, True)):
        config = config_of(push_off=True)
        controller, c = _evaluate(free_model, config, context, t)
        u = np.array(controller.GetOutputPort("actuation").Eval(c))
        controller, c = _evaluate(free_model, config_of(push_off=False), context, t)
        u_off = np.array(controller.GetOutputPort("actuation").Eval(c))
        assert u[right] - u_off[right] == pytest.approx(7.0 if on else 0.0, abs=1e-9)


def test_landing_knee_flexion(free_model):
    """knee_pd.landing_flexion_rad: the loaded landing knee and, early, the new support knee."""
    plant, humanoid, _ = free_model
    context = _stance(plant, humanoid)
    config = _trajectory()
    config.knee_pd = KneePdConfig(enabled=True, extend_when_loaded=True,
                                  landing_flexion_rad=0.15, landing_duration_s=0.1)
    left = plant.GetJointActuatorByName("left_knee").input_start()
    right = plant.GetJointActuatorByName("right_knee").input_start()
    for t, support_target in ((0.05, 0.15), (0.2, 0.0)):
        controller, c = _evaluate(free_model, config, context, t, swing_load=400.0)
        desired = controller.GetOutputPort("pd_desired_state").Eval(c)
        assert desired[left] == pytest.approx(0.15)
        assert desired[right] == pytest.approx(support_target)
