"""The paper's Visual Lifting Stabilization law (section 4, eq. 30-33), and only it.

    H_T_Hd = H_T_R (Hd_T_R)^-1                                      (30)
    tau_h  = J_h(q)^T Kp dpsi                                       (31)
    tau_t5 = A5 cos(2 pi (t - t1) / T)          on the swing hip     (32)
    tau_w11 = +/- A11 sin(2 pi (t - t1) / T)    on waist_roll        (33)
    tau = tau_h + tau_t5 + tau_w11;  the support toe carries tau_1 = 0.

``law_torques`` below is the law as the code runs it, every 3 ms (zero-order
hold); ``VlsLaw`` is the LeafSystem around it (``controller.mode: paper`` is
that system and nothing else). The additions of ``mode: augmented`` are
separate named parts (systems/controller_parts.py) summed after the law by
systems/vls_controller.py; docs/controller.md describes the whole.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform, RotationMatrix

from systems.leaf_system import ProjectLeafSystem
from systems.pose_sensor import rotation_vector
from systems.support_rooted import SupportRootedDynamics
from systems.transforms import rotate, transform


def law_torques(tick: "Tick", law: "LawConstants"):
    """Eq. 30-33 at one tick: (u, dpsi, |tau_h|, tau_t5, tau_w11, x_d).

    u: joint torques in actuation order [N m] (a new array); dpsi: the
    (pitch, x, z) head pose error of eq. 30 in world axes [rad, m, m];
    x_d: the world x of the desired head frame Sigma_Hd [m].
    """
    # Eq. 30: H_T_Hd = H_T_R (Hd_T_R)^-1, with Hd given relative to R.
    x_d = desired_head_x(law.config, tick.t, tick.head_x_reference, tick.t1)
    X_WH_measured = transform(law.X_WR, tick.X_HR.inverse())
    X_WHd = RigidTransform(law.R_WHd, np.array(
        [x_d, X_WH_measured.translation()[1], law.desired_head_z(x_d)]))
    X_HdR = transform(X_WHd.inverse(), law.X_WR)
    dpsi = sagittal_pose_error(tick.X_HR, X_HdR, law.X_WR.rotation())
    # Eq. 31: tau_h = J_h^T Kp dpsi on the support-rooted chain (tau_1 dropped).
    J_h = tick.chain.jacobian(law.head_frame, law.p_BC, rows=PAPER_PATTERN)
    u = tick.chain.actuation_from_chain(J_h.T @ (law.kp * dpsi))
    tau_h_norm = math.sqrt(u.dot(u))  # |u|, as np.linalg.norm computes it
    # Eq. 32-33: feed-forward timed from the last leg exchange t1.
    tau_t5, tau_w11 = feedforward_torques(
        tick.t, tick.t1, tick.support, hip_amplitude=law.config.hip_feedforward_amplitude_nm,
        waist_amplitude=law.config.waist_feedforward_amplitude_nm,
        period=law.config.feedforward_period_s)
    u[law.hip_rows[tick.swing]] += law.hip_sign * tau_t5
    u[law.waist_roll_row] += tau_w11
    return u, dpsi, tau_h_norm, tau_t5, tau_w11, x_d


PAPER_PATTERN = ("pitch", "x", "z")
DESIRED_HEAD_RULES = ("fixed", "advancing", "ahead_of_support_foot", "advancing_from_support_foot")
ASSUMED_GROUNDS = ("scenario", "flat")
HIP_FEEDFORWARD_DIRECTIONS = ("flexion", "extension")
# The rules that re-place Sigma_Hd ahead of the support foot at each exchange.
_FOOT_RULES = ("ahead_of_support_foot", "advancing_from_support_foot")


@dataclass
class VlsLawConfig:
    """The paper's parameters of eq. 30-33, and the choices the paper leaves open.

    Choices (each a parameter): dpsi holds the head's sagittal pose error
    (pitch, forward x, height z) of Sigma_Hd relative to Sigma_H, expressed
    in the target frame Sigma_R (world-aligned by default), so J_h^T Kp dpsi
    is the joint torque of a world-frame "lifting" wrench at the head point;
    the rotation from head to target axes comes from the measurement itself
    (R_RH = R_HR^T). J_h is the support-rooted Jacobian (systems.support_rooted)
    of the camera point, over q2..q18 with the support foot flat or q1..q18
    when it pivots on its toe (gait_report.toe_pivot); tau_1 = 0. Support
    side, t1 and toe pivot come from the gait-state system's gait_report.
    """

    # Zero-order-hold sample period of the law [s]; the paper: 3 ms.
    control_period_s: float = 3.0e-3
    # Kp = diag[pitch, forward x, height z] of eq. 31 [N·m/rad, N/m, N/m].
    # The paper's high gain is diag[20, 290, 1100].
    kp: list[float] = field(default_factory=lambda: [20.0, 290.0, 1100.0])
    # Amplitude A5 of tau_t5 = A5 cos(2 pi (t - t1)/T) (eq. 32) [N·m].
    hip_feedforward_amplitude_nm: float = 20.0
    # Amplitude A11 of tau_w11 = +/- A11 sin(2 pi (t - t1)/T) (eq. 33; + with
    # the right leg as support, - with the left) [N·m].
    waist_feedforward_amplitude_nm: float = 50.0
    # Period T of both feed-forward torques [s]; the paper: 1.85 s.
    feedforward_period_s: float = 1.85
    # Which way a positive tau_t5 turns the swing hip (the paper does not give
    # joint 5's sign): "flexion" swings the thigh forward at t = t1 (this
    # model's negative hip angle), "extension" backward.
    hip_feedforward_positive: str = "flexion"
    # Rule that moves Sigma_Hd (the paper leaves it open): "fixed" (where it
    # starts), "advancing" (forward at desired_head_speed_mps from t = 0),
    # "ahead_of_support_foot" (desired_head_lead_m ahead of the support foot
    # origin, re-placed at each exchange), "advancing_from_support_foot"
    # (placed so at each exchange, then advancing at desired_head_speed_mps).
    desired_head_rule: str = "advancing"
    # Height of the desired head frame origin (the neck) above the ground
    # the controller assumes under it (assumed_ground) [m]; on the flat
    # ground, its world height.
    desired_head_height_m: float = 1.40
    # The ground the controller assumes (the paper's is flat; the scenario's
    # ground_slope_rad may turn it): "scenario" (the controller knows the
    # scenario's slope, as a walker with a terrain map would: Sigma_Hd stays
    # desired_head_height_m above the sloped ground under it, and the
    # swing-leg planner lands the foot on the sloped ground), or "flat"
    # (heights are world heights whatever the ground: the head target at a
    # fixed world height, the landing at z = 0). The same on flat ground.
    assumed_ground: str = "scenario"
    # Desired head pitch in the world [rad] (0 = upright head).
    desired_head_pitch_rad: float = 0.0
    # Forward offset of Hd [m]: from the initial neck position ("fixed",
    # "advancing") or from the support foot origin (the foot rules).
    desired_head_lead_m: float = 0.0
    # Walking speed of the advancing rules [m/s] (2.15 km/h = 0.597 m/s, the
    # paper's measured mean speed).
    desired_head_speed_mps: float = 0.597
    # Offset of the camera frame Sigma_H from the head body origin (the neck,
    # paper link 18 origin), head-body axes [m]; J_h is the Jacobian of it.
    camera_offset_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def validate(self) -> None:
        """Raises ValueError naming the field of a value the law cannot use."""
        if self.hip_feedforward_positive not in HIP_FEEDFORWARD_DIRECTIONS:
            raise ValueError(f"controller.hip_feedforward_positive "
                             f"'{self.hip_feedforward_positive}' not in {HIP_FEEDFORWARD_DIRECTIONS}")
        if self.desired_head_rule not in DESIRED_HEAD_RULES:
            raise ValueError(f"controller.desired_head_rule '{self.desired_head_rule}' "
                             f"not in {DESIRED_HEAD_RULES}")
        if self.assumed_ground not in ASSUMED_GROUNDS:
            raise ValueError(f"controller.assumed_ground '{self.assumed_ground}' "
                             f"not in {ASSUMED_GROUNDS}")


def sagittal_pose_error(X_HR: RigidTransform, X_HdR: RigidTransform,
                        R_WR: RotationMatrix) -> np.ndarray:
    """dpsi = (pitch, x, z) of H_T_Hd = H_T_R (Hd_T_R)^-1 (eq. 30), in world axes.

    Position: p_HHd (Hd origin seen from H) rotated into the target frame with
    the measured R_RH = R_HR^T, then into the world with the known R_WR.
    Pitch: the y component of the rotation vector of R_HHd, rotated the same way.
    """
    X_HHd = transform(X_HR, X_HdR.inverse())
    R_WH = rotate(R_WR, X_HR.rotation().inverse())
    p_W = rotate(R_WH, X_HHd.translation())
    w_W = rotate(R_WH, rotation_vector(X_HHd.rotation()))
    return np.array([w_W[1], p_W[0], p_W[2]])


def feedforward_torques(t: float, t1: float, support_side: str, *, hip_amplitude: float,
                        waist_amplitude: float, period: float) -> tuple[float, float]:
    """(tau_t5 on the swing hip, tau_w11 on waist_roll) of eq. 32-33 [N·m]."""
    phase = 2.0 * np.pi * (t - t1) / period
    sign = 1.0 if support_side == "right" else -1.0
    return hip_amplitude * np.cos(phase), sign * waist_amplitude * np.sin(phase)


def desired_head_x(config: VlsLawConfig, t: float, x_reference: float, t1: float) -> float:
    """World x of Sigma_Hd at time t [m], from the rule's reference x [m] and t1 [s]."""
    if config.desired_head_rule == "advancing":
        return x_reference + config.desired_head_speed_mps * t
    if config.desired_head_rule == "advancing_from_support_foot":
        return x_reference + config.desired_head_speed_mps * (t - t1)
    return x_reference


