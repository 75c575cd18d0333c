"""The walking diagram: humanoid + ground + target, pose sensor, gait state, VLS controller.

One builder, :func:`build_walking_diagram`, reads top to bottom like Drake's
hardware_sim: plant and scene graph, models, Finalize, then the systems, the
loggers, the optional Meshcat visualizer, Build. Everything comes from a
typed :class:`diagrams.scenario.Scenario`.

Data flow::

    plant.state ───────> pose_sensor ──X_HR──────────────┐
    plant.contact_results, plant.state ──> gait_state ──gait_report──> vls_controller ──actuation──> plant
    plant.state ─────────────────────────────────────────┘

With ``scenario.pose_estimator.enabled`` the pose estimator
(systems/pose_estimator.py) sits between the sensor and the controller:
pose_sensor ──X_HR──> pose_estimator ──X_HR──> vls_controller, fed also by
the plant state (its joint positions: the encoders) and the gait state's
``gait_vector`` (the support side).

With ``scenario.drm_monitor.enabled`` the DRM monitor (systems/drm_monitor.py)
is added, fed by the plant state and the gait report, with its ``drm_vector``
logger (and its Meshcat ellipsoids when a Meshcat is given).

Disturbances (docs/disturbances.md), each absent from the diagram when off:
``ground_slope_rad`` turns the ground (:func:`ground_pose`) and places the
initial posture on it (:func:`_place_on_slope`); ``payload`` welds a mass to
the trunk (:func:`add_payload`); ``pushes`` adds the push system
(:func:`add_pushes`: gait report -> push_forces -> plant applied forces).
"""

import math

from dataclasses import dataclass, field

import numpy as np

from pydrake.geometry import Box, MeshcatVisualizer, MeshcatVisualizerParams, Role, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput

from diagrams.scenario import PayloadConfig, Scenario, ScenarioError, validate_scenario
from models.humanoid import add_ground, add_humanoid, load_humanoid_params, standing_positions
from systems.drm_monitor import add_walk_drm_monitor
from systems.gait_state import GaitStateParams, GaitStateSystem
from systems.pose_estimator import HeadPoseEstimator
from systems.pose_sensor import HeadPoseSensor
from systems.push_forces import Push, PushForces
from systems.support_rooted import SupportRootedDynamics
from systems.joint_pd import PART_JOINT_GROUPS, apply_joint_pd_driver
from systems.vls_controller import make_vls_controller
from systems.vls_law import VlsLaw


@dataclass
class WalkingHandles:
    """What a caller needs from the built walking diagram."""

    plant: object
    scene_graph: object
    humanoid: object
    target_body: object
    pose_sensor: HeadPoseSensor
    gait_state: GaitStateSystem
    # The controller: systems.vls_law.VlsLaw (mode paper) or its augmented
    # subclass (systems.vls_controller.AugmentedVlsController).
    controller: VlsLaw
    # A support-rooted dynamics for callers (benchmarks, notebooks); each
    # system of the diagram has its own (none is shared).
    support_rooted: SupportRootedDynamics
    # VectorLogSinks by name: "state", "gait_vector", "actuation" (controller
    # output), "net_actuation" (plus Drake's joint PD, as applied), "head_error",
    # "torque_terms", "desired_head" (and "pd_desired_state" when Drake's joint
    # PDs are used, "drm_vector" with the DRM monitor). A logger publishing at
    # t logs the values that the plant's step at t reads.
    loggers: dict
    # Full plant state [q; v] at t = 0 (set by set_initial_state).
    initial_state: np.ndarray
    # Joint names under Drake's joint PD (scenario.joint_pd; empty in the paper mode).
    pd_joints: tuple = ()
    meshcat_visualizer: object = None
    # Optional systems by name: "drm_monitor", "drm_meshcat", "pushes", "pose_estimator".
    extras: dict = field(default_factory=dict)
    # Slope of the ground [rad] (scenario.ground_slope_rad); heights "above
    # the ground" are measured from the sloped plane.
    ground_slope_rad: float = 0.0
    # The payload body welded to the trunk, or None.
    payload_body: object = None

    def set_initial_state(self, root_context) -> None:
        """Writes initial_state into the plant's part of a diagram context."""
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositionsAndVelocities(
            plant_context, self.humanoid.model_instance, self.initial_state)


