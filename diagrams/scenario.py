"""Typed walking scenario: every parameter of a Visual Lifting walk, loaded from YAML.

The pattern is Drake's ``examples/hardware_sim``: a dataclass with a comment
on every field, read with :func:`pydrake.common.yaml.yaml_load_typed`, so that
an unknown key or a value of the wrong type is an error that names the key.
Values that the YAML loader cannot judge (a negative gain, an unknown enum
string) are checked by :func:`validate_scenario`, again naming the key.

Scenario files live in ``diagrams/scenarios/``; :func:`load_scenario` takes a
bare name (``"default"``, ``"paper_exact"``, ...) or a path to a YAML file.

Layering (hardware_sim's ``yaml_load_typed(..., defaults=...)``): a file may
start with ``base: NAME`` (a shipped scenario's name, or a YAML path relative
to the file). The base is loaded first (itself possibly layered) and the file
is merged into it: a nested mapping updates only the keys it names, a list
replaces the base's list whole, a scalar replaces the base's value. A layered
file without a ``name:`` is named after its file. ``docs/scenarios.md``
describes the shipped layers.

The ``controller:`` section is the law's parameters (``controller.kp``, ...),
the mode and each added part's config under its name
(``controller.knee_pd.enabled``, ...); ``joint_pd:`` holds Drake's joint-PD
gains (one driver config). A key of the old flat controller section is
refused with its new place (:data:`MOVED_KEYS`).

The plant's own settings (time step, discrete contact approximation,
penetration allowance, ...) are Drake's :class:`MultibodyPlantConfig`, the
``plant:`` key, passed as is to ``AddMultibodyPlant``.

Units: SI throughout (m, s, rad, N, N·m, kg).
"""


import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import typing

from pydrake.common.yaml import yaml_dump, yaml_dump_typed, yaml_load, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from models.humanoid import load_humanoid_params, paper_joint_names
from systems.drm_monitor import DrmMonitorConfig, monitor_params_from_config
from systems.gait_state import DEFAULT_FALLEN_HEAD_HEIGHT_M
from systems.joint_pd import JOINT_PD_GROUPS, JointPdDriverConfig
from systems.vls_controller import (
    ASSUMED_GROUNDS, CONTROLLER_MODES, DESIRED_HEAD_RULES, HIP_FEEDFORWARD_DIRECTIONS, SOLE_TORQUE_LOADS,
    SWING_FOOT_VERTICAL_PROFILES, SWING_KNEE_EXTEND_REFERENCES, VlsControllerConfig)

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
# Sane bounds (values outside make no physical sense or cannot be computed).
# The plant's time step [s]: at most the controller's zero-order-hold period
# (checked too), at least this; a smaller step would take hours per
# simulated second.
MIN_PLANT_TIME_STEP_S = 1.0e-5
# The Meshcat recording period [s]: faster than 1 kHz no display shows it,
# and the recorded animation grows without bound.
MIN_MESHCAT_PERIOD_S = 1.0e-3
# Memory the logged series of one walk may take [bytes] (the logs, their
# aligned copies and the compressed file; estimated by walk_log_bytes).
WALK_LOG_MEMORY_LIMIT_BYTES = 4 * 2**30
# Values of InitialConditionConfig.velocity_rule.
INITIAL_VELOCITY_RULES = ("pelvis", "pivot_support_foot")
# Values of the MultibodyPlantConfig string fields that a walk accepts.
DISCRETE_CONTACT_APPROXIMATIONS = ("sap", "similar", "lagged", "tamsi")
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
CONTACT_SURFACE_REPRESENTATIONS = ("polygon", "triangle")
# The key of a layered scenario file that names the scenario it builds on.
BASE_KEY = "base"