def clip_scalar(value: float, low: float, high: float) -> float:
    """np.clip(value, low, high) of one number, without numpy's call overhead.

    Same result as np.clip, which is minimum(maximum(value, low), high),
    also for NaN (kept) and for low > high (gives high).
    """
    return min(max(value, low), high)


class LawConstants:
    """What the law needs that does not change after construction (from the plant and config)."""

    def __init__(self, plant, humanoid, config: VlsLawConfig, X_WR: RigidTransform,
                 ground_slope_rad: float = 0.0):
        config.validate()
        self.config = config
        # tan of the slope of the ground the controller assumes (through the
        # world origin, rising along +x): 0 on the flat or with "flat".
        self.ground_tan = (math.tan(ground_slope_rad) if config.assumed_ground == "scenario"
                           else 0.0)
        self.kp = np.asarray(config.kp, dtype=float)
        self.X_WR = RigidTransform(X_WR)
        self.R_WHd = RotationMatrix.MakeYRotation(config.desired_head_pitch_rad)
        self.p_BC = np.asarray(config.camera_offset_m, dtype=float)
        self.hip_sign = -1.0 if config.hip_feedforward_positive == "flexion" else 1.0
        instance = humanoid.model_instance
        self.head_body = plant.GetBodyByName("head", instance)
        self.head_frame = self.head_body.body_frame()
        self.foot_bodies = {side: plant.GetBodyByName(f"{side}_foot", instance)
                            for side in ("left", "right")}
        rows = {plant.get_joint_actuator(i).joint().name(): int(plant.get_joint_actuator(i).input_start())
                for i in plant.GetJointActuatorIndices(instance)}
        for name in ("left_hip", "right_hip", "waist_roll"):
            if name not in rows:
                raise ValueError(f"humanoid has no actuated joint '{name}'")
        self.hip_rows = {side: rows[f"{side}_hip"] for side in ("left", "right")}
        self.waist_roll_row = rows["waist_roll"]


    def desired_head_z(self, x_d: float) -> float:
        """World height of Sigma_Hd at world x x_d [m]: desired_head_height_m above the assumed ground."""
        if self.ground_tan == 0.0:
            return self.config.desired_head_height_m
        return self.config.desired_head_height_m + self.ground_tan * x_d