def _initial_state(plant, humanoid, scenario: Scenario) -> np.ndarray:
    """The scenario's initial posture: both feet on the ground, lowest sole point at z = 0."""
    init = scenario.initial
    context = plant.CreateDefaultContext()
    q = standing_positions(plant, humanoid, knee=init.knee_flexion_rad)
    plant.SetPositions(context, q)
    instance = humanoid.model_instance
    a = init.stance_half_angle_rad
    support = scenario.gait.initial_support_side
    swing = humanoid.other_side(support)
    for side, hip_offset in ((support, +a), (swing, -a)):
        hip = plant.GetJointByName(f"{side}_hip", instance)
        ankle = plant.GetJointByName(f"{side}_ankle", instance)
        hip.set_angle(context, hip.get_angle(context) + hip_offset)
        # Keep the foot flat: hip + knee + ankle + base pitch = 0.
        ankle.set_angle(context, ankle.get_angle(context) - hip_offset - init.lean_rad)
    plant.GetJointByName("base_pitch", instance).set_angle(context, init.lean_rad)
    slope = scenario.ground_slope_rad
    if slope != 0.0:
        _place_on_slope(plant, context, humanoid, slope)
    base_z = plant.GetJointByName("base_z", instance)
    lowest = np.inf
    for side in ("left", "right"):
        foot = plant.GetBodyByName(f"{side}_foot", instance)
        p = plant.CalcPointsPositions(
            context, foot.body_frame(),
            np.column_stack([humanoid.p_FootHeel, humanoid.p_FootToe]), plant.world_frame())
        if slope != 0.0:
            # Distance above the sloped plane, turned into a vertical shift.
            normal = ground_pose(slope).rotation().matrix()[:, 2]
            lowest = min(lowest, float((normal @ p).min()) / math.cos(slope))
        else:
            lowest = min(lowest, float(p[2].min()))
    base_z.set_translation(context, base_z.get_translation(context) - lowest)
    if init.velocity_rule == "pivot_support_foot":
        plant.SetVelocities(context, _pivot_velocities(
            plant, context, humanoid, support, init.forward_speed_mps))
    else:
        plant.GetJointByName("base_x", instance).set_translation_rate(
            context, init.forward_speed_mps)
    return plant.GetPositionsAndVelocities(context, instance)


def ground_pose(slope_rad: float) -> RigidTransform:
    """X_WG of the ground for a slope [rad]: turned about world y, rising along +x when > 0.

    The ground half-space is z_G <= 0; gravity stays along -z_W.
    """
    return RigidTransform(RotationMatrix.MakeYRotation(-slope_rad), np.zeros(3))


def ground_height(x_m, slope_rad: float):
    """World height of the (sloped) ground surface at world x [m]."""
    return x_m * math.tan(slope_rad)


def _place_on_slope(plant, context, humanoid, slope_rad: float) -> None:
    """Turns both legs about the hip axis by the slope, so the feet lie flat on the slope.

    The hips are on the pelvis (waist) frame's y axis, so turning both hip
    angles by -slope turns both legs, feet included, rigidly about it: the
    feet keep their flat relative placement and lie on a plane of the
    ground's slope, and the pelvis and trunk stay upright (gravity vertical).
    The caller then shifts the body vertically onto the ground.
    """
    instance = humanoid.model_instance
    for side in ("left", "right"):
        hip = plant.GetJointByName(f"{side}_hip", instance)
        hip.set_angle(context, hip.get_angle(context) - slope_rad)


def add_sloped_ground(plant, scenario: Scenario):
    """The ground of a scenario: flat (z <= 0), or turned by ground_slope_rad with a visual."""
    slope = scenario.ground_slope_rad
    if slope == 0.0:
        return add_ground(plant, friction=scenario.ground_friction)
    X_WG = ground_pose(slope)
    ground = add_ground(plant, friction=scenario.ground_friction, X_WG=X_WG)
    # A thin box whose top face is the sloped plane (the flat ground has no visual).
    thickness = 0.02
    plant.RegisterVisualGeometry(
        plant.world_body(), X_WG @ RigidTransform([0.0, 0.0, -thickness / 2]),
        Box(40.0, 4.0, thickness), "sloped_ground_visual", np.array([0.55, 0.6, 0.5, 1.0]))
    return ground


# Trunk segments, bottom to top, with the joint that places each on the one below
# (waist_pitch and waist_roll put the lower body at the pelvis); the neck tops the trunk.
_TRUNK_SEGMENTS = (("lower_body", ("waist_pitch", "waist_roll")),
                   ("middle_body", ("middle_body_pitch",)),
                   ("upper_body", ("upper_body_pitch",)))


