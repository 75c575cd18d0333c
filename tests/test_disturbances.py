"""Disturbances (pushes, ground slope, payload): scenario keys checked against physics.

- a push's impulse equals the change of momentum in free flight (a free body,
  and the humanoid with gravity off and no ground), for a window that does
  not fall on the plant's step grid;
- a push timed by a phase of the n-th step starts at t1_n + phase x (the
  previous step's duration), for known t1 values fed to the system alone;
- a box on the sloped ground slides down at g (sin theta - mu cos theta), or
  stays put when mu > tan theta; the walker starts with its feet flat on the
  slope and its trunk upright;
- a payload changes the plant's total mass and centre of mass as computed by
  hand;
- bad values are refused naming the key; with none of them the diagram has
  no push system (the golden walks, tests/test_golden.py, stay bit for bit).
"""

import dataclasses
import math

import numpy as np
import pytest

from pydrake.geometry import AddContactMaterial, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant, CoulombFriction, MultibodyPlant, MultibodyPlantConfig)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.scenario import (
    PayloadConfig, PushConfig, Scenario, ScenarioError, load_scenario, load_scenario_from_string)
from diagrams.walking import (
    add_payload, add_sloped_ground, build_walking_diagram, ground_height, ground_pose)
from models.humanoid import add_humanoid, load_humanoid_params
from systems.gait_state import GaitStateParams, initial_report
from systems.push_forces import Push, PushForces, push_window_overlap

H = 1.0e-3  # plant time step of these tests [s]


def _momentum(plant, context):
    return plant.CalcSpatialMomentumInWorldAboutPoint(context, np.zeros(3)).translational()


def _simulate_push(plant, builder, push, duration_s):
    """Adds a PushForces for one push, runs to duration_s; returns (p(0), p(end))."""
    system = builder.AddSystem(PushForces([push], plant_time_step_s=plant.time_step()))
    builder.Connect(system.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    before = _momentum(plant, context).copy()
    simulator.AdvanceTo(duration_s)
    return before, _momentum(plant, context)


def test_push_window_overlap():
    assert push_window_overlap(0.010, 1e-3, 0.0104, 0.0203) == pytest.approx(0.0006)
    assert push_window_overlap(0.020, 1e-3, 0.0104, 0.0203) == pytest.approx(1e-3)
    assert push_window_overlap(0.030, 1e-3, 0.0104, 0.0203) == pytest.approx(0.0007)
    assert push_window_overlap(0.031, 1e-3, 0.0104, 0.0203) == 0.0
    assert push_window_overlap(0.005, 1e-3, 0.0104, 0.0203) == 0.0


def test_push_impulse_equals_momentum_change_of_a_free_body():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=H), builder)
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    body = plant.AddRigidBody("ball", SpatialInertia.SolidSphereWithMass(2.5, 0.1))
    plant.Finalize()
    force = np.array([10.0, -5.0, 3.0])
    # A window off the step grid: the first and last steps get a fraction.
    push = Push(body_index=body.index(), force_W=tuple(force), duration_s=0.0203,
                start_time_s=0.0104)
    before, after = _simulate_push(plant, builder, push, 0.06)
    np.testing.assert_allclose(after - before, force * 0.0203, rtol=1e-9, atol=1e-12)


def test_push_impulse_on_the_humanoid_in_free_flight():
    # The sagittal humanoid (base x, z, pitch) with gravity off and no ground:
    # the x and z momentum change by the impulse; y is held by the planar base.
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=H), builder)
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    humanoid = add_humanoid(plant)
    plant.Finalize()
    waist = plant.GetBodyByName("waist", humanoid.model_instance)
    force = np.array([120.0, 0.0, -40.0])
    push = Push(body_index=waist.index(), force_W=tuple(force), p_BoBq_B=(0.0, 0.0, 0.05),
                duration_s=0.0517, start_time_s=0.0023)
    before, after = _simulate_push(plant, builder, push, 0.1)
    impulse = force * 0.0517
    # To the discrete step's accuracy: the plant's step keeps M(q_n) (v_n+1 - v_n) = h f, and
    # the momentum is measured with M(q_n+1) while the limbs turn (the free body above, whose
    # mass matrix is constant, agrees to 1e-9); the measured mismatch is 0.13 % in z.
    np.testing.assert_allclose((after - before)[[0, 2]], impulse[[0, 2]], rtol=3e-3)
    assert abs(after[1]) < 1e-9
    # Not a test that cannot fail: the momentum did change (by 6.2 N s).
    assert np.linalg.norm(after - before) > 6.0