# Where the keys of the old flat ``controller:`` section went (issue 12: the
# section is split into the law's parameters, which stay where they were,
# each part's config under its name, and the joint-PD driver ``joint_pd:``).
# A file or a sweep key that still uses one is refused with its new place.
# Old key -> new key (a group of the driver: systems/joint_pd.py).
MOVED_KEYS = {
    "controller.gravity_compensation": "controller.gravity_compensation.enabled",
    "controller.gravity_compensation_fraction": "controller.gravity_compensation.fraction",
    "controller.gravity_compensation_pivoting_ankle":
        "controller.gravity_compensation.pivoting_ankle",
    "controller.gravity_compensation_support_ankle":
        "controller.gravity_compensation.support_ankle",
    "controller.ankle_within_sole": "controller.sole_clip.enabled",
    "controller.sole_torque_fraction": "controller.sole_clip.fraction",
    "controller.sole_heel_torque_fraction": "controller.sole_clip.heel_fraction",
    "controller.sole_torque_load": "controller.sole_clip.load",
    "controller.support_push_off": "controller.push_off.enabled",
    "controller.push_off_torque_nm": "controller.push_off.torque_nm",
    "controller.swing_push_off_phase": "controller.push_off.phase",
    "controller.trailing_push_off": "controller.push_off.trailing",
    "controller.trailing_push_off_torque_nm": "controller.push_off.trailing_torque_nm",
    "controller.swing_ankle_level": "controller.swing_ankle_level.enabled",
    "controller.swing_foot_toe_up_rad": "controller.swing_ankle_level.toe_up_rad",
    "controller.swing_ankle_kp": "controller.swing_ankle_level.kp",
    "controller.swing_ankle_max_nm": "controller.swing_ankle_level.max_nm",
    "controller.trunk_upright": "controller.trunk_upright.enabled",
    "controller.trunk_pitch_rad": "controller.trunk_upright.pitch_rad",
    "controller.trunk_kp": "joint_pd.gains.hips.kp",
    "controller.trunk_kd": "joint_pd.gains.hips.kd",
    "controller.swing_knee_pd": "controller.knee_pd.enabled",
    "controller.swing_knee_flexion_rad": "controller.knee_pd.swing_flexion_rad",
    "controller.swing_knee_duration_s": "controller.knee_pd.swing_duration_s",
    "controller.swing_knee_unload_fraction": "controller.knee_pd.unload_fraction",
    "controller.swing_knee_extend": "controller.knee_pd.swing_extend",
    "controller.swing_knee_extend_at_mid_swing": "controller.knee_pd.extend_at_mid_swing",
    "controller.swing_knee_extend_ahead_m": "controller.knee_pd.extend_ahead_m",
    "controller.swing_knee_extend_reference": "controller.knee_pd.extend_reference",
    "controller.swing_knee_extend_when_loaded": "controller.knee_pd.extend_when_loaded",
    "controller.landing_knee_flexion_rad": "controller.knee_pd.landing_flexion_rad",
    "controller.landing_knee_duration_s": "controller.knee_pd.landing_duration_s",
    "controller.support_knee_straight": "controller.knee_pd.support_straight",
    "controller.support_knee_straight_on_toe": "controller.knee_pd.support_straight_on_toe",
    "controller.knee_pd_kp": "joint_pd.gains.knees.kp",
    "controller.knee_pd_kd": "joint_pd.gains.knees.kd",
    "controller.swing_foot_trajectory": "controller.swing_leg_planner.enabled",
    "controller.swing_foot_duration_s": "controller.swing_leg_planner.duration_s",
    "controller.swing_foot_landing_ahead_m": "controller.swing_leg_planner.landing_ahead_m",
    "controller.swing_foot_speed_gain_s": "controller.swing_leg_planner.speed_gain_s",
    "controller.foot_placement_reference_speed_mps":
        "controller.swing_leg_planner.reference_speed_mps",
    "controller.swing_foot_clearance_m": "controller.swing_leg_planner.clearance_m",
    "controller.swing_foot_press_m": "controller.swing_leg_planner.press_m",
    "controller.swing_foot_vertical_profile": "controller.swing_leg_planner.vertical_profile",
    "controller.swing_foot_lift_delay_s": "controller.swing_leg_planner.lift_delay_s",
    # The posture PD is the driver's gains on the posture group (trunk, arms,
    # neck); a joint of its own is a key of joint_pd.gains.
    "controller.posture_pd": "joint_pd.gains.posture",
    "controller.posture_pd_joints": "joint_pd.gains (one key per joint name, or the group "
                                    "'posture')",
    "controller.posture_pd_kp": "joint_pd.gains.posture.kp",
    "controller.posture_pd_kd": "joint_pd.gains.posture.kd",
}


def moved_key_message(key: str) -> str | None:
    """'moved to ...' for a key of the old flat controller section, else None."""
    new = MOVED_KEYS.get(key)
    if new is None:
        return None
    return (f"moved to '{new}' (the controller section is now the law's parameters, each "
            f"part's config under its name and the joint-PD driver joint_pd: docs/scenarios.md)")


class ScenarioError(ValueError):
    """A scenario file or value is invalid; the message names the key."""


@dataclass
class TargetConfig:
    """The fixed target object Sigma_R that the head camera measures (eq. 30)."""

    # Position of the target frame origin in the world, p_WR [m]. The robot
    # walks along +x towards it; it only needs to be visible, not reachable.
    position_m: list[float] = field(default_factory=lambda: [6.0, 0.0, 1.55])
    # Orientation of the target frame in the world as roll, pitch, yaw [rad].
    # World-aligned by default, so that the pose error expressed in the target
    # frame is also expressed in world axes (see systems/vls_controller.py).
    rpy_rad: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Edge length of the visible cube drawn at the target [m] (no collision).
    size_m: float = 0.15


@dataclass
class PoseSensorConfig:
    """Options of the head pose sensor (systems/pose_sensor.py).

    All off by default: the paper measures the true H_T_R exactly.
    """

    # Sample period [s]; 0 = exact and continuous (direct feedthrough from the
    # plant's body poses). With a period > 0 the sensor holds each sample.
    sample_period_s: float = 0.0
    # Measurement latency [s]: a whole number of sample periods (needs
    # sample_period_s > 0 when > 0).
    latency_s: float = 0.0
    # Standard deviation of Gaussian noise on the measured position p_HR, per
    # axis of the head frame [m].
    position_noise_std_m: float = 0.0
    # Standard deviation of Gaussian noise on the measured orientation, per
    # component of a rotation vector applied in the head frame [rad].
    angle_noise_std_rad: float = 0.0
    # Probability that a sample is lost; the sensor then repeats the last good
    # measurement (frame hold). In [0, 1).
    drop_probability: float = 0.0
    # Seed of the noise and drop streams (sample k uses the stream (seed, k),
    # so a run is deterministic given the seed).
    seed: int = 0


@dataclass
class PoseEstimatorConfig:
    """The pose estimator between the pose sensor and the controller (systems/pose_estimator.py).

    Off by default: the controller reads the sensor directly, as in the paper.
    """

    # Insert the estimator: between camera frames and across the latency it
    # predicts X_HR from the joint encoders (leg odometry from the support
    # foot), re-anchored by every frame. With an exact sensor it passes the
    # measurement through (to rounding).
    enabled: bool = False