class Tick:
    """What one update of the controller knows: time, inputs, and the kinematics of this state.

    plant_context: the controller's own plant context (a cache entry of its
    Context, filled from the ``state`` input once per new state), in which
    every body pose, velocity and the support-rooted chain of this tick are
    evaluated, so the kinematics are computed once per tick. A body's pose,
    velocity and pitch are read from the plant once per tick and then kept
    in the tick (several parts read the waist's), which lives for one update.
    """

    __slots__ = ("t", "x", "plant_context", "report", "X_HR", "support", "swing", "t1",
                 "toe_pivot", "head_x_reference", "swing_start_x", "_plant", "_dynamics",
                 "_chain", "_poses", "_velocities", "_pitches")

    def __init__(self, *, t, x, plant, plant_context, report, X_HR, dynamics,
                 head_x_reference, swing_start_x=0.0):
        self.t = t
        self.x = x
        self._plant = plant
        self.plant_context = plant_context
        self.report = report
        self.X_HR = X_HR
        self.support = report.support_side
        self.swing = "right" if self.support == "left" else "left"
        self.t1 = float(report.t1)
        self.toe_pivot = bool(report.toe_pivot)
        self.head_x_reference = head_x_reference
        self.swing_start_x = swing_start_x
        self._dynamics = dynamics
        self._chain = None
        self._poses = {}
        self._velocities = {}
        self._pitches = {}

    @property
    def chain(self):
        """The support-rooted chain of this tick (systems.support_rooted), made on first use."""
        if self._chain is None:
            self._chain = self._dynamics.Calc(self.plant_context, self.support, self.toe_pivot,
                                              x=self.x)
        return self._chain

    def pose(self, body) -> RigidTransform:
        """X_WB of a plant body at this tick."""
        X_WB = self._poses.get(body)
        if X_WB is None:
            X_WB = self._poses[body] = self._plant.EvalBodyPoseInWorld(self.plant_context, body)
        return X_WB

    def velocity(self, body):
        """V_WB (SpatialVelocity) of a plant body at this tick."""
        V_WB = self._velocities.get(body)
        if V_WB is None:
            V_WB = self._velocities[body] = self._plant.EvalBodySpatialVelocityInWorld(
                self.plant_context, body)
        return V_WB

    def pitch(self, body) -> float:
        """World pitch of a plant body at this tick [rad] (its rotation about world y)."""
        pitch = self._pitches.get(body)
        if pitch is None:
            R = self.pose(body).rotation().matrix()
            pitch = self._pitches[body] = float(np.arctan2(R[0, 2], R[0, 0]))
        return pitch