def _push_system_alone(push):
    params = GaitStateParams()
    system = PushForces([push], plant_time_step_s=H, update_period_s=params.period,
                        update_offset_s=params.period + 0.5 * H,
                        gait_report_model=initial_report(params))
    context = system.CreateDefaultContext()
    return system, context


def _force_at(system, context, t):
    context.SetTime(t)
    (force,) = system.GetOutputPort("spatial_forces").Eval(context)
    return np.array(force.F_Bq_W.translational())


def test_push_at_a_phase_of_the_nth_step_starts_where_computed():
    from pydrake.multibody.tree import BodyIndex
    push = Push(body_index=BodyIndex(1), force_W=(50.0, 0.0, 0.0), duration_s=0.1, step=2,
                phase=0.5)
    system, context = _push_system_alone(push)
    port = system.GetInputPort("gait_report")
    report = initial_report(GaitStateParams())
    simulator = Simulator(system, context)
    # Exchange 1 at t1 = 1.0 s, exchange 2 at t1 = 1.6 s: the push starts at
    # 1.6 + 0.5 * (1.6 - 1.0) = 1.9 s and ends at 2.0 s.
    port.FixValue(context, dataclasses.replace(report, exchange_count=1, t1=1.0))
    simulator.AdvanceTo(1.2)
    assert math.isnan(system.start_times(context)[0])
    np.testing.assert_array_equal(_force_at(system, context, 1.2), np.zeros(3))
    port.FixValue(context, dataclasses.replace(report, exchange_count=2, t1=1.6))
    # Before the system's own update stored it, the start is already known from the report.
    assert system.start_times(context)[0] == pytest.approx(1.9, abs=1e-12)
    simulator.AdvanceTo(1.7)
    assert context.get_discrete_state(0).get_value()[3] == pytest.approx(1.9, abs=1e-12)
    # The third exchange comes during the push: the stored start holds.
    port.FixValue(context, dataclasses.replace(report, exchange_count=3, t1=1.95))
    simulator.AdvanceTo(1.96)
    assert system.start_times(context)[0] == pytest.approx(1.9, abs=1e-12)
    np.testing.assert_array_equal(_force_at(system, context, 1.898), np.zeros(3))
    np.testing.assert_allclose(_force_at(system, context, 1.8995), [25.0, 0, 0], rtol=1e-6)
    np.testing.assert_allclose(_force_at(system, context, 1.95), [50.0, 0, 0])
    np.testing.assert_allclose(_force_at(system, context, 1.9995), [25.0, 0, 0], rtol=1e-6)
    np.testing.assert_array_equal(_force_at(system, context, 2.0), np.zeros(3))


def test_push_in_the_first_step_uses_the_run_start_as_previous_exchange():
    from pydrake.multibody.tree import BodyIndex
    push = Push(body_index=BodyIndex(1), force_W=(0.0, 0.0, 10.0), duration_s=0.05, step=1,
                phase=0.25)
    system, context = _push_system_alone(push)
    report = initial_report(GaitStateParams())
    system.GetInputPort("gait_report").FixValue(
        context, dataclasses.replace(report, exchange_count=1, t1=0.8))
    assert system.start_times(context)[0] == pytest.approx(0.8 + 0.25 * 0.8)


def _walking(scenario, seconds):
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.AdvanceTo(seconds)
    return diagram, handles, root