@dataclass
class InitialConditionConfig:
    """Initial posture and velocity of the humanoid."""

    # Knee flexion of both legs at t = 0 [rad] (0 = straight, held by the knee
    # limit).
    knee_flexion_rad: float = 0.0
    # Half the angle between the legs at t = 0 [rad]: the right leg (initial
    # support) stands this much behind vertical, the left ahead (a step
    # stance). 0 = feet together.
    stance_half_angle_rad: float = 0.0
    # Forward pitch of the whole body about the feet at t = 0 [rad].
    lean_rad: float = 0.0
    # Initial forward velocity of the pelvis [m/s].
    forward_speed_mps: float = 0.0
    # How forward_speed_mps is given to the body: "pelvis" sets only the
    # pelvis (base_x) rate, so at t = 0 every body, feet included, moves
    # forward at that speed (the feet then slide until friction stops them:
    # a shove rather than a walking speed); "pivot_support_foot" turns the
    # whole body rigidly about the support ankle with the support foot at
    # rest (its ankle turns back at the body's pitch rate), the pelvis moving
    # forward at forward_speed_mps: an inverted pendulum in mid-stance, with
    # the trailing foot lifting off.
    velocity_rule: str = "pelvis"


@dataclass
class FallConfig:
    """When a run counts as a fall: the one fall definition of a walk.

    The fall monitor (diagrams/walking.py) stops the run there, and the
    gait-state system reports "fallen" at the same neck height (it also
    reports a body other than a foot touching the ground).
    """

    # The head (neck point) below this world height is a fall [m].
    min_head_height_m: float = DEFAULT_FALLEN_HEAD_HEIGHT_M
    # The pelvis (waist origin) below this world height is a fall [m].
    min_pelvis_height_m: float = 0.55
    # How often the fall monitor checks [s].
    check_period_s: float = 0.01


@dataclass
class GaitConfig:
    """Parameters passed to the gait-state system (systems/gait_state.py)."""

    # Slip speed below which a foot sticks [m/s].
    slip_speed_epsilon_mps: float = 0.01
    # Normal force above which a heel or toe contact counts [N] (the
    # gait-state system's own default, under 1 % of the weight).
    min_normal_force_n: float = 5.0
    # Support leg at t = 0 ("left" or "right").
    initial_support_side: str = "right"
    # Update period of the gait-state system [s]: the paper's 3 ms sampling
    # (also the controller's period, so t1 is known at every control update).
    period_s: float = 3.0e-3
    # The landing foot's share of the two feet's normal force at or above
    # which the legs exchange (weight transfer; the paper does not say when
    # the roles swap between VI' and VII; systems/gait_state.py).
    exchange_load_share: float = 0.5
    # Updates just before the exchange at which the landing foot must already
    # be flat and sticking (V' or VI'). 0: the exchange may come at the first
    # such update, so a foot that stops sliding at the peak of the impact
    # (already past the share) goes VI -> VII; 1: VI' is seen for at least one
    # update first, as in the paper's cycle (VI' -> VII), and t1 comes one
    # period later (paper_contact.yaml; systems/gait_state.py).
    exchange_hold_updates: int = 0


@dataclass
class PushConfig:
    """One external push: a constant force on a humanoid body for a while (docs/disturbances.md).

    Applied by systems/push_forces.py through the plant's applied spatial
    force port. The force is sampled exactly: each plant step receives the
    force times the overlap of its interval with the push window, so the
    impulse is force_n x duration_s whatever the step.
    """

    # Body the force acts on, by name in the humanoid model ("waist" = the
    # pelvis; any link: "upper_body", "head", ...).
    body: str = "waist"
    # Force on the body in world axes [N] (x forward, y left, z up). The
    # model's base moves only in the sagittal plane (x, z, pitch): a y
    # component acts only through the waist roll joint.
    force_n: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Point of application, in the body frame, from the body origin [m].
    point_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # How long the force lasts [s] (> 0). Impulse = force_n x duration_s.
    duration_s: float = 0.1
    # When the push starts if step is 0: simulation time [s].
    start_time_s: float = 0.0
    # 0: start at start_time_s. n >= 1: start during the n-th step after
    # the start, the step that begins at the n-th leg exchange (the gait
    # report's exchange_count reaching n, at its t1), at phase of it.
    step: int = 0
    # Phase of that step at which the push starts, in [0, 1): the start is
    # t1_n + phase x (t1_n - t1_{n-1}), the previous step's duration (the
    # current one is not known yet; t1_0 = 0, the run's start).
    phase: float = 0.0


@dataclass
class PayloadConfig:
    """A mass carried rigidly on the trunk (a backpack): off with mass_kg 0."""

    # Mass [kg]; 0 = no payload (nothing is added to the plant).
    mass_kg: float = 0.0
    # Height of the payload's centre above the pelvis (waist body origin,
    # the hip axis) along the upright trunk [m]; it is welded to the trunk
    # segment spanning that height (lower 0-0.1, middle 0.1-0.2, upper body
    # 0.2-0.61 m for the committed model).
    height_m: float = 0.3
    # Forward offset of the payload's centre from the trunk axis [m]
    # (negative: behind, a backpack).
    forward_m: float = 0.0
    # Radius of the solid sphere that gives the payload its rotational
    # inertia (2/5 m r^2) and its visual [m].
    radius_m: float = 0.1


@dataclass
class LoggingConfig:
    """What is recorded."""

    # Publish period of the state / gait / actuation / head-error loggers [s].
    log_period_s: float = 3.0e-3
    # Meshcat publish period for the recorded animation [s].
    meshcat_period_s: float = 1.0 / 30.0