def add_payload(plant, humanoid, payload: PayloadConfig):
    """Welds a solid sphere of payload.mass_kg to the trunk; returns its body (None if mass 0).

    The payload's centre is payload.height_m above the pelvis (waist origin)
    along the upright trunk and payload.forward_m ahead of its axis, on the
    trunk segment that spans that height. It is a body of the humanoid's
    model instance, so the controller's model (the same plant: gravity
    compensation, the weight) includes it: a known payload.
    """
    if payload.mass_kg == 0.0:
        return None
    instance = humanoid.model_instance

    def joint_height(name):
        return float(plant.GetJointByName(name, instance).frame_on_parent()
                     .GetFixedPoseInBodyFrame().translation()[2])

    segment, segment_height = None, 0.0
    for name, joints in _TRUNK_SEGMENTS:
        height = segment_height + sum(joint_height(joint) for joint in joints)
        if segment is not None and payload.height_m < height:
            break
        segment, segment_height = name, height
    top = segment_height + joint_height("neck")
    if payload.height_m > top:
        raise ScenarioError(f"scenario key 'payload.height_m': {payload.height_m} m is above the "
                            f"trunk (the neck is {top:.3f} m above the pelvis)")
    body = plant.AddRigidBody("payload", instance, SpatialInertia.SolidSphereWithMass(
        payload.mass_kg, payload.radius_m))
    X_SP = RigidTransform([payload.forward_m, 0.0, payload.height_m - segment_height])
    plant.WeldFrames(plant.GetBodyByName(segment, instance).body_frame(), body.body_frame(), X_SP)
    if plant.geometry_source_is_registered():
        plant.RegisterVisualGeometry(body, RigidTransform(), Sphere(payload.radius_m),
                                     "payload_visual", np.array([0.2, 0.3, 0.8, 1.0]))
    return body


def add_pushes(builder, scenario: Scenario, plant, humanoid, gait_state):
    """The push system of scenario.pushes, wired gait report -> pushes -> plant; None if none."""
    if not scenario.pushes:
        return None
    pushes = []
    for i, push in enumerate(scenario.pushes):
        if not plant.HasBodyNamed(push.body, humanoid.model_instance):
            raise ScenarioError(f"scenario key 'pushes[{i}].body': the humanoid has no body "
                                f"'{push.body}'")
        pushes.append(Push(
            body_index=plant.GetBodyByName(push.body, humanoid.model_instance).index(),
            force_W=tuple(push.force_n), p_BoBq_B=tuple(push.point_m),
            duration_s=push.duration_s, start_time_s=push.start_time_s,
            step=push.step, phase=push.phase))
    system = builder.AddNamedSystem("push_forces", PushForces(
        pushes, plant_time_step_s=plant.time_step(), update_period_s=gait_state.params.period,
        update_offset_s=gait_state.update_offset,
        gait_report_model=gait_state.GetOutputPort("gait_report").Allocate().get_value()))
    builder.Connect(gait_state.GetOutputPort("gait_report"), system.GetInputPort("gait_report"))
    builder.Connect(system.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())
    return system


def _pivot_velocities(plant, context, humanoid, support: str, pelvis_speed: float) -> np.ndarray:
    """Generalized velocities of a rigid body turning about the support ankle.

    All joints are still except the support ankle, which turns back at the
    body's pitch rate w so that the support foot is at rest (its world pitch
    rate is base pitch + hip + knee + ankle rates = 0); the base x, z rates
    make the support ankle point still. w is scaled so that the pelvis
    (base_x) moves forward at pelvis_speed [m/s].
    """
    instance = humanoid.model_instance
    v = np.zeros(plant.num_velocities())
    pitch = plant.GetJointByName("base_pitch", instance).velocity_start()
    ankle = plant.GetJointByName(f"{support}_ankle", instance).velocity_start()
    base_xz = [plant.GetJointByName(name, instance).velocity_start()
               for name in ("base_x", "base_z")]
    v[pitch], v[ankle] = 1.0, -1.0
    foot = plant.GetBodyByName(f"{support}_foot", instance)
    J_WFo = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, foot.body_frame(), np.zeros(3),
        plant.world_frame(), plant.world_frame())
    rows = [0, 2]
    # Solve J[:, base_xz] v_xz = -J v for the x and z rows (foot origin = ankle axis).
    v[base_xz] = np.linalg.solve(J_WFo[np.ix_(rows, base_xz)], -J_WFo[rows] @ v)
    if abs(v[base_xz[0]]) < 1e-9:
        raise ValueError("initial.velocity_rule 'pivot_support_foot': the pelvis is level "
                         "with the support ankle, no pitch rate gives it a forward speed")
    return v * (pelvis_speed / v[base_xz[0]])