def test_pushes_enter_the_walking_diagram_only_when_configured():
    scenario = load_scenario("default")
    scenario.drm_monitor.enabled = False
    diagram, handles = build_walking_diagram(scenario)
    assert "pushes" not in handles.extras
    assert not handles.plant.get_applied_spatial_force_input_port().HasValue(
        handles.plant.GetMyContextFromRoot(diagram.CreateDefaultContext()))
    pushed = dataclasses.replace(scenario, pushes=[PushConfig(
        body="waist", force_n=[80.0, 0.0, 0.0], duration_s=0.05, start_time_s=0.02)])
    _, quiet, quiet_root = _walking(scenario, 0.08)
    _, handles, root = _walking(pushed, 0.08)
    assert "pushes" in handles.extras
    # 4 N s forward on the pelvis of a 63.8 kg robot: the pelvis is faster forward.
    plant = handles.plant
    v_pushed = plant.GetVelocities(plant.GetMyContextFromRoot(root))[0]
    v_quiet = quiet.plant.GetVelocities(quiet.plant.GetMyContextFromRoot(quiet_root))[0]
    assert v_pushed - v_quiet > 0.03


def _box_on_slope(slope, mu):
    """A 2 kg box on four small corner spheres, resting on the sloped ground at rest."""
    scenario = Scenario(ground_slope_rad=slope, ground_friction=mu)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=H), builder)
    add_sloped_ground(plant, scenario)
    box = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(2.0, 0.2, 0.2, 0.1))
    table = load_humanoid_params()
    radius = 0.01
    for i, (x, y) in enumerate([(0.1, 0.1), (0.1, -0.1), (-0.1, 0.1), (-0.1, -0.1)]):
        props = ProximityProperties()
        AddContactMaterial(dissipation=table.hunt_crossley_dissipation,
                           point_stiffness=table.point_contact_stiffness,
                           friction=CoulombFriction(mu, mu), properties=props)
        props.AddProperty("material", "relaxation_time", table.relaxation_time)
        plant.RegisterCollisionGeometry(box, RigidTransform([x, y, -0.05]), Sphere(radius),
                                        f"corner{i}", props)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    # On the slope: the box frame is the ground frame lifted by half the height + radius.
    X_WB = ground_pose(slope) @ RigidTransform([0.0, 0.0, 0.05 + radius])
    plant.SetFreeBodyPose(context, box, X_WB)
    return simulator, plant, box, context


def _downhill_distance(plant, box, context, slope):
    p = plant.EvalBodyPoseInWorld(context, box).translation()
    # Downhill along the slope is -x_G: (-cos, 0, -sin) in the world.
    return float(-(p[0] * math.cos(slope) + p[2] * math.sin(slope)))


def test_box_slides_down_the_slope_at_g_sin_minus_mu_cos():
    slope, mu = 0.3, 0.1
    simulator, plant, box, context = _box_on_slope(slope, mu)
    simulator.AdvanceTo(0.1)  # settle the contact
    s0, t0 = _downhill_distance(plant, box, context, slope), 0.1
    v0 = -(plant.EvalBodySpatialVelocityInWorld(context, box).translational()
           @ ground_pose(slope).rotation().matrix()[:, 0])
    simulator.AdvanceTo(0.5)
    s1, t1 = _downhill_distance(plant, box, context, slope), 0.5
    # s1 - s0 = v0 (t1 - t0) + a (t1 - t0)^2 / 2.
    a = 2 * (s1 - s0 - v0 * (t1 - t0)) / (t1 - t0) ** 2
    g = 9.81
    expected = g * (math.sin(slope) - mu * math.cos(slope))  # 1.966 m/s^2
    assert a == pytest.approx(expected, rel=0.02)


def test_box_stays_put_when_friction_exceeds_the_slope():
    slope, mu = 0.3, 0.5  # tan 0.3 = 0.309 < 0.5
    simulator, plant, box, context = _box_on_slope(slope, mu)
    simulator.AdvanceTo(0.1)
    s0 = _downhill_distance(plant, box, context, slope)
    simulator.AdvanceTo(0.5)
    # Frictionless it would slide g sin(0.3) 0.4^2 / 2 = 0.23 m; it creeps < 1 mm.
    assert abs(_downhill_distance(plant, box, context, slope) - s0) < 1e-3


def _sole_points_W(plant, humanoid, context, side):
    foot = plant.GetBodyByName(f"{side}_foot", humanoid.model_instance)
    return plant.CalcPointsPositions(
        context, foot.body_frame(), np.column_stack([humanoid.p_FootHeel, humanoid.p_FootToe]),
        plant.world_frame())


