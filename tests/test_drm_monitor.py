"""DRM monitor: numbers against a separately built foot-rooted model, the
paper's segment/ellipse behaviour of the knee on a simulated heel rise, and
the Meshcat recording of the ellipsoids.

Independent references:
- the support-rooted numbers are recomputed with plain numpy (np.linalg.inv,
  np.linalg.pinv, np.linalg.svd) from a *welded* humanoid (B's reference
  variant: support foot welded flat, or pinned at its toe line by a revolute
  joint), whose M and Jacobians come from Drake's own tree over that chain,
  not from the velocity map T of the free model;
- in the heel-rise simulation, the gait-state system's toe-pivot flag is
  checked against the heel height from kinematics, and each segment's
  direction against geometry (a point turning about a fixed point moves
  perpendicular to the radius).
"""

import dataclasses

import numpy as np
import pytest

from pydrake.geometry import Meshcat
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable, PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from models.humanoid import SIDES, add_ground, add_humanoid, standing_positions
from pydrake.systems.framework import Context

from systems.drm import drm_ellipsoid, rm_ellipsoid
from systems.drm_monitor import (
    DrmMonitor,
    DrmMonitorConfig,
    DrmMonitorParams,
    MeshcatDrmEllipsoids,
    add_drm_monitor,
    monitor_params_from_config,
)
from systems.gait_state import GaitStateParams, GaitStateSystem, initial_report
from systems.support_rooted import SupportRootedDynamics

SCALE = 100.0


@pytest.fixture(scope="module")
def free():
    plant = MultibodyPlant(0.0)
    model = add_humanoid(plant)
    plant.Finalize()
    return plant, model, SupportRootedDynamics(plant, model)


def _bent_state(plant, model, context, side, pitch):
    """A bent posture (every joint away from a singularity) with the support
    foot at world pitch ``pitch`` about its toe line."""
    angles = {}
    rng = np.random.default_rng(7)
    for name in model.actuated_joint_names:
        joint = plant.GetJointByName(name)
        lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        angles[name] = lo + (hi - lo) * rng.uniform(0.3, 0.7)
        joint.set_angle(context, angles[name])
    leg = [f"{side}_hip", f"{side}_knee", f"{side}_ankle"]
    plant.GetJointByName("base_pitch").set_angle(context, pitch - sum(angles[n] for n in leg))
    plant.GetJointByName("base_x").set_translation(context, 0.3)
    plant.GetJointByName("base_z").set_translation(context, 0.9)
    return angles


def _numpy_indices(M, J_task, J_links):
    """Eq. 14 (DRM) and the kinematic RM with numpy only; returns scaled
    singular values and ranks per link."""
    Minv = np.linalg.inv(M)
    A = J_task @ Minv
    P_dyn = np.eye(M.shape[0]) - np.linalg.pinv(A, rcond=1e-10) @ A
    P_kin = np.eye(M.shape[0]) - np.linalg.pinv(J_task, rcond=1e-10) @ J_task
    out = []
    for J in J_links:
        for matrix in (J @ Minv @ P_dyn, J @ P_kin):
            s = np.linalg.svd(matrix, compute_uv=False)
            rank = int(np.sum(s > max(1e-9 * s[0], 1e-12)))
            out.append((SCALE * s, rank))
    return out