@dataclass
class WalkingPlant:
    """The plant part of the walking diagram (see :func:`add_walking_plant`)."""

    plant: object
    scene_graph: object
    humanoid: object
    # The fixed target object (a welded visible cube) and its pose X_WR.
    target_body: object
    X_WR: RigidTransform
    # Joint names whose actuators use Drake's implicit joint PD (the
    # controller drives their desired state); empty in the paper mode.
    pd_joints: tuple = ()
    # The payload body welded to the trunk (scenario.payload), or None.
    payload_body: object = None


def add_walking_plant(builder, scenario: Scenario) -> WalkingPlant:
    """Adds the finalized plant of a scenario to builder: ground, humanoid, target, joint PDs.

    The plant and scene graph (discrete, the scenario's contact
    approximation), the ground, the humanoid, the fixed target object, and
    Drake's implicit joint PD gains that the scenario's controller switches
    ask for. Shared by :func:`build_walking_diagram` and the benchmarks, so
    that a benchmark's plant is the walking plant.
    """
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name("plant")

    # Models: ground, humanoid, the fixed target object (a welded visible cube).
    add_sloped_ground(plant, scenario)
    params = (load_humanoid_params(scenario.humanoid_params_file)
              if scenario.humanoid_params_file else None)
    humanoid = add_humanoid(plant, params)
    payload_body = add_payload(plant, humanoid, scenario.payload)
    target_instance = plant.AddModelInstance("vls_target")
    target_body = plant.AddRigidBody(
        "vls_target", target_instance,
        SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidBox(1.0, 1.0, 1.0)))
    X_WR = RigidTransform(RollPitchYaw(scenario.target.rpy_rad), scenario.target.position_m)
    plant.WeldFrames(plant.world_frame(), target_body.body_frame(), X_WR)
    size = scenario.target.size_m
    plant.RegisterVisualGeometry(target_body, RigidTransform(), Box(size, size, size),
                                 "vls_target_visual", np.array([0.9, 0.1, 0.1, 1.0]))

    # Drake's implicit joint PD (systems/joint_pd.py): the scenario's driver
    # config, set before Finalize; the controller drives the desired state.
    # Mode "paper" is the law alone: no joint PD. The hips' and knees' gains
    # are the trunk_upright and knee_pd parts' PDs: none while the part is off.
    pd_joints = ()
    if scenario.controller.mode == "augmented":
        parts_off = [part for part in PART_JOINT_GROUPS if not scenario.controller.uses(part)]
        pd_joints = apply_joint_pd_driver(plant, humanoid.model_instance, scenario.joint_pd,
                                          parts_off=parts_off)

    plant.Finalize()
    return WalkingPlant(plant=plant, scene_graph=scene_graph, humanoid=humanoid,
                        target_body=target_body, X_WR=X_WR, pd_joints=pd_joints,
                        payload_body=payload_body)