@dataclass
class Scenario:
    """A complete walking run: plant, target, sensor, controller, gait and fall settings.

    The field defaults are neutral values (every added controller term off);
    the default *scenario* is diagrams/scenarios/default.yaml.
    """

    # Short name, written to summary.json.
    name: str = "default"
    # One-line description of what this scenario is for.
    description: str = ""
    # The MultibodyPlant's settings, Drake's own config struct, given to
    # AddMultibodyPlant as is. Set here: time_step 1 ms (discrete plant) and
    # discrete_contact_approximation "sap"; the other fields keep Drake's
    # defaults. discrete_contact_approximation: "sap", "lagged" (friction
    # bounded by the normal force at the start of each step, so a touchdown
    # impact carries almost no friction, as the paper's normal-only inelastic
    # impact; lagged_contact.yaml), "similar", or "tamsi" (deprecated in Drake).
    plant: MultibodyPlantConfig = field(default_factory=lambda: MultibodyPlantConfig(
        time_step=1.0e-3, discrete_contact_approximation="sap"))
    # Coulomb friction coefficient between the soles and the ground (paper: 0.7).
    ground_friction: float = 0.7
    # Slope of the ground [rad]: > 0 the walk (+x) goes uphill, < 0 downhill.
    # The ground plane is turned about the world y axis, gravity stays
    # vertical, the robot starts with its feet flat on the slope and its
    # trunk upright (docs/disturbances.md). In (-0.5, 0.5).
    ground_slope_rad: float = 0.0
    # A payload welded to the trunk (off: mass_kg 0).
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    # External pushes on humanoid bodies (none by default).
    pushes: list[PushConfig] = field(default_factory=list)
    # Path to a humanoid parameters.yaml; empty = the model's own table.
    humanoid_params_file: str = ""
    # Fixed target object (eq. 30, Sigma_R).
    target: TargetConfig = field(default_factory=TargetConfig)
    # Head pose sensor options (all off = the paper's exact measurement).
    pose_sensor: PoseSensorConfig = field(default_factory=PoseSensorConfig)
    # Pose estimator between the sensor and the controller (off = the paper).
    pose_estimator: PoseEstimatorConfig = field(default_factory=PoseEstimatorConfig)
    # Visual Lifting Stabilization controller: the law's parameters (eq.
    # 30-33), the mode, and each added part's config under its name.
    controller: VlsControllerConfig = field(default_factory=VlsControllerConfig)
    # Drake's implicit joint-PD gains by joint or group (systems/joint_pd.py),
    # set on the plant before Finalize; the controller drives their targets.
    # Empty by default (no joint PD); ignored with controller.mode "paper".
    joint_pd: JointPdDriverConfig = field(default_factory=JointPdDriverConfig)
    # Initial posture.
    initial: InitialConditionConfig = field(default_factory=InitialConditionConfig)
    # Gait-state classifier parameters.
    gait: GaitConfig = field(default_factory=GaitConfig)
    # Fall detection.
    fall: FallConfig = field(default_factory=FallConfig)
    # Logging.
    logging: LoggingConfig = field(default_factory=LoggingConfig)
    # DRM along the walk (systems/drm_monitor.py): off by default.
    drm_monitor: DrmMonitorConfig = field(default_factory=DrmMonitorConfig)

    # Drake's MultibodyPlantConfig compares by identity and does not pickle:
    # a scenario compares by value and pickles (worker processes) through the
    # plant config's YAML form.
    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return scenario_as_dict(self) == scenario_as_dict(other)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["plant"] = yaml_dump_typed(self.plant)
        return state

    def __setstate__(self, state):
        state = dict(state)
        state["plant"] = yaml_load_typed(schema=MultibodyPlantConfig, data=state["plant"])
        self.__dict__.update(state)


def _require(condition: bool, key: str, message: str) -> None:
    if not condition:
        raise ScenarioError(f"scenario key '{key}': {message}")


def _validate_disturbances(s: Scenario) -> None:
    """Slope, payload and pushes (the body names are checked when the plant is built)."""
    _require(math.isfinite(s.ground_slope_rad) and abs(s.ground_slope_rad) < 0.5,
             "ground_slope_rad", "must be in (-0.5, 0.5) rad")
    w = s.payload
    _require(math.isfinite(w.mass_kg) and w.mass_kg >= 0, "payload.mass_kg", "must be >= 0")
    _require(math.isfinite(w.height_m) and w.height_m >= 0, "payload.height_m", "must be >= 0")
    _require(math.isfinite(w.forward_m), "payload.forward_m", "must be finite")
    _require(math.isfinite(w.radius_m) and w.radius_m > 0, "payload.radius_m", "must be > 0")
    for i, push in enumerate(s.pushes):
        key = f"pushes[{i}]"
        _require(bool(push.body), f"{key}.body", "must name a body")
        _require(len(push.force_n) == 3 and all(math.isfinite(f) for f in push.force_n),
                 f"{key}.force_n", "needs 3 finite numbers [N]")
        _require(len(push.point_m) == 3 and all(math.isfinite(p) for p in push.point_m),
                 f"{key}.point_m", "needs 3 finite numbers [m]")
        _require(math.isfinite(push.duration_s) and push.duration_s > 0,
                 f"{key}.duration_s", "must be > 0")
        _require(math.isfinite(push.start_time_s) and push.start_time_s >= 0,
                 f"{key}.start_time_s", "must be >= 0")
        _require(push.step >= 0, f"{key}.step", "must be >= 0 (0: at start_time_s)")
        _require(0 <= push.phase < 1, f"{key}.phase", "must be in [0, 1)")
        if push.step == 0:
            _require(push.phase == 0, f"{key}.phase", "needs step >= 1 (phase of that step)")
        else:
            _require(push.start_time_s == 0, f"{key}.start_time_s",
                     "must be 0 with step >= 1 (the push starts at a phase of that step)")