# compensated (the default until 18 December 2026) starts with straight knees, both soles
# on the ground; default (bent_knee_damped) starts with the knees bent 0.3 rad, and as the
# thigh (0.38 m) and shank (0.40 m) differ, its rear (swing) sole starts 1.2 mm above the
# ground, parallel to it. On the slope each start keeps its flat placement.
@pytest.mark.parametrize("name", ["compensated", "default"])
@pytest.mark.parametrize("slope", [-0.08, 0.08])
def test_walker_starts_flat_on_the_slope_with_the_trunk_upright(slope, name):
    scenario = load_scenario(name)
    scenario.drm_monitor.enabled = False
    flat_diagram, flat = build_walking_diagram(scenario)
    sloped = dataclasses.replace(scenario, ground_slope_rad=slope)
    diagram, handles = build_walking_diagram(sloped)
    plant, humanoid = handles.plant, handles.humanoid
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, humanoid.model_instance, handles.initial_state)
    flat_context = flat.plant.CreateDefaultContext()
    flat.plant.SetPositionsAndVelocities(flat_context, flat.humanoid.model_instance,
                                         flat.initial_state)
    normal = ground_pose(slope).rotation().matrix()[:, 2]
    support = scenario.gait.initial_support_side
    for side in ("left", "right"):
        p = _sole_points_W(plant, humanoid, context, side)
        height_flat = _sole_points_W(flat.plant, flat.humanoid, flat_context, side)[2]
        # Heel and toe at the same height above the flat ground (flat soles) ...
        assert height_flat[0] == pytest.approx(height_flat[1], abs=1e-12)
        if side == support or name == "compensated":
            assert height_flat == pytest.approx([0.0, 0.0], abs=1e-12)
        else:
            assert height_flat == pytest.approx([1.19e-3, 1.19e-3], abs=0.01e-3)
        # ... and at the same distance above the sloped plane: the support sole on it.
        np.testing.assert_allclose(normal @ p, height_flat, atol=1e-9)
    pitch = plant.GetJointByName("base_pitch", humanoid.model_instance)
    assert pitch.get_angle(context) == pytest.approx(
        flat.plant.GetJointByName("base_pitch").get_angle(flat_context), abs=1e-12)
    assert ground_height(1.0, slope) == pytest.approx(math.tan(slope))
    # It walks its first 0.1 s without a fall reason.
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.AdvanceTo(0.1)
    report = handles.gait_state.GetOutputPort("gait_report").Eval(
        handles.gait_state.GetMyContextFromRoot(root))
    assert report.state != "fallen" and report.evidence[report.support_side].in_contact
    # The diagram tells the controller the slope (controller.assumed_ground: scenario):
    # its desired head frame is desired_head_height_m above the sloped ground under it.
    controller = diagram.GetSubsystemByName("vls_controller")
    x_d, z_d, _ = controller.GetOutputPort("desired_head").Eval(
        controller.GetMyContextFromRoot(root))
    assert z_d == pytest.approx(scenario.controller.desired_head_height_m
                                + ground_height(x_d, slope), abs=1e-12)
    assert abs(ground_height(x_d, slope)) > 0.005


def test_payload_changes_total_mass_and_centre_of_mass_as_by_hand():
    def plant_with(payload):
        plant = MultibodyPlant(time_step=H)
        humanoid = add_humanoid(plant)
        body = add_payload(plant, humanoid, payload)
        plant.Finalize()
        return plant, humanoid, body

    plant0, humanoid0, none = plant_with(PayloadConfig())
    assert none is None
    c0 = plant0.CreateDefaultContext()  # all joints 0: upright, pelvis at the origin
    m0 = plant0.CalcTotalMass(c0)
    com0 = plant0.CalcCenterOfMassPositionInWorld(c0)
    for mass, height, forward, segment in ((10.0, 0.45, -0.15, "upper_body"),
                                           (5.0, 0.05, 0.0, "lower_body"),
                                           (3.0, 0.15, 0.1, "middle_body")):
        plant, humanoid, body = plant_with(PayloadConfig(mass_kg=mass, height_m=height,
                                                         forward_m=forward))
        context = plant.CreateDefaultContext()
        assert plant.CalcTotalMass(context) == pytest.approx(m0 + mass, abs=1e-12)
        assert plant.CalcTotalMass(context, [humanoid.model_instance]) == pytest.approx(m0 + mass)
        expected = (m0 * com0 + mass * np.array([forward, 0.0, height])) / (m0 + mass)
        np.testing.assert_allclose(plant.CalcCenterOfMassPositionInWorld(context), expected,
                                   atol=1e-12)
        # Welded to the segment spanning that height (it moves with that segment).
        (weld,) = [plant.get_joint(j) for j in plant.GetJointIndices()
                   if plant.get_joint(j).child_body().index() == body.index()]
        assert weld.parent_body().name() == segment
    assert m0 == pytest.approx(63.8, abs=1e-9)
    with pytest.raises(ScenarioError, match=r"'payload.height_m'.*above the trunk"):
        plant_with(PayloadConfig(mass_kg=1.0, height_m=0.7))