@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize("toe_pivot", [False, True])
def test_monitor_equals_numpy_on_welded_reference(free, side, toe_pivot):
    plant, model, dynamics = free
    ref = MultibodyPlant(0.0)
    ref_model = add_humanoid(ref, weld_foot=side, toe_pivot=toe_pivot)
    ref.Finalize()
    monitor = DrmMonitor(plant=plant, humanoid=model, support_rooted=dynamics,
                         gait_report_model=initial_report(GaitStateParams()))
    params = monitor.params
    pitch = 0.3 if toe_pivot else 0.0
    context = plant.CreateDefaultContext()
    angles = _bent_state(plant, model, context, side, pitch)
    ref_context = ref.CreateDefaultContext()
    for name, angle in angles.items():
        ref.GetJointByName(name).set_angle(ref_context, angle)
    if toe_pivot:
        ref.GetJointByName("toe_pivot").set_angle(ref_context, pitch)

    # The monitor through its ports.
    monitor_context = monitor.CreateDefaultContext()
    monitor.get_input_port(0).FixValue(monitor_context, plant.GetPositionsAndVelocities(context))
    report = dataclasses.replace(initial_report(GaitStateParams()), support_side=side,
                                 swing_side=model.other_side(side), toe_pivot=toe_pivot)
    monitor.get_input_port(1).FixValue(monitor_context, report)
    monitor.ExecuteInitializationEvents(monitor_context)
    vector = monitor.get_output_port(0).Eval(monitor_context)
    sample = monitor.get_output_port(1).Eval(monitor_context)
    assert sample.support_side == side and sample.toe_pivot == toe_pivot

    # The reference: Drake's M and J of the welded chain, ordered like the chain.
    chain_names = sample.coordinate_names
    order = np.array([ref.GetJointByName(n).velocity_start() for n in chain_names])
    M = ref.CalcMassMatrix(ref_context)[np.ix_(order, order)]
    world = ref.world_frame()

    def jac(frame, rows):
        J = ref.CalcJacobianSpatialVelocity(ref_context, JacobianWrtVariable.kV, frame,
                                            np.zeros((3, 1)), world, world)
        return J[rows][:, order]

    J_task = jac(ref.GetBodyByName("head").body_frame(), [1, 3, 5])  # pitch, x, z
    joint_names = [n.replace("{support}", side) for n in params.link_joints]
    J_links = [jac(ref.GetJointByName(n).frame_on_child(), [3, 5]) for n in joint_names]
    expected = _numpy_indices(M, J_task, J_links)
    dims = params.nominal_dimensions()
    drmsi = 0.0
    ball = {1: 2.0, 2: np.pi}
    for k, name in enumerate(joint_names):
        (s_drm, r_drm), (s_rm, r_rm) = expected[2 * k], expected[2 * k + 1]
        label = params.link_labels[k]
        assert vector[monitor.vector_index(f"drm_rank.{label}")] == r_drm, name
        assert vector[monitor.vector_index(f"rm_rank.{label}")] == r_rm, name
        drmm = np.prod(s_drm[:r_drm]) if r_drm else 0.0
        rmm = np.prod(s_rm[:r_rm]) if r_rm else 0.0
        assert vector[monitor.vector_index(f"drmm.{label}")] == pytest.approx(drmm, rel=1e-7, abs=1e-9)
        assert vector[monitor.vector_index(f"rmm.{label}")] == pytest.approx(rmm, rel=1e-7, abs=1e-9)
        ellipsoid = sample.drm_ellipsoids[k]
        assert ellipsoid.dimension == r_drm
        np.testing.assert_allclose(ellipsoid.radii[:r_drm], s_drm[:r_drm], rtol=1e-7)
        if r_drm >= dims[k]:
            drmsi += ball[dims[k]] * np.prod(s_drm[:dims[k]])
    assert vector[monitor.vector_index("drmsi")] == pytest.approx(drmsi, rel=1e-7)
    assert vector[0] == pytest.approx(drmsi, rel=1e-7)

    # The "rank" rule: every point counted in its own rank's dimension.
    by_rank = DrmMonitor(plant=plant, humanoid=model, support_rooted=dynamics,
                         gait_report_model=report,
                         params=DrmMonitorParams(shape_index_dimensions="rank"))
    by_rank_context = by_rank.CreateDefaultContext()
    by_rank.get_input_port(0).FixValue(by_rank_context, plant.GetPositionsAndVelocities(context))
    by_rank.get_input_port(1).FixValue(by_rank_context, report)
    by_rank.ExecuteInitializationEvents(by_rank_context)
    rank_vector = by_rank.get_output_port(0).Eval(by_rank_context)
    ball_r = {0: 0.0, 1: 2.0, 2: np.pi}
    drmsi_rank = sum(ball_r[r] * np.prod(s[:r]) for s, r in expected[0::2])
    rmsi_rank = sum(ball_r[r] * np.prod(s[:r]) for s, r in expected[1::2])
    assert rank_vector[0] == pytest.approx(drmsi_rank, rel=1e-7)
    assert rank_vector[1] == pytest.approx(rmsi_rank, rel=1e-7)
    np.testing.assert_allclose(rank_vector[2:], vector[2:], rtol=1e-9, atol=1e-12)

    # Centres: the joint origins, compared relative to the support ankle
    # (the two models sit at different places in the world).
    p_ref = np.array([ref.CalcPointsPositions(ref_context, ref.GetJointByName(n).frame_on_child(),
                                              np.zeros(3), world)[:, 0] for n in joint_names])
    p_mon = np.array([e.p_WC for e in sample.drm_ellipsoids])
    np.testing.assert_allclose(p_mon - p_mon[0], p_ref - p_ref[0], atol=1e-12)
    # Principal axes are orthonormal, right-handed, the first ones in the x-z plane.
    for e in sample.drm_ellipsoids:
        np.testing.assert_allclose(e.R_WE.T @ e.R_WE, np.eye(3), atol=1e-12)
        assert np.linalg.det(e.R_WE) == pytest.approx(1.0)
        assert np.all(np.abs(e.R_WE[1, :e.dimension]) < 1e-12)