def _validate_controller(s: Scenario) -> None:
    """The law's parameters and each part's config (keys ``controller.<part>.<field>``)."""
    c = s.controller
    _require(c.mode in CONTROLLER_MODES, "controller.mode",
             f"unknown value '{c.mode}', expected one of {CONTROLLER_MODES}")
    _require(c.control_period_s > 0, "controller.control_period_s", "must be > 0")
    _require(len(c.kp) == 3, "controller.kp", "needs 3 numbers [pitch, x, z]")
    for i, k in enumerate(c.kp):
        _require(k >= 0 and math.isfinite(k), f"controller.kp[{i}]", "must be >= 0")
    _require(c.feedforward_period_s > 0, "controller.feedforward_period_s", "must be > 0")
    _require(c.desired_head_rule in DESIRED_HEAD_RULES, "controller.desired_head_rule",
             f"unknown value '{c.desired_head_rule}', expected one of {DESIRED_HEAD_RULES}")
    _require(c.assumed_ground in ASSUMED_GROUNDS, "controller.assumed_ground",
             f"unknown value '{c.assumed_ground}', expected one of {ASSUMED_GROUNDS}")
    _require(c.hip_feedforward_positive in HIP_FEEDFORWARD_DIRECTIONS,
             "controller.hip_feedforward_positive",
             f"unknown value '{c.hip_feedforward_positive}', expected one of {HIP_FEEDFORWARD_DIRECTIONS}")
    _require(c.desired_head_height_m > 0, "controller.desired_head_height_m", "must be > 0")
    _require(len(c.camera_offset_m) == 3, "controller.camera_offset_m", "needs 3 numbers")
    gravity = c.gravity_compensation
    _require(0 <= gravity.fraction <= 1, "controller.gravity_compensation.fraction",
             "must be in [0, 1]")
    sole = c.sole_clip
    _require(0 < sole.fraction <= 1, "controller.sole_clip.fraction", "must be in (0, 1]")
    _require(sole.heel_fraction <= 1, "controller.sole_clip.heel_fraction",
             "must be <= 1 (negative: controller.sole_clip.fraction)")
    _require(sole.load in SOLE_TORQUE_LOADS, "controller.sole_clip.load",
             f"unknown value '{sole.load}', expected one of {SOLE_TORQUE_LOADS}")
    push = c.push_off
    _require(push.torque_nm >= 0, "controller.push_off.torque_nm", "must be >= 0")
    _require(push.phase >= 0, "controller.push_off.phase", "must be >= 0")
    ankle = c.swing_ankle_level
    _require(ankle.kp >= 0, "controller.swing_ankle_level.kp", "must be >= 0")
    _require(ankle.max_nm >= 0, "controller.swing_ankle_level.max_nm", "must be >= 0")
    spring = c.support_knee_spring
    _require(spring.stiffness_nm_per_rad >= 0,
             "controller.support_knee_spring.stiffness_nm_per_rad", "must be >= 0")
    _require(spring.damping_nms_per_rad >= 0,
             "controller.support_knee_spring.damping_nms_per_rad", "must be >= 0")
    damper = c.head_speed_damping
    _require(damper.damping_ns_per_m >= 0,
             "controller.head_speed_damping.damping_ns_per_m", "must be >= 0")
    _require(damper.speed_filter_time_constant_s >= 0,
             "controller.head_speed_damping.speed_filter_time_constant_s", "must be >= 0")
    knee = c.knee_pd
    _require(0 < knee.unload_fraction <= 1, "controller.knee_pd.unload_fraction",
             "must be in (0, 1]")
    _require(knee.extend_reference in SWING_KNEE_EXTEND_REFERENCES,
             "controller.knee_pd.extend_reference",
             f"unknown value '{knee.extend_reference}', expected one of "
             f"{SWING_KNEE_EXTEND_REFERENCES}")
    planner = c.swing_leg_planner
    if c.uses("swing_leg_planner"):
        _require(c.trunk_upright.enabled and knee.enabled, "controller.swing_leg_planner.enabled",
                 "needs controller.trunk_upright.enabled and controller.knee_pd.enabled (their "
                 "hip and knee PDs)")
    _require(planner.duration_s > 0, "controller.swing_leg_planner.duration_s", "must be > 0")
    _require(planner.clearance_m >= 0, "controller.swing_leg_planner.clearance_m",
             "must be >= 0")
    _require(planner.vertical_profile in SWING_FOOT_VERTICAL_PROFILES,
             "controller.swing_leg_planner.vertical_profile",
             f"unknown value '{planner.vertical_profile}', expected one of "
             f"{SWING_FOOT_VERTICAL_PROFILES}")
    _require(planner.lift_delay_s >= 0, "controller.swing_leg_planner.lift_delay_s",
             "must be >= 0")