def test_payload_follows_its_trunk_segment():
    plant = MultibodyPlant(time_step=H)
    humanoid = add_humanoid(plant)
    body = add_payload(plant, humanoid, PayloadConfig(mass_kg=2.0, height_m=0.45))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    plant.GetJointByName("upper_body_pitch").set_angle(context, 0.3)
    p = plant.EvalBodyPoseInWorld(context, body).translation()
    # Upper body joint 0.2 m above the pelvis; the payload 0.25 m up the turned segment.
    np.testing.assert_allclose(p, [0.25 * math.sin(0.3), 0.0, 0.2 + 0.25 * math.cos(0.3)],
                               atol=1e-12)


@pytest.mark.parametrize("text,key", [
    ("ground_slope_rad: 0.6", "ground_slope_rad"),
    ("ground_slope_rad: steep", "ground_slope_rad"),
    ("payload: {mass_kg: -1}", "payload.mass_kg"),
    ("payload: {mass_kg: 5, height_m: -0.1}", "payload.height_m"),
    ("payload: {radius_m: 0}", "payload.radius_m"),
    ("payload: {weight: 3}", "payload.weight"),
    ("pushes: [{force_n: [1, 2]}]", "pushes[0].force_n"),
    ("pushes: [{force_n: [1, 0, 0], duration_s: 0}]", "pushes[0].duration_s"),
    ("pushes: [{duration_s: 0.1}, {start_time_s: -1}]", "pushes[1].start_time_s"),
    ("pushes: [{step: -1}]", "pushes[0].step"),
    ("pushes: [{step: 2, phase: 1.0}]", "pushes[0].phase"),
    ("pushes: [{phase: 0.5}]", "pushes[0].phase"),
    ("pushes: [{step: 1, start_time_s: 2.0}]", "pushes[0].start_time_s"),
    ("pushes: [{body: ''}]", "pushes[0].body"),
    ("pushes: [{force: [1, 0, 0]}]", "pushes[0].force"),
    ("pushes: {body: waist}", "pushes"),
])
def test_bad_disturbances_name_the_key(text, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario_from_string(text)
    assert f"'{key}'" in str(info.value)
    assert "\n" not in str(info.value)


def test_unknown_push_body_is_refused_naming_the_key():
    scenario = load_scenario_from_string("pushes: [{body: tail, force_n: [1, 0, 0]}]")
    with pytest.raises(ScenarioError, match=r"'pushes\[0\].body'.*no body 'tail'"):
        build_walking_diagram(scenario)


def test_disturbance_keys_round_trip_and_default_off():
    text = ("ground_slope_rad: -0.05\npayload: {mass_kg: 8.0, height_m: 0.4}\n"
            "pushes:\n  - {body: upper_body, force_n: [-100.0, 0.0, 0.0], duration_s: 0.1,"
            " step: 3, phase: 0.4}\n")
    scenario = load_scenario_from_string(text)
    assert scenario.pushes[0].body == "upper_body" and scenario.pushes[0].step == 3
    assert scenario.payload.mass_kg == 8.0 and scenario.ground_slope_rad == -0.05
    default = Scenario()
    assert default.pushes == [] and default.payload.mass_kg == 0.0
    assert default.ground_slope_rad == 0.0