def build_walking_diagram(scenario: Scenario, *, meshcat=None):
    """Builds the VLS walking diagram; returns (diagram, WalkingHandles).

    meshcat: a pydrake.geometry.Meshcat to visualize (and record) on, or None.
    """
    validate_scenario(scenario)
    builder = DiagramBuilder()

    # Plant, scene graph and models (ground, humanoid, target, joint PDs), finalized.
    walking_plant = add_walking_plant(builder, scenario)
    plant, scene_graph = walking_plant.plant, walking_plant.scene_graph
    humanoid, target_body = walking_plant.humanoid, walking_plant.target_body
    X_WR, pd_joints = walking_plant.X_WR, walking_plant.pd_joints
    ctrl = scenario.controller
    initial_state = _initial_state(plant, humanoid, scenario)

    # Pose sensor: target pose in the head camera frame (eq. 30's H_T_R).
    sensor_config = scenario.pose_sensor
    head_body = plant.GetBodyByName("head", humanoid.model_instance)
    pose_sensor = builder.AddNamedSystem("pose_sensor", HeadPoseSensor(
        plant=plant, head_body_index=head_body.index(), target_body_index=target_body.index(),
        X_BH=RigidTransform(ctrl.camera_offset_m),
        sample_period_s=sensor_config.sample_period_s, latency_s=sensor_config.latency_s,
        position_noise_std_m=sensor_config.position_noise_std_m,
        angle_noise_std_rad=sensor_config.angle_noise_std_rad,
        drop_probability=sensor_config.drop_probability, seed=sensor_config.seed))
    builder.Connect(plant.get_state_output_port(), pose_sensor.GetInputPort("state"))

    # Gait state (Table 2): support side, t1, toe pivot.
    gait = scenario.gait
    gait_state = builder.AddNamedSystem("gait_state", GaitStateSystem(
        plant, humanoid, GaitStateParams(
            slip_speed_epsilon=gait.slip_speed_epsilon_mps,
            min_normal_force=gait.min_normal_force_n,
            initial_support_side=gait.initial_support_side,
            period=gait.period_s,
            exchange_load_share=gait.exchange_load_share,
            exchange_hold_updates=gait.exchange_hold_updates,
            fallen_head_height=scenario.fall.min_head_height_m)))
    builder.Connect(plant.get_contact_results_output_port(),
                    gait_state.GetInputPort("contact_results"))
    builder.Connect(plant.get_state_output_port(), gait_state.GetInputPort("state"))

    # Pushes (scenario.pushes): external forces on named bodies, timed by the clock or the gait.
    extras = {}
    push_forces = add_pushes(builder, scenario, plant, humanoid, gait_state)
    if push_forces is not None:
        extras["pushes"] = push_forces

    # VLS controller (eq. 30-33, plus the augmented parts), 3 ms zero-order hold.
    gait_report_model = gait_state.GetOutputPort("gait_report").Allocate().get_value()
    controller = builder.AddNamedSystem("vls_controller", make_vls_controller(
        plant=plant, humanoid=humanoid, config=ctrl, X_WR=X_WR,
        gait_report_model=gait_report_model, ground_slope_rad=scenario.ground_slope_rad))
    # Pose estimator (scenario.pose_estimator.enabled): sensor -> estimator -> controller.
    X_HR_port = pose_sensor.GetOutputPort("X_HR")
    if scenario.pose_estimator.enabled:
        estimator = builder.AddNamedSystem("pose_estimator", HeadPoseEstimator(
            plant, humanoid, X_BH=RigidTransform(ctrl.camera_offset_m),
            sample_period_s=sensor_config.sample_period_s, latency_s=sensor_config.latency_s,
            # An eighth of a plant step after the gait-state update: both are discrete updates,
            # which read the state from before any update of their instant, so the estimator
            # reads the support side this update wrote; no plant step in between (the same
            # kinematics), nor the quarter-step events of the pushes and diagrams/stability.
            exchange_check_period_s=gait_state.params.period,
            exchange_check_offset_s=gait_state.update_offset + 0.125 * plant.time_step()))
        builder.Connect(X_HR_port, estimator.GetInputPort("X_HR_measured"))
        builder.Connect(plant.get_state_output_port(), estimator.GetInputPort("state"))
        builder.Connect(gait_state.GetOutputPort("gait_vector"),
                        estimator.GetInputPort("gait_vector"))
        X_HR_port = estimator.GetOutputPort("X_HR")
        extras["pose_estimator"] = estimator
    builder.Connect(X_HR_port, controller.GetInputPort("X_HR"))
    builder.Connect(gait_state.GetOutputPort("gait_report"),
                    controller.GetInputPort("gait_report"))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    if pd_joints:
        builder.Connect(controller.GetOutputPort("pd_desired_state"),
                        plant.get_desired_state_input_port(humanoid.model_instance))

    # DRM monitor (scenario.drm_monitor.enabled): DRM of the support-rooted
    # chain along the walk, fed by the plant state and the gait report.
    if scenario.drm_monitor.enabled:
        monitor, drawer = add_walk_drm_monitor(
            builder, scenario=scenario, plant=plant, humanoid=humanoid,
            gait_state=gait_state, meshcat=meshcat)
        extras["drm_monitor"] = monitor
        if drawer is not None:
            extras["drm_meshcat"] = drawer

    # Loggers.
    period = scenario.logging.log_period_s
    loggers = {}
    for name, port in (
            ("state", plant.get_state_output_port(humanoid.model_instance)),
            ("gait_vector", gait_state.GetOutputPort("gait_vector")),
            ("actuation", controller.GetOutputPort("actuation")),
            # Controller actuation plus Drake's joint-PD torques, as applied.
            ("net_actuation", plant.get_net_actuation_output_port(humanoid.model_instance)),
            ("head_error", controller.GetOutputPort("head_error")),
            ("torque_terms", controller.GetOutputPort("torque_terms")),
            ("desired_head", controller.GetOutputPort("desired_head"))):
        logger = LogVectorOutput(port, builder, publish_period=period)
        logger.set_name(f"{name}_logger")
        loggers[name] = logger
    if pd_joints:
        # The desired [q; v] that Drake's joint PDs track (actuator order).
        logger = LogVectorOutput(controller.GetOutputPort("pd_desired_state"), builder,
                                 publish_period=period)
        logger.set_name("pd_desired_state_logger")
        loggers["pd_desired_state"] = logger
    if "drm_monitor" in extras:
        logger = LogVectorOutput(extras["drm_monitor"].GetOutputPort("drm_vector"), builder,
                                 publish_period=scenario.drm_monitor.period_s)
        logger.set_name("drm_vector_logger")
        loggers["drm_vector"] = logger

    # Optional Meshcat visualizer (its recording becomes the static HTML).
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(
                publish_period=scenario.logging.meshcat_period_s, role=Role.kIllustration))

    diagram = builder.Build()
    diagram.set_name("vls_walking")
    handles = WalkingHandles(
        plant=plant, scene_graph=scene_graph, humanoid=humanoid, target_body=target_body,
        pose_sensor=pose_sensor, gait_state=gait_state, controller=controller,
        support_rooted=SupportRootedDynamics(plant, humanoid), loggers=loggers,
        initial_state=initial_state, pd_joints=pd_joints,
        meshcat_visualizer=visualizer, extras=extras,
        ground_slope_rad=scenario.ground_slope_rad, payload_body=walking_plant.payload_body)
    return diagram, handles