def _validate_joint_pd(s: Scenario) -> None:
    """The driver's keys name actuated joints or groups, its gains are >= 0 (Drake's
    set_controller_gains needs p, d >= 0), and the enabled joint-PD parts have their gains."""
    actuated = set(paper_joint_names("right").values())
    for name, gains in s.joint_pd.gains.items():
        key = f"joint_pd.gains.{name}"
        _require(name in actuated or name in JOINT_PD_GROUPS, key,
                 f"unknown joint or group '{name}', expected a group "
                 f"({', '.join(JOINT_PD_GROUPS)}) or one of {sorted(actuated)}")
        _require(gains.kp >= 0, f"{key}.kp", "must be >= 0")
        _require(gains.kd >= 0, f"{key}.kd", "must be >= 0")
    try:
        joints = s.joint_pd.joint_gains()
    except ValueError as e:  # "joint_pd.gains.<key>: <what is wrong>"
        key, _, message = str(e).partition(": ")
        raise ScenarioError(f"scenario key '{key}': {message}") from None
    c = s.controller
    for part, group in (("trunk_upright", "hips"), ("knee_pd", "knees")):
        missing = [name for name in JOINT_PD_GROUPS[group] if name not in joints]
        if c.uses(part) and missing:
            raise ScenarioError(
                f"scenario key 'controller.{part}.enabled': needs joint-PD gains on "
                f"{' and '.join(missing)} (joint_pd.gains.{group})")


def _check_finite(value, key: str) -> None:
    """Every float of the scenario is a finite number (YAML reads .inf and .nan)."""
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            _check_finite(getattr(value, f.name), f"{key}.{f.name}" if key else f.name)
    elif hasattr(type(value), "__fields__"):  # Drake's config structs (MultibodyPlantConfig)
        for f in type(value).__fields__:
            _check_finite(getattr(value, f.name), f"{key}.{f.name}" if key else f.name)
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _check_finite(item, f"{key}[{i}]")
    elif isinstance(value, dict):
        for name, item in value.items():
            _check_finite(item, f"{key}.{name}")
    elif isinstance(value, float):
        _require(math.isfinite(value), key, f"must be a finite number, got {value}")


def validate_scenario(scenario: Scenario) -> Scenario:
    """Checks the values the typed loader cannot; raises ScenarioError naming the key.

    Every value Drake would reject later (a negative joint-PD gain, an
    unknown joint name, an infinite number) and every value outside a sane
    bound (a plant step longer than the control period) is refused here.
    """
    s = scenario
    _check_finite(s, "")
    plant = s.plant
    _require(plant.time_step > 0 and math.isfinite(plant.time_step), "plant.time_step",
             "must be > 0 (this project's plant is discrete)")
    _require(plant.discrete_contact_approximation in DISCRETE_CONTACT_APPROXIMATIONS,
             "plant.discrete_contact_approximation",
             f"unknown value '{plant.discrete_contact_approximation}', expected one of "
             f"{DISCRETE_CONTACT_APPROXIMATIONS}")
    _require(plant.contact_model in CONTACT_MODELS, "plant.contact_model",
             f"unknown value '{plant.contact_model}', expected one of {CONTACT_MODELS}")
    _require(plant.contact_surface_representation in CONTACT_SURFACE_REPRESENTATIONS,
             "plant.contact_surface_representation",
             f"unknown value '{plant.contact_surface_representation}', expected one of "
             f"{CONTACT_SURFACE_REPRESENTATIONS}")
    _require(plant.penetration_allowance > 0, "plant.penetration_allowance", "must be > 0")
    _require(plant.stiction_tolerance > 0, "plant.stiction_tolerance", "must be > 0")
    _require(plant.sap_near_rigid_threshold >= 0, "plant.sap_near_rigid_threshold",
             "must be >= 0")
    _require(plant.time_step >= MIN_PLANT_TIME_STEP_S, "plant.time_step",
             f"must be >= {MIN_PLANT_TIME_STEP_S:g} s (a smaller step takes hours per simulated "
             f"second), got {plant.time_step:g}")
    _require(plant.time_step <= s.controller.control_period_s, "plant.time_step",
             f"must be <= controller.control_period_s = {s.controller.control_period_s:g} s "
             f"(the plant steps at least once per control update), got {plant.time_step:g}")
    _require(0 < s.ground_friction <= 1.0, "ground_friction", "must be in (0, 1]")
    _validate_disturbances(s)
    _require(len(s.target.position_m) == 3, "target.position_m", "needs 3 numbers")
    _require(len(s.target.rpy_rad) == 3, "target.rpy_rad", "needs 3 numbers")
    _require(s.target.size_m > 0, "target.size_m", "must be > 0")
    p = s.pose_sensor
    _require(p.sample_period_s >= 0, "pose_sensor.sample_period_s", "must be >= 0")
    _require(p.latency_s >= 0, "pose_sensor.latency_s", "must be >= 0")
    if p.latency_s > 0:
        _require(p.sample_period_s > 0, "pose_sensor.latency_s",
                 "needs pose_sensor.sample_period_s > 0")
        ratio = p.latency_s / p.sample_period_s
        _require(abs(ratio - round(ratio)) < 1e-6, "pose_sensor.latency_s",
                 "must be a whole number of sample periods")
    _require(p.position_noise_std_m >= 0, "pose_sensor.position_noise_std_m", "must be >= 0")
    _require(p.angle_noise_std_rad >= 0, "pose_sensor.angle_noise_std_rad", "must be >= 0")
    _require(0 <= p.drop_probability < 1, "pose_sensor.drop_probability", "must be in [0, 1)")
    noisy = p.position_noise_std_m > 0 or p.angle_noise_std_rad > 0 or p.drop_probability > 0
    if noisy:
        _require(p.sample_period_s > 0, "pose_sensor.sample_period_s",
                 "must be > 0 when noise or drops are on")
    _require(s.initial.velocity_rule in INITIAL_VELOCITY_RULES, "initial.velocity_rule",
             f"unknown value '{s.initial.velocity_rule}', expected one of {INITIAL_VELOCITY_RULES}")
    _validate_controller(s)
    _validate_joint_pd(s)
    g = s.gait
    _require(g.initial_support_side in ("left", "right"), "gait.initial_support_side",
             "must be 'left' or 'right'")
    _require(g.period_s > 0, "gait.period_s", "must be > 0")
    _require(g.slip_speed_epsilon_mps > 0, "gait.slip_speed_epsilon_mps", "must be > 0")
    _require(g.min_normal_force_n > 0, "gait.min_normal_force_n", "must be > 0")
    _require(0 < g.exchange_load_share <= 1, "gait.exchange_load_share", "must be in (0, 1]")
    _require(g.exchange_hold_updates >= 0, "gait.exchange_hold_updates", "must be >= 0")
    _require(s.fall.check_period_s > 0, "fall.check_period_s", "must be > 0")
    _require(s.logging.log_period_s > 0, "logging.log_period_s", "must be > 0")
    _require(s.logging.meshcat_period_s >= MIN_MESHCAT_PERIOD_S, "logging.meshcat_period_s",
             f"must be >= {MIN_MESHCAT_PERIOD_S:g} s, got {s.logging.meshcat_period_s:g}")
    _require(p.seed >= 0, "pose_sensor.seed", f"must be >= 0, got {p.seed}")
    if s.humanoid_params_file:
        try:
            load_humanoid_params(s.humanoid_params_file)
        except (OSError, ValueError) as e:
            raise ScenarioError(f"scenario key 'humanoid_params_file': {_first_line(e)}") from None
    _require(s.drm_monitor.period_s > 0, "drm_monitor.period_s", "must be > 0")
    try:
        monitor_params_from_config(s.drm_monitor, task_point_m=s.controller.camera_offset_m)
    except ValueError as e:
        raise ScenarioError(f"scenario key 'drm_monitor': {e}") from None
    return scenario