def test_ports_names_and_vector_layout(free):
    plant, model, dynamics = free
    monitor = DrmMonitor(plant=plant, humanoid=model, support_rooted=dynamics,
                         gait_report_model=initial_report(GaitStateParams()))
    assert [monitor.get_input_port(i).get_name() for i in range(monitor.num_input_ports())] == [
        "state", "gait_report"]
    assert [monitor.get_output_port(i).get_name() for i in range(monitor.num_output_ports())] == [
        "drm_vector", "drm_ellipsoids"]
    names = monitor.vector_names()
    L = len(monitor.params.link_joints)
    assert names[:2] == ("drmsi", "rmsi")
    assert names[2:2 + L] == tuple(f"drmm.{l}" for l in monitor.params.link_labels)
    assert names[2 + L] == "rmm.support_ankle"
    assert monitor.get_output_port(0).size() == len(names) == 4 * L + 5
    # The sample period is the controller's 3 ms by default: after 10 ms the
    # held sample is the one taken at 9 ms.
    simulator = Simulator(monitor)
    context = simulator.get_mutable_context()
    x = np.zeros(plant.num_multibody_states())
    x[:plant.num_positions()] = standing_positions(plant, model)
    monitor.get_input_port(0).FixValue(context, x)
    monitor.get_input_port(1).FixValue(context, initial_report(GaitStateParams()))
    simulator.AdvanceTo(0.0100)
    assert monitor.get_output_port(1).Eval(context).time == pytest.approx(0.009)


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError, match="period_s"):
        DrmMonitorParams(period_s=0.0)
    with pytest.raises(ValueError, match="link_rows"):
        DrmMonitorParams(link_rows=("pitch",))
    with pytest.raises(ValueError, match="shape_index_dimensions"):
        DrmMonitorParams(shape_index_dimensions="volume")
    config = DrmMonitorConfig(task_rows=["warp"])
    with pytest.raises(ValueError, match="task_rows"):
        monitor_params_from_config(config)