class VlsLaw(ProjectLeafSystem):
    """The Visual Lifting Stabilization law (eq. 30-33) alone, 3 ms zero-order hold.

    Input ports:
      - ``X_HR``: abstract RigidTransform, the target's pose in the head
        camera frame (systems.pose_sensor.HeadPoseSensor) [m, rad].
      - ``gait_report``: abstract GaitReport (systems.gait_state): support
        side, t1 [s], toe_pivot, exchange count.
      - ``state``: plant state [q; v] (for J_h).

    Output ports (state output ports: the values held since the last update):
      - ``actuation``: joint torques in plant actuation-input order [N·m].
      - ``head_error``: dpsi = (pitch [rad], x [m], z [m]) of eq. 30, world axes.
      - ``torque_terms``: [|tau_h|, tau_t5, tau_w11, |tau_gravity|] [N·m], for
        logs (the gravity entry is 0 here: the law has no gravity term).
      - ``desired_head``: (x, z, pitch) of Sigma_Hd in the world [m, m, rad].

    ``ground_slope_rad``: the scenario's ground slope [rad] (> 0 rising along
    +x, the plane through the world origin), which Sigma_Hd's height follows
    when ``config.assumed_ground`` is "scenario".

    State (named discrete groups): the held outputs above, and the rule's
    memory ``head_x_reference`` (the reference x of Sigma_Hd [m]) and
    ``exchange_count`` (the last exchange count seen in gait_report). The
    plant context of the kinematics lives in a cache entry, computed from the
    ``state`` input (as Drake's InverseDynamics does).
    """

    def __init__(self, *, plant, humanoid, config: VlsLawConfig, X_WR: RigidTransform,
                 gait_report_model, ground_slope_rad: float = 0.0):
        super().__init__()
        self._plant = plant
        self._humanoid = humanoid
        self._law = LawConstants(plant, humanoid, config, X_WR, ground_slope_rad)
        self._law_config = config
        # Own support-rooted dynamics (constant layouts only; it holds no context).
        self._dynamics = SupportRootedDynamics(plant, humanoid)
        nu = plant.num_actuators()
        self._nu = nu

        self._X_HR_input = self.DeclareAbstractInputPort(
            name="X_HR", model_value=AbstractValue.Make(RigidTransform()))
        self._gait_report_input = self.DeclareAbstractInputPort(
            name="gait_report", model_value=AbstractValue.Make(gait_report_model))
        self._state_input = self.DeclareVectorInputPort(
            name="state", size=plant.num_multibody_states())
        # The plant context of this system's kinematics: a cache entry, valid
        # while the state input is unchanged.
        self._plant_context_cache = self.DeclareCacheEntry(
            description="plant_context", value_producer=_plant_context_producer(
                plant, self._state_input),
            prerequisites_of_calc={self.input_port_ticket(self._state_input.get_index())})

        self._actuation_state = self.DeclareDiscreteState(nu)
        self._head_error_state = self.DeclareDiscreteState(3)
        self._torque_terms_state = self.DeclareDiscreteState(4)
        self._desired_head_state = self.DeclareDiscreteState(3)
        self._head_x_reference_state = self.DeclareDiscreteState(1)
        self._exchange_count_state = self.DeclareDiscreteState(1)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=config.control_period_s, offset_sec=0.0, update=self._Update)
        self.DeclareStateOutputPort("actuation", self._actuation_state)
        self.DeclareStateOutputPort("head_error", self._head_error_state)
        self.DeclareStateOutputPort("torque_terms", self._torque_terms_state)
        self.DeclareStateOutputPort("desired_head", self._desired_head_state)

    @property
    def law_config(self) -> VlsLawConfig:
        return self._law_config

    # ------------------------------------------------------------ the tick
    def _tick(self, context, *, head_x_reference: float, swing_start_x: float = 0.0) -> Tick:
        kinematics = self._plant_context_cache.Eval(context)
        return Tick(t=context.get_time(), x=kinematics.x, plant=self._plant,
                    plant_context=kinematics.context,
                    report=self._gait_report_input.Eval(context),
                    X_HR=self._X_HR_input.Eval(context), dynamics=self._dynamics,
                    head_x_reference=head_x_reference, swing_start_x=swing_start_x)

    def _initial_head_x_reference(self, tick: Tick) -> float:
        law = self._law
        if law.config.desired_head_rule in _FOOT_RULES:
            return (float(tick.pose(law.foot_bodies[tick.support]).translation()[0])
                    + law.config.desired_head_lead_m)
        return tick.pose(law.head_body).multiply(law.p_BC)[0] + law.config.desired_head_lead_m

    def _exchange_head_x_reference(self, tick: Tick, previous: float) -> float:
        """The rule's reference x after a leg exchange seen at this tick [m]."""
        law = self._law
        if law.config.desired_head_rule in _FOOT_RULES:
            return (float(tick.pose(law.foot_bodies[tick.support]).translation()[0])
                    + law.config.desired_head_lead_m)
        return previous

    # ---------------------------------------------------------------- events
    def _Initialize(self, context, discrete_state):
        tick = self._tick(context, head_x_reference=0.0)
        tick.head_x_reference = self._initial_head_x_reference(tick)
        self._initialize_parts(tick, discrete_state)
        self._write_step_memory(tick, discrete_state)
        self._Write(tick, discrete_state)

    def _Update(self, context, discrete_state):
        head_x_reference = float(context.get_discrete_state(self._head_x_reference_state)[0])
        tick = self._tick(context, head_x_reference=head_x_reference)
        seen = int(round(float(context.get_discrete_state(self._exchange_count_state)[0])))
        if tick.report.exchange_count != seen:
            # Each exchange swaps the legs: an odd number of them since the
            # last update is a new support leg, whose foot re-places Sigma_Hd.
            if (tick.report.exchange_count - seen) % 2 == 1:
                tick.head_x_reference = self._exchange_head_x_reference(tick, head_x_reference)
            self._on_exchange(context, tick)
            self._write_step_memory(tick, discrete_state)
        else:
            # The step memory is unchanged (discrete_state starts as a copy of it).
            self._between_exchanges(context, tick)
        self._Write(tick, discrete_state)

    def _write_step_memory(self, tick: Tick, discrete_state) -> None:
        """The rule's memory after an exchange (or at the start)."""
        discrete_state.get_mutable_vector(self._head_x_reference_state).SetAtIndex(
            0, tick.head_x_reference)
        discrete_state.get_mutable_vector(self._exchange_count_state).SetAtIndex(
            0, float(tick.report.exchange_count))

    def _Write(self, tick: Tick, discrete_state) -> None:
        u, dpsi, tau_h_norm, tau_t5, tau_w11, x_d = law_torques(tick, self._law)
        tau_g_norm = self._add_parts(u, tick, discrete_state)
        c = self._law.config
        discrete_state.set_value(self._actuation_state, u)
        discrete_state.set_value(self._head_error_state, dpsi)
        discrete_state.set_value(self._torque_terms_state, np.array(
            [tau_h_norm, tau_t5, tau_w11, tau_g_norm], dtype=float))
        discrete_state.set_value(self._desired_head_state, np.array(
            [x_d, self._law.desired_head_z(x_d), c.desired_head_pitch_rad]))

    # ------------------------------------------- hooks of the augmented controller
    def _initialize_parts(self, tick: Tick, discrete_state) -> None:
        """The law alone has no parts."""

    def _on_exchange(self, context, tick: Tick) -> None:
        """The law alone keeps nothing else per step."""

    def _between_exchanges(self, context, tick: Tick) -> None:
        """The law alone keeps nothing else per step."""

    def _add_parts(self, u: np.ndarray, tick: Tick, discrete_state) -> float:
        """The law alone adds nothing; returns |tau_gravity| = 0."""
        return 0.0