def scenario_path(name_or_file: str) -> Path:
    """Resolves a scenario name (``default``) or a YAML path to an existing file."""
    candidate = Path(name_or_file)
    if candidate.is_dir():
        raise ScenarioError(f"scenario '{name_or_file}' is a folder, not a YAML file")
    if candidate.suffix in (".yaml", ".yml") or candidate.exists() or "/" in name_or_file:
        if not candidate.is_file():
            raise ScenarioError(f"scenario file '{name_or_file}' not found")
        return candidate
    named = SCENARIO_DIR / f"{name_or_file}.yaml"
    if not named.is_file():
        known = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
        raise ScenarioError(f"unknown scenario '{name_or_file}' (known: {', '.join(known)})")
    return named


def _first_line(error: Exception) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def _type_name(schema) -> str:
    return getattr(schema, "__name__", str(schema))


def _schema_fields(schema) -> dict | None:
    """Field name -> type of a dataclass or a Drake config struct (``__fields__``), else None."""
    if dataclasses.is_dataclass(schema):
        return typing.get_type_hints(schema)
    if isinstance(schema, type) and hasattr(schema, "__fields__"):
        return {f.name: f.type for f in schema.__fields__}
    return None


def _check_raw(raw, schema, key: str) -> None:
    """Walks untyped YAML against the dataclass schema, naming the first bad key.

    yaml_load_typed rejects the same files, but some of its messages (a string
    where a float is expected) do not say which key; this pass does.
    """
    fields = _schema_fields(schema)
    if fields is not None:
        if not isinstance(raw, dict):
            raise ScenarioError(f"scenario key '{key or '<root>'}': expected a mapping")
        for name, value in raw.items():
            child = f"{key}.{name}" if key else str(name)
            moved = moved_key_message(child)
            if moved is not None and not (name in fields and isinstance(value, dict)):
                raise ScenarioError(f"scenario key '{child}': {moved}")
            if name not in fields:
                raise ScenarioError(f"scenario key '{child}': unknown key")
            _check_raw(value, fields[name], child)
        return
    origin = typing.get_origin(schema)
    if origin is dict:
        key_type, item = typing.get_args(schema)
        if not isinstance(raw, dict):
            raise ScenarioError(f"scenario key '{key}': expected a mapping of {_type_name(item)}")
        for name, value in raw.items():
            _check_raw(value, item, f"{key}.{name}")
        return
    if origin is list:
        (item,) = typing.get_args(schema)
        if not isinstance(raw, list):
            raise ScenarioError(f"scenario key '{key}': expected a list of {_type_name(item)}")
        for i, value in enumerate(raw):
            _check_raw(value, item, f"{key}[{i}]")
        return
    ok = {
        float: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
        int: lambda v: isinstance(v, int) and not isinstance(v, bool),
        bool: lambda v: isinstance(v, bool),
        str: lambda v: isinstance(v, str),
    }[schema](raw)
    if not ok:
        raise ScenarioError(
            f"scenario key '{key}': expected {_type_name(schema)}, got {raw!r}")


def _read_yaml(*, data: str | None = None, filename: str | None = None) -> dict:
    try:
        raw = yaml_load(data=data) if data is not None else yaml_load(filename=filename)
    except Exception as e:
        raise ScenarioError(f"not valid YAML: {_first_line(e)}") from e
    if raw is None:
        if filename is not None:
            raise ScenarioError("the file is empty (a scenario file gives at least 'name:' or "
                                "'base:'; the field defaults are neutral values, not the default "
                                "scenario)")
        return {}
    if not isinstance(raw, dict):
        raise ScenarioError("scenario key '<root>': expected a mapping")
    return raw