class FallMonitor:
    """A Simulator monitor that stops a walk at a fall.

    Every ``fall.check_period_s`` of simulated time it compares the neck (the
    head body origin) and the pelvis (waist body) heights above the ground
    (the sloped plane's height at their x, with ground_slope_rad) with
    ``fall.min_head_height_m`` and ``fall.min_pelvis_height_m``; at a fall it
    records the time and the reason and ends the simulation
    (``EventStatus.ReachedTermination``). Use:
    ``simulator.set_monitor(FallMonitor(diagram, handles, root_context, scenario.fall))``.
    """

    def __init__(self, diagram, handles: WalkingHandles, root_context, fall_config):
        self._diagram = diagram
        self._plant = handles.plant
        self._plant_context = handles.plant.GetMyContextFromRoot(root_context)
        instance = handles.humanoid.model_instance
        self._head = handles.plant.GetBodyByName("head", instance)
        self._waist = handles.plant.GetBodyByName("waist", instance)
        self._config = fall_config
        self._slope = handles.ground_slope_rad
        self._next_check_s = 0.0
        # Time of the fall [s], None while the robot stands or walks.
        self.fell_at_s = None
        # Which height fell below its threshold ("" before a fall).
        self.reason = ""

    # The Simulator calls the monitor after every step (4 per 3 ms control
    # cycle) and copies the returned status: one "did nothing" serves all.
    _DID_NOTHING = EventStatus.DidNothing()

    def __call__(self, context):
        t = context.get_time()
        if t < self._next_check_s:
            return self._DID_NOTHING
        self._next_check_s = t + self._config.check_period_s
        p_head = self._plant.EvalBodyPoseInWorld(self._plant_context, self._head).translation()
        p_waist = self._plant.EvalBodyPoseInWorld(self._plant_context, self._waist).translation()
        z_head, z_waist = p_head[2], p_waist[2]
        if self._slope != 0.0:
            z_head -= ground_height(p_head[0], self._slope)
            z_waist -= ground_height(p_waist[0], self._slope)
        reason = ""
        if z_head < self._config.min_head_height_m:
            reason = f"head at {z_head:.3f} m < {self._config.min_head_height_m} m"
        elif z_waist < self._config.min_pelvis_height_m:
            reason = f"pelvis at {z_waist:.3f} m < {self._config.min_pelvis_height_m} m"
        if reason:
            self.fell_at_s, self.reason = t, reason
            return EventStatus.ReachedTermination(self._diagram, reason)
        return self._DID_NOTHING