def _heel_rise_diagram(meshcat=None):
    """The humanoid on its flat right foot (left leg lifted), all joints held
    by Drake's PD; from t = 0.25 s the right ankle's desired angle ramps by
    +0.5 rad (plantarflexion), so the right heel rises and the robot pivots
    on its right toe: the paper's state I, then II."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap"), builder)
    add_ground(plant)
    model = add_humanoid(plant)
    for name in model.actuated_joint_names:
        plant.GetJointActuatorByName(name, model.model_instance).set_controller_gains(
            PdControllerGains(p=2000.0, d=50.0))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, model))
    plant.GetJointByName("left_hip").set_angle(context, -0.4)
    plant.GetJointByName("left_knee").set_angle(context, 0.8)
    q0 = plant.GetPositions(context)
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(model.model_instance)]
    qd0 = np.array([a.joint().GetOnePosition(context) for a in actuators])
    ankle = [a.joint().name() for a in actuators].index("right_ankle")
    times, lift = [0.0, 0.25, 0.55, 1.0], [0.0, 0.0, 0.5, 0.5]
    values = []
    for d in lift:
        qd = qd0.copy()
        qd[ankle] += d
        values.append(np.concatenate([qd, np.zeros(len(qd))]))
    source = builder.AddNamedSystem(
        "desired_state", TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, np.array(values).T)))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(model.model_instance))
    gait = builder.AddNamedSystem("gait_state", GaitStateSystem(plant, model, GaitStateParams()))
    builder.Connect(plant.get_contact_results_output_port(), gait.GetInputPort("contact_results"))
    builder.Connect(plant.get_state_output_port(), gait.GetInputPort("state"))
    port = gait.GetOutputPort("gait_report")
    monitor, drawer = add_drm_monitor(
        builder, plant=plant, humanoid=model, support_rooted=SupportRootedDynamics(plant, model),
        gait_report_port=port, gait_report_model=port.Allocate().get_value(), meshcat=meshcat)
    logs = {
        "drm": LogVectorOutput(monitor.get_drm_vector_output_port(), builder, publish_period=0.01),
        "gait": LogVectorOutput(gait.GetOutputPort("gait_vector"), builder, publish_period=0.01),
        "state": LogVectorOutput(plant.get_state_output_port(), builder, publish_period=0.01),
    }
    diagram = builder.Build()
    return diagram, plant, model, monitor, drawer, logs, q0


@pytest.fixture(scope="module")
def heel_rise():
    diagram, plant, model, monitor, _, logs, q0 = _heel_rise_diagram()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), q0)
    simulator.AdvanceTo(0.6)
    data = {name: logger.FindLog(root) for name, logger in logs.items()}
    return plant, model, monitor, data


def test_knee_is_a_segment_while_flat_and_an_ellipse_on_the_toe(heel_rise):
    plant, model, monitor, data = heel_rise
    drm = data["drm"].data()
    gait = data["gait"].data()
    state = data["state"].data()
    t = data["drm"].sample_times()
    toe = gait[4] > 0.5
    support_left = gait[1] > 0.5
    knee_rank = drm[monitor.vector_index("drm_rank.support_knee")]
    ankle_rank = drm[monitor.vector_index("drm_rank.support_ankle")]
    classified = t >= 0.02  # the gait system's first classification is at its first update
    flat, pivot = classified & ~toe, classified & toe
    assert not support_left[classified].any()
    assert flat.sum() >= 10 and pivot.sum() >= 10, "the simulated step must show both phases"
    assert t[flat].max() < t[pivot].min()  # flat first, then the heel rises (I then II)
    np.testing.assert_array_equal(knee_rank[flat], 1)
    np.testing.assert_array_equal(knee_rank[pivot], 2)
    np.testing.assert_array_equal(ankle_rank[flat], 0)
    np.testing.assert_array_equal(ankle_rank[pivot], 1)
    # The monitor's own flag is the gait report's.
    np.testing.assert_array_equal(drm[monitor.vector_index("toe_pivot")][classified] > 0.5, toe[classified])

    # Physics: the heel is really off the ground on the toe, on it while flat.
    context = plant.CreateDefaultContext()
    foot = plant.GetBodyByName("right_foot").body_frame()
    heel_z = []
    for k in range(len(t)):
        plant.SetPositionsAndVelocities(context, state[:, k])
        heel_z.append(plant.CalcPointsPositions(context, foot, model.p_FootHeel, plant.world_frame())[2, 0])
    heel_z = np.array(heel_z)
    assert heel_z[flat].max() < 2e-3
    assert heel_z[pivot][-5:].min() > 0.01

    # Geometry: the flat-foot knee segment is perpendicular to ankle->knee (the
    # knee turns about the fixed ankle); on the toe, the ankle's segment is
    # perpendicular to toe->ankle.
    for k in (np.flatnonzero(flat)[-1], np.flatnonzero(pivot)[-1]):
        plant.SetPositionsAndVelocities(context, state[:, k])
        sample = monitor.evaluator.Evaluate(context, "right", bool(toe[k]))
        ellipsoids = {e.label: e for e in sample.drm_ellipsoids}
        if not toe[k]:
            radius = ellipsoids["support_knee"].p_WC - ellipsoids["support_ankle"].p_WC
            direction = ellipsoids["support_knee"].R_WE[:, 0]
        else:
            p_toe = plant.CalcPointsPositions(context, foot, model.p_FootToe, plant.world_frame())[:, 0]
            radius = ellipsoids["support_ankle"].p_WC - p_toe
            direction = ellipsoids["support_ankle"].R_WE[:, 0]
        assert abs(direction @ radius) < 1e-9 * np.linalg.norm(radius)


def test_ellipsoids_are_drawn_and_recorded_in_meshcat():
    meshcat = Meshcat()
    diagram, plant, model, monitor, drawer, _, q0 = _heel_rise_diagram(meshcat=meshcat)
    assert isinstance(drawer, MeshcatDrmEllipsoids)
    assert drawer.get_input_port(0).get_name() == "drm_ellipsoids"
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), q0)
    meshcat.StartRecording(frames_per_second=30.0, set_visualizations_while_recording=False)
    simulator.AdvanceTo(0.5)
    meshcat.StopRecording()
    for label in monitor.params.link_labels:
        assert meshcat.HasPath(f"/drm_ellipsoids/{label}/shape")
    meshcat.PublishRecording()
    html = meshcat.StaticHtml()
    # The animation is embedded as base64 msgpack: decode and look for the
    # ellipsoid tracks (path, scale and visibility).
    import base64
    import re

    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", html)]
    animations = [b for b in blobs if b"set_animation" in b]
    assert animations, "no animation in the static HTML"
    animation = b"".join(animations)
    assert b"/drm_ellipsoids/support_knee" in animation
    assert b".scale" in animation and b".visible" in animation


def test_monitor_and_library_give_the_same_ranks_and_radii(heel_rise):
    """One eq. 14: the monitor's DRM and RM of every point are the DRM library's
    per-link ellipsoids (systems.drm.drm_ellipsoid, rm_ellipsoid) of the same
    support-rooted matrices, rank rule included, along a simulated heel rise
    (foot flat, then on the toe; the standing trunk near its singularity)."""
    plant, _, monitor, data = heel_rise
    evaluator = monitor.evaluator
    state, gait = data["state"].data(), data["gait"].data()
    context = plant.CreateDefaultContext()
    seen = set()
    for k in range(0, state.shape[1], 2):
        plant.SetPositionsAndVelocities(context, state[:, k])
        toe = bool(gait[4, k] > 0.5)
        sample = evaluator.Evaluate(context, "right", toe)
        _, mats = evaluator.CalcMatrices(context, "right", toe)
        for i, label in enumerate(sample.labels):
            drm = drm_ellipsoid(mats.J_links[i], mats.J_task, mats.M)
            rm = rm_ellipsoid(mats.J_links[i], mats.J_task)
            assert sample.drm_rank[i] == drm.rank and sample.rm_rank[i] == rm.rank, (k, label)
            np.testing.assert_allclose(sample.drm_radii[i, :2], drm.radii, rtol=1e-9, atol=0)
            np.testing.assert_allclose(sample.rm_radii[i, :2], rm.radii, rtol=1e-9, atol=0)
            assert sample.drmm[i] == pytest.approx(float(drm.measure), rel=1e-9, abs=0)
            seen.add((label, toe, int(drm.rank)))
    # Both phases were compared: the knee a segment flat, an ellipse on the toe.
    assert ("support_knee", False, 1) in seen and ("support_knee", True, 2) in seen


def test_monitor_keeps_its_plant_context_in_its_context(free):
    """No plant context outside the Context (a cache entry, as Drake's
    InverseDynamics), no support-rooted chain shared with another system: two
    contexts of one monitor evaluate independently."""
    plant, model, dynamics = free
    monitor = DrmMonitor(plant=plant, humanoid=model,
                         gait_report_model=initial_report(GaitStateParams()))
    assert not [v for v in vars(monitor).values() if isinstance(v, Context)]
    assert monitor.evaluator.support_rooted is not dynamics
    report = initial_report(GaitStateParams())
    contexts, expected = [], []
    for pitch in (0.0, 0.2):
        plant_context = plant.CreateDefaultContext()
        _bent_state(plant, model, plant_context, "right", pitch)
        x = plant.GetPositionsAndVelocities(plant_context)
        context = monitor.CreateDefaultContext()
        monitor.get_input_port(0).FixValue(context, x)
        monitor.get_input_port(1).FixValue(context, report)
        contexts.append(context)
        expected.append(monitor.evaluator.Evaluate(plant_context, "right", False).drmsi)
    for context in contexts + contexts[::-1]:
        monitor.ExecuteInitializationEvents(context)
    values = [monitor.get_output_port(0).Eval(c)[0] for c in contexts]
    assert values[0] != values[1]
    np.testing.assert_array_equal(values, expected)


def test_sample_round_trips_through_the_discrete_state(free):
    """The monitor keeps a sample as two discrete vectors (no abstract state,
    no unrestricted update: those make the Simulator copy and invalidate the
    whole diagram's state at every sample); the drm_ellipsoids output rebuilds
    the very sample that Evaluate gives, field by field, bit for bit."""
    plant, model, _ = free
    monitor = DrmMonitor(plant=plant, humanoid=model,
                         gait_report_model=initial_report(GaitStateParams()))
    assert monitor.num_abstract_states() == 0
    evaluator = monitor.evaluator
    plant_context = plant.CreateDefaultContext()
    _bent_state(plant, model, plant_context, "left", 0.15)
    sample = evaluator.Evaluate(plant_context, "left", True, time=0.25)
    rebuilt = evaluator.SampleFromVectors(sample.vector(), evaluator.drawing_vector(sample))
    for field in dataclasses.fields(sample):
        mine, theirs = getattr(rebuilt, field.name), getattr(sample, field.name)
        if isinstance(theirs, np.ndarray):
            assert mine.dtype == theirs.dtype and np.array_equal(mine, theirs), field.name
        else:
            assert mine == theirs, field.name
    report = dataclasses.replace(initial_report(GaitStateParams()), support_side="left", toe_pivot=True)
    context = monitor.CreateDefaultContext()
    monitor.get_input_port(0).FixValue(context, plant.GetPositionsAndVelocities(plant_context))
    monitor.get_input_port(1).FixValue(context, report)
    monitor.ExecuteInitializationEvents(context)
    output = monitor.get_drm_ellipsoids_output_port().Eval(context)
    np.testing.assert_array_equal(output.scaled_singular_values, sample.scaled_singular_values)
    np.testing.assert_array_equal(output.p_WC, sample.p_WC)
    assert output.drm_ellipsoids[1].dimension == sample.drm_ellipsoids[1].dimension
    assert (output.support_side, output.toe_pivot, output.time) == ("left", True, 0.0)


def test_a_sample_made_from_its_fields_equals_the_dataclass_made_one():
    """DrmSample._of_fields (the monitor's fast construction) makes the instance __init__ makes."""
    from systems.drm_monitor import DrmSample
    L = 2
    fields = dict(
        time=0.25, support_side="left", toe_pivot=False, coordinate_names=("a", "b"),
        labels=("knee", "hip"), joint_names=("left_knee", "left_hip"), drmsi=1.5, rmsi=2.5,
        drmm=np.array([1.0, 2.0]), rmm=np.array([3.0, 4.0]), drm_rank=np.array([1, 2]),
        rm_rank=np.array([2, 2]), dynamic_manipulability=7.0, p_WC=np.zeros((L, 3)),
        axes=np.tile(np.eye(2), (2 * L, 1, 1)), rows_in_world=np.eye(3)[:, [0, 2]],
        scaled_singular_values=np.ones((2 * L, 2)))
    assert set(fields) == {f.name for f in dataclasses.fields(DrmSample)}
    fast = DrmSample._of_fields(**{k: (v.copy() if isinstance(v, np.ndarray) else v)
                                   for k, v in fields.items()})
    slow = DrmSample(**{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in fields.items()})
    assert repr(fast) == repr(slow)
    for name in DrmSample._ARRAY_FIELDS:
        assert not getattr(fast, name).flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.drmsi = 0.0
    np.testing.assert_array_equal(fast.vector(), slow.vector())
    np.testing.assert_array_equal(fast.drm_radii, slow.drm_radii)