def _base_path(base, relative_to: Path | None) -> Path:
    """The file a ``base:`` value names: a shipped scenario's name, or a YAML path
    (relative to the layered file's folder)."""
    if not isinstance(base, str) or not base:
        raise ScenarioError(f"scenario key '{BASE_KEY}': expected a scenario name, got {base!r}")
    candidate = Path(base)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_absolute() and relative_to is not None:
            candidate = relative_to / candidate
        if not candidate.is_file():
            raise ScenarioError(f"scenario key '{BASE_KEY}': scenario file '{base}' not found")
        return candidate
    named = SCENARIO_DIR / f"{base}.yaml"
    if not named.is_file():
        known = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
        raise ScenarioError(f"scenario key '{BASE_KEY}': unknown scenario '{base}' "
                            f"(known: {', '.join(known)})")
    return named


def _load_layered(raw: dict, *, path: Path | None, chain: tuple) -> Scenario:
    """Merges raw (one file's YAML, untyped) into its base chain; not validated yet."""
    raw = dict(raw)
    base = raw.pop(BASE_KEY, None)
    defaults = Scenario()
    if base is not None:
        base_file = _base_path(base, path.parent if path is not None else None)
        resolved = base_file.resolve()
        if resolved in chain:
            cycle = " -> ".join(p.stem for p in chain + (resolved,))
            raise ScenarioError(f"scenario key '{BASE_KEY}': the bases form a cycle: {cycle}")
        try:
            defaults = _load_layered(_read_yaml(filename=str(base_file)), path=base_file,
                                     chain=chain + (resolved,))
        except ScenarioError as e:
            raise ScenarioError(f"base {base_file.name}: {e}") from e
        if "name" not in raw and path is not None:
            raw["name"] = path.stem
    _check_raw(raw, Scenario, "")
    try:
        # Merge into the base: yaml_load_typed's defaults= (hardware_sim's
        # layering). The file's own YAML, less the base key, is what merges.
        return yaml_load_typed(schema=Scenario, data=yaml_dump(raw), defaults=defaults)
    except Exception as e:  # the loader raises RuntimeError/TypeError/ValueError
        raise ScenarioError(_first_line(e)) from e


def walk_log_bytes(scenario: Scenario, duration_s: float) -> int:
    """Estimated memory of one walk's logged series [bytes] (see WALK_LOG_MEMORY_LIMIT_BYTES).

    Per logged sample: the plant state (40), gait vector (5), actuation and
    net actuation (2 x 17), head error (3), torque terms (4), desired head
    (3) and joint-PD desired state (34) doubles, plus the DRM vector (25)
    at its own period; the logs are held about three times (the loggers'
    storage, the aligned copies, the figures' and the file's buffers).
    """
    doubles_per_sample = 40 + 5 + 2 * 17 + 3 + 4 + 3 + 34
    samples = duration_s / scenario.logging.log_period_s
    total = samples * doubles_per_sample
    if scenario.drm_monitor.enabled:
        total += duration_s / scenario.drm_monitor.period_s * 25
    return int(3 * 8 * total)


def check_walk_duration(scenario: Scenario, duration_s: float, *, option: str = "duration_s") -> None:
    """A walk's duration is a positive, finite time whose logs fit in memory; else ScenarioError."""
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ScenarioError(f"{option} must be a positive number of seconds, got {duration_s:g}")
    needed = walk_log_bytes(scenario, duration_s)
    if needed > WALK_LOG_MEMORY_LIMIT_BYTES:
        per_second = walk_log_bytes(scenario, 1.0)
        longest = WALK_LOG_MEMORY_LIMIT_BYTES / per_second
        raise ScenarioError(
            f"{option} {duration_s:g} s would log about {needed / 2**30:.1f} GiB at "
            f"logging.log_period_s = {scenario.logging.log_period_s:g} s (limit "
            f"{WALK_LOG_MEMORY_LIMIT_BYTES / 2**30:g} GiB): at most {longest:.0f} s")


def load_scenario(name_or_file: str = "default") -> Scenario:
    """Loads and validates a scenario; raises ScenarioError (one line, naming the key).

    A ``base:`` key layers the file on another scenario (see the module docstring).
    """
    path = scenario_path(name_or_file)
    try:
        raw = _read_yaml(filename=str(path))
        return validate_scenario(_load_layered(raw, path=path, chain=(path.resolve(),)))
    except ScenarioError as e:
        raise ScenarioError(f"{path.name}: {e}") from e


def load_scenario_from_string(data: str) -> Scenario:
    """Like load_scenario, from a YAML string (tests, notebooks); a ``base:`` names a
    shipped scenario or a YAML path relative to the working folder."""
    return validate_scenario(_load_layered(_read_yaml(data=data), path=None, chain=()))


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML text (yaml_dump_typed), loadable by load_scenario_from_string."""
    return yaml_dump_typed(scenario)


def scenario_as_dict(scenario: Scenario) -> dict:
    """Plain-dict copy, for summary.json (the plant config as a dict of its fields)."""
    plant = scenario.plant
    result = dataclasses.asdict(dataclasses.replace(scenario, plant=None))
    result["plant"] = {f.name: getattr(plant, f.name) for f in type(plant).__fields__}
    return result