class _PlantKinematics:
    """The cache entry's value: a plant context holding the ``state`` input, and that state x."""

    __slots__ = ("context", "x")

    def __init__(self, context):
        self.context = context
        self.x = None

    def __deepcopy__(self, memo):
        # A Context clone (Drake clones cache values with the Context).
        copy = _PlantKinematics(self.context.Clone())
        copy.x = None if self.x is None else self.x.copy()
        return copy


def _plant_context_producer(plant, state_input):
    """A ValueProducer of _PlantKinematics: the plant context set from the ``state`` input."""
    from pydrake.systems.framework import ValueProducer

    model = Value(_PlantKinematics(plant.CreateDefaultContext()))

    def calc(context, value):
        kinematics = value.get_mutable_value()
        kinematics.x = state_input.Eval(context)
        plant.SetPositionsAndVelocities(kinematics.context, kinematics.x)

    return ValueProducer(allocate=model.Clone, calc=calc)


__all__ = [
    "VlsLaw", "VlsLawConfig", "LawConstants", "Tick", "law_torques", "sagittal_pose_error",
    "feedforward_torques", "desired_head_x", "clip_scalar", "PAPER_PATTERN",
    "DESIRED_HEAD_RULES", "HIP_FEEDFORWARD_DIRECTIONS", "ASSUMED_GROUNDS",
]
