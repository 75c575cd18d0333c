"""The additions of ``controller.mode: augmented``: named parts, each with its own config.

The paper's law (systems/vls_law.py) alone does not walk this model (README,
docs/controller.md). Each part below adds one thing, says why in its
docstring, and is tested alone (tests/test_controller_parts.py). Two kinds:

- torque parts (``add_to(u, tick)``) change the law's joint torques, in this
  fixed order (systems/vls_controller.py sums them in one place):
  GravityCompensation, HeadSpeedDamping, SoleClip, PushOff, SwingAnkleLevel;
- joint-PD target parts (``write_targets(desired, tick)``) write the desired
  state [q; v] of Drake's implicit joint PD: TrunkUpright, KneePd and the
  SwingLegPlanner (a swing-foot path and the leg's inverse kinematics, the
  way dairlib's swing-foot trajectory generator feeds its controller). The
  PD's gains are the scenario's one driver config (``joint_pd:``,
  systems/joint_pd.py), set on the plant before Finalize; every joint with
  gains that no part drives is held at its initial angle (the posture PD:
  trunk, arms and neck, ``joint_pd.gains.posture``).

The scenario's ``controller:`` section holds each part's config under the
part's name (``controller.gravity_compensation``, ``controller.sole_clip``,
...; :class:`ControllerPartsConfig`), next to the law's parameters.

A tick (systems.vls_law.Tick) carries the inputs and the kinematics of one
update, evaluated once in the controller's own plant context.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from systems.vls_law import Tick, clip_scalar

SIDES = ("left", "right")
SWING_KNEE_EXTEND_REFERENCES = ("support_foot", "pelvis")
SOLE_TORQUE_LOADS = ("weight", "measured", "lesser")
SWING_FOOT_VERTICAL_PROFILES = ("sin", "sin2")


class HumanoidLayout:
    """Constant facts of the humanoid that the parts read: rows, indices, bodies, sizes.

    Computed once from the finalized plant (nothing here changes while the
    robot walks).
    """

    def __init__(self, plant, humanoid, waist_body_name: str = "waist"):
        instance = humanoid.model_instance
        self.nu = plant.num_actuators()
        nq = plant.num_positions()
        self.actuator_row = {}
        for index in plant.GetJointActuatorIndices(instance):
            actuator = plant.get_joint_actuator(index)
            self.actuator_row[actuator.joint().name()] = int(actuator.input_start())
        self.joints = {name: plant.GetJointByName(name, instance) for name in self.actuator_row}
        # Actuator rows per (side, joint) of the legs.
        self.rows = {(side, joint): self.actuator_row[f"{side}_{joint}"]
                     for side in SIDES for joint in ("hip", "knee", "ankle")
                     if f"{side}_{joint}" in self.actuator_row}
        self.actuator_rows = np.array(list(self.actuator_row.values()), dtype=int)
        self.actuator_q_index = np.array(
            [self.joints[name].position_start() for name in self.actuator_row], dtype=int)
        # x = [q; v] indices of each side's hip and knee (q, v).
        self.joint_state_index = {
            (side, joint): (self.joints[f"{side}_{joint}"].position_start(),
                            nq + self.joints[f"{side}_{joint}"].velocity_start())
            for side in SIDES for joint in ("hip", "knee") if f"{side}_{joint}" in self.joints}
        # Both sides' hip and knee: (rows of desired q, rows of desired v,
        # indices into x of their q, of their v) for "hold the sampled state".
        self.sampled_state_index = {}
        for joint in ("hip", "knee"):
            names = [f"{side}_{joint}" for side in SIDES if f"{side}_{joint}" in self.actuator_row]
            rows = np.array([self.actuator_row[name] for name in names], dtype=int)
            self.sampled_state_index[joint] = (
                rows, self.nu + rows,
                np.array([self.joints[name].position_start() for name in names], dtype=int),
                np.array([nq + self.joints[name].velocity_start() for name in names], dtype=int))
        self.waist_body = plant.GetBodyByName(waist_body_name, instance)
        self.foot_bodies = {side: plant.GetBodyByName(f"{side}_foot", instance) for side in SIDES}
        # Sole geometry (ankle axis to heel / toe lines) and the robot's weight.
        self.heel_distance = float(-humanoid.p_FootHeel[0])
        self.toe_distance = float(humanoid.p_FootToe[0])
        self.weight = float(plant.CalcTotalMass(
            plant.CreateDefaultContext(), [instance])) * float(
            np.linalg.norm(plant.gravity_field().gravity_vector()))
        # Leg joint frames (hip, knee, ankle, on their child bodies), the
        # thigh and shank lengths (joint axis to joint axis, straight leg) and
        # the ankle axis height above the ground with the sole flat on it.
        leg_frames = {side: tuple(plant.GetJointByName(f"{side}_{joint}", instance).frame_on_child()
                                  for joint in ("hip", "knee", "ankle")) for side in SIDES}
        for frames in leg_frames.values():
            for frame in frames:
                if not frame.is_body_frame():
                    raise ValueError(f"humanoid leg joint frame '{frame.name()}' is not its "
                                     "child body's frame (the swing-leg parts read body poses)")
        self.thigh_bodies = {side: frames[0].body() for side, frames in leg_frames.items()}
        straight = plant.CreateDefaultContext()
        p = [frame.CalcPoseInWorld(straight).translation() for frame in leg_frames["left"]]
        self.leg_lengths = (float(np.linalg.norm(p[1] - p[0])), float(np.linalg.norm(p[2] - p[1])))
        p_FootAnkle = leg_frames["left"][2].GetFixedPoseInBodyFrame().translation()
        self.ankle_standing_height = float(p_FootAnkle[2] - humanoid.p_FootHeel[2])

    def foot_x(self, tick: Tick, side: str) -> float:
        """World x of a foot's origin (its ankle axis) at this tick [m]."""
        return float(tick.pose(self.foot_bodies[side]).translation()[0])


def _evidence(tick: Tick, side: str):
    """The gait report's contact evidence of one foot, or None."""
    report = tick.report
    return report.evidence.get(side) if report.evidence else None


def _swing_load(tick: Tick) -> float:
    """Normal force the ground puts on the swing foot [N] (0 without evidence)."""
    evidence = _evidence(tick, tick.swing)
    return evidence.normal_force if evidence is not None else 0.0


# ============================================================ torque parts


@dataclass
class GravityCompensationConfig:
    """Gravity compensation of the support-rooted chain (GravityCompensation)."""

    # Add the term (augmented mode only).
    enabled: bool = False
    # Fraction of the chain gravity torque that is compensated, in [0, 1].
    fraction: float = 1.0
    # While the support foot pivots on its toe (q1 free, tau_1 = 0), also
    # compensate at the support ankle (q2). False: none there, because only
    # the 1.1 kg foot, free about its toe, reacts the ankle torque: a full
    # body-weight ankle torque spins the foot about the toe.
    pivoting_ankle: bool = False
    # Compensate at the support ankle while the support foot is flat. False:
    # the body is an inverted pendulum about the ankle held by the head law
    # itself; a gravity torque at the ankle, clipped to the sole, holds the
    # new support foot on its heel after each exchange (measured: 20 % of the
    # time in support_heel_only).
    support_ankle: bool = True


class GravityCompensation:
    """+ g(q) of the support-rooted chain (Drake's -tau_g), not on the swing leg.

    Reason: without it Kp holds the weight instead of pulling the head: the
    static sag m g / Kz is ~0.57 m at the paper's Kz = 1100 N/m. The swing leg
    keeps its weight (it swings as a pendulum under eq. 32's hip torque, as a
    human leg does; made weightless, tau_t5 kicks it up to the hip limit), and
    the toe pivot q1 gets none (tau_1 = 0). Measured: the default without it
    falls at 21.0 s.
    """

    name = "gravity_compensation"

    def __init__(self, config: GravityCompensationConfig, layout: HumanoidLayout):
        self.config = config
        self._masks = {}

    def _swing_leg_mask(self, chain, swing: str) -> np.ndarray:
        """Boolean mask of chain.coordinate_names: the swing leg's joints ("{swing}_...")."""
        key = (chain.support_side, chain.toe_pivot, swing)
        mask = self._masks.get(key)
        if mask is None:
            mask = np.array([name.startswith(f"{swing}_") for name in chain.coordinate_names])
            self._masks[key] = mask
        return mask

    def add_to(self, u: np.ndarray, tick: Tick) -> float:
        """u += the compensation; returns its norm [N m] (torque_terms' |tau_gravity|)."""
        c = self.config
        chain = tick.chain
        g_chain = -np.asarray(chain.gravity, dtype=float)  # g(q) of eq. 1 = -tau_g
        if chain.toe_pivot and not c.pivoting_ankle:
            g_chain[1] = 0.0  # q2, the support ankle (q1 is index 0)
        elif not chain.toe_pivot and not c.support_ankle:
            g_chain[0] = 0.0  # q2, the support ankle (first chain coordinate)
        g_chain[self._swing_leg_mask(chain, tick.swing)] = 0.0
        u_g = c.fraction * chain.actuation_from_chain(g_chain)
        u += u_g
        return math.sqrt(u_g.dot(u_g))


@dataclass
class HeadSpeedDampingConfig:
    """A horizontal damper at the camera point about a reference walking speed (HeadSpeedDamping)."""

    # Apply the damper (augmented mode only). Used by the exploratory
    # scenarios bent_knee_damped and bent_knee_damped_camera
    # (docs/lift_walker.md, "Ordering the waist by Kz on the centred walker"
    # and "The damped walker with a camera and pushes").
    enabled: bool = False
    # Damping b of the horizontal force F_x = -b (v_Cx - v_ref) at the
    # camera point [N s/m], >= 0.
    damping_ns_per_m: float = 0.0
    # Reference speed v_ref of the damper [m/s] (0.597 m/s = 2.15 km/h, the
    # paper's mean walking speed).
    reference_speed_mps: float = 0.597
    # Time constant of the first-order low-pass on the measured speed [s],
    # >= 0 (0: the raw measure of each tick while the support foot is flat).
    # The measure comes from the joint rates, which carry the light foot's
    # contact vibration: raw (and not held off the flat foot), the damper
    # (b 200 N s/m through the ankle's 1.5 m lever) is an explicit loop at
    # the 3 ms hold that shakes the walker down in 0.4-2.4 s at every Kz;
    # 30 ms (10 control periods, 2 camera frames at 60 Hz) walks
    # (docs/lift_walker.md, "The damped walker with a camera and pushes").
    speed_filter_time_constant_s: float = 0.03


class HeadSpeedDamping:
    """tau = J_h,x^T F_x with F_x = -b (v_Cx - v_ref): a damped speed loop at the head.

    J_h,x is the x row of the law's support-rooted camera-point Jacobian
    (eq. 31's J_h; tau_1 dropped as there). v_Cx is the camera point's
    forward speed as a walker with joint encoders measures it: J_h,x times
    the chain's joint rates (the toe pivot's rate, the foot's pitch rate q1',
    left out: no encoder measures it), i.e. the camera point's velocity
    relative to the support foot, which is its world velocity while the foot
    is flat and sticks (the pose estimator's model between frames,
    systems/pose_estimator.py); low-passed with the time constant
    ``speed_filter_time_constant_s`` and held while the support foot is not
    flat (on its toe or its heel only: then the foot moves, and the joint
    rates miss that motion). The filter's value is the controller's
    discrete state (``head_speed``, systems/vls_controller.py); this part
    holds none.

    The same as the law's Kx term with its target moved back by
    b (v_Cx - v_ref) / Kx: a target that gives way to a slow walk and holds
    back a fast one. The force and the speed are at the same point, so
    relative to a frame moving at v_ref it only takes energy out. Reason (a
    probe, docs/lift_walker.md): with the foot-relative head target nothing
    in the law opposes a faster walk, and the Kz term's extension stroke on
    the newly landed support knee turns into speed that grows with Kz (and
    lengthens the step and lowers the waist); the world-paced target, the
    one speed loop the law has, is an under-damped servo (Kx alone, no
    damping). Written at the controller's 3 ms hold: explicit, hence the
    filter (the raw joint-rate measure makes the loop unstable).
    """

    name = "head_speed_damping"

    def __init__(self, config: HeadSpeedDampingConfig, layout: HumanoidLayout, *,
                 head_body, p_BC):
        if config.damping_ns_per_m < 0:
            raise ValueError("head_speed_damping.damping_ns_per_m must be >= 0")
        if config.speed_filter_time_constant_s < 0:
            raise ValueError("head_speed_damping.speed_filter_time_constant_s must be >= 0")
        self.config = config
        self._layout = layout
        self._head_body = head_body
        self._head_frame = head_body.body_frame()
        self._p_BC = np.asarray(p_BC, dtype=float)

    def _jacobian_x(self, tick: Tick) -> np.ndarray:
        """The x row of the support-rooted chain's camera-point Jacobian, (nc,)."""
        return tick.chain.jacobian(self._head_frame, self._p_BC, rows=("x",))[0]

    def camera_speed(self, tick: Tick) -> float:
        """Forward speed of the camera point relative to the support foot, from the encoders [m/s].

        J_h,x times the joint rates (unfiltered): the camera point's world x
        velocity if the support foot is still (flat and sticking). While the
        foot pivots on its toe (or rocks, or slides) the foot's own motion
        is missing from it.
        """
        chain = tick.chain
        J_x = self._jacobian_x(tick)
        if chain.toe_pivot:  # coordinate 0 is q1, the foot's pitch
            return float(J_x[1:] @ chain.v[1:])
        return float(J_x @ chain.v)

    @staticmethod
    def measure_holds(tick: Tick) -> bool:
        """True when the encoders' measure is the camera point's world speed: the support foot flat.

        The gait report's contact evidence of the support foot: heel and toe
        on the ground. On its toe (q1 present), on its heel only (rocking
        after an exchange) or without evidence the foot moves or may move,
        and no encoder measures that motion.
        """
        evidence = _evidence(tick, tick.support)
        return evidence is not None and evidence.flat

    def filtered_speed(self, previous: float, tick: Tick, period_s: float) -> float:
        """The low-passed speed after this tick [m/s]: a backward-Euler first-order filter.

        previous: the filter's value after the last tick; period_s: the
        controller's sample period T. v = previous + T / (tau + T) (v_meas - previous)
        while the support foot is flat (measure_holds); otherwise the filter
        holds its value (v = previous), as the pose estimator carries on
        from its last frame.
        """
        if not self.measure_holds(tick):
            return previous
        measured = self.camera_speed(tick)
        if self.config.speed_filter_time_constant_s == 0.0:
            return measured
        T = period_s
        return previous + T / (self.config.speed_filter_time_constant_s + T) * (measured - previous)

    def force(self, speed: float) -> float:
        """F_x at the camera point for a measured speed [N]."""
        c = self.config
        return -c.damping_ns_per_m * (speed - c.reference_speed_mps)

    def add_to(self, u: np.ndarray, tick: Tick, *, speed: float) -> None:
        """u += J_h,x^T F_x(speed); speed: the filtered speed of this tick [m/s]."""
        u += tick.chain.actuation_from_chain(self._jacobian_x(tick) * self.force(speed))


@dataclass
class SoleClipConfig:
    """The support ankle torque within the sole's reach (SoleClip)."""

    # Clip (augmented mode only).
    enabled: bool = False
    # Safety fraction f of the reach, in (0, 1].
    fraction: float = 0.8
    # The fraction on the heel side (dorsiflexion), in [0, 1]; negative =
    # `fraction`. Smaller: after each exchange the law's dorsiflexion sits at
    # the heel-side clip and the foot rocks onto its heel (measured).
    heel_fraction: float = -1.0
    # The load W of the reach: "weight" (the robot's), "measured" (the
    # normal force on the support foot now, from gait_report's evidence) or
    # "lesser" (the measured load, never more than the weight).
    load: str = "weight"


class SoleClip:
    """Clips the support ankle's total torque to what the flat sole can react.

    -W heel_distance f_heel <= tau_ankle <= W toe_distance f (centre of
    pressure between heel and toe). Reason: a larger ankle torque does not
    move the body but rotates the light foot about its heel or toe (measured:
    with gravity compensation and the centre of mass behind the heel, the
    support foot tips onto its heel, toe up). The default without it falls at
    8.41 s.
    """

    name = "sole_clip"

    def __init__(self, config: SoleClipConfig, layout: HumanoidLayout):
        self.config = config
        self._layout = layout
        weight = layout.weight
        f = config.fraction * weight
        f_heel = (config.heel_fraction if config.heel_fraction >= 0 else config.fraction) * weight
        # Support-ankle torque limits [N·m].
        self.limits = (-f_heel * layout.heel_distance, f * layout.toe_distance)

    def add_to(self, u: np.ndarray, tick: Tick) -> None:
        c = self.config
        weight = self._layout.weight
        row = self._layout.rows[tick.support, "ankle"]
        low, high = self.limits
        if c.load in ("measured", "lesser"):
            evidence = _evidence(tick, tick.support)
            load = max(evidence.normal_force, 0.0) if evidence is not None else 0.0
            if c.load == "lesser":
                load = min(load, weight)
            low, high = low * load / weight, high * load / weight
        u[row] = float(clip_scalar(u[row], low, high))


@dataclass
class PushOffConfig:
    """Plantarflexion late in the swing (PushOff)."""

    # Add the push-off (augmented mode only).
    enabled: bool = False
    # Plantarflexion torque on the support ankle [N·m].
    torque_nm: float = 10.0
    # Fraction of the swing-foot path's duration after its start (t1 + the
    # path's lift-off delay) at which the push-off starts.
    phase: float = 0.6
    # During the swing path's lift-off delay, plantarflexion on the trailing
    # (swing) ankle while that foot touches the ground (the push-off
    # continues through the double support, as a human trailing leg's does).
    trailing: bool = False
    # Plantarflexion of the trailing push-off [N·m]; negative = torque_nm.
    trailing_torque_nm: float = -1.0


class PushOff:
    """Support-ankle plantarflexion from late in the swing (or on the toe), and the trailing push.

    From ``phase`` of the swing path after its start, or while the support
    foot already pivots on its toe, ``torque_nm`` of plantarflexion is added
    to the support ankle (after the sole clip): the support heel lifts before
    the landing (Table 2's II) and the trailing toe keeps pushing until the
    landing foot has taken the weight, as in the paper's cycle. Reason:
    without it the support foot stays flat to the end of the stance and its
    toe unloads at the heel strike (measured: under 1 % of the time in II).
    """

    name = "push_off"

    def __init__(self, config: PushOffConfig, layout: HumanoidLayout, *,
                 path_duration_s: float, lift_delay_s: float):
        self.config = config
        self._layout = layout
        self._lift_delay_s = lift_delay_s
        # Time after t1 from which the support ankle pushes [s].
        self.start_s = lift_delay_s + config.phase * path_duration_s
        self._trailing_torque = (config.torque_nm if config.trailing_torque_nm < 0
                                 else config.trailing_torque_nm)

    def add_to(self, u: np.ndarray, tick: Tick) -> None:
        c = self.config
        rows = self._layout.rows
        elapsed = tick.t - tick.t1
        if tick.toe_pivot or elapsed >= self.start_s:
            u[rows[tick.support, "ankle"]] += c.torque_nm
        if c.trailing and elapsed < self._lift_delay_s:
            evidence = _evidence(tick, tick.swing)
            if evidence is not None and evidence.in_contact:
                u[rows[tick.swing, "ankle"]] += self._trailing_torque


@dataclass
class SwingAnkleLevelConfig:
    """The swing sole held level in the air (SwingAnkleLevel)."""

    # Add the term (augmented mode only).
    enabled: bool = False
    # Desired toe-up angle of the swing sole [rad] (0 = level).
    toe_up_rad: float = 0.0
    # Stiffness [N·m/rad].
    kp: float = 300.0
    # Torque limit [N·m].
    max_nm: float = 20.0


class SwingAnkleLevel:
    """While the swing foot touches nothing, a stiffness on its ankle turns the sole level.

    tau = kp (-toe_up - pitch_foot), clipped to +-max_nm. Reason: the swing
    ankle is not on the chain from the support foot to the head, so the law
    gives it no torque, and Table 1's ankle damping (10 N m s/rad on a 1.1 kg
    foot) freezes it at its lift-off angle: the toe scuffs at mid-swing and
    the foot lands on whichever edge comes first (measured; the default
    without it falls at 2.08 s). Once the foot touches, the term is off.
    Stable at 3 ms although written in Python: the ankle's viscous damping
    dominates the foot's inertia (d / I ~ 2000 1/s), so the loop is first
    order, stable while kp T / d < 2 (kp < 6600 N m/rad).
    """

    name = "swing_ankle_level"

    def __init__(self, config: SwingAnkleLevelConfig, layout: HumanoidLayout):
        self.config = config
        self._layout = layout

    def add_to(self, u: np.ndarray, tick: Tick) -> None:
        c = self.config
        evidence = _evidence(tick, tick.swing)
        if evidence is None or not evidence.in_contact:
            foot_pitch = tick.pitch(self._layout.foot_bodies[tick.swing])
            tau = c.kp * (-c.toe_up_rad - foot_pitch)
            u[self._layout.rows[tick.swing, "ankle"]] += float(clip_scalar(tau, -c.max_nm, c.max_nm))


@dataclass
class SupportKneeSpringConfig:
    """A torsional spring on the support knee about a bent angle (SupportKneeSpring)."""

    # Apply the spring (augmented mode only). Exploratory: only the
    # bent_knee_spring scenario and its layers bent_knee_paced and
    # bent_knee_centered use it
    # (docs/lift_walker.md, "Probe: a support-knee spring").
    enabled: bool = False
    # Spring stiffness k [N m/rad], >= 0.
    stiffness_nm_per_rad: float = 90.0
    # Rest angle theta_0 of the spring [rad] (0 = straight, > 0 = bent).
    flexion_rad: float = 0.25
    # Damping d on the knee's rate [N m s/rad], >= 0. Written at the
    # controller's zero-order hold: keep d T / I small (0: the knee's own
    # viscous damping only).
    damping_nms_per_rad: float = 0.0


class SupportKneeSpring:
    """tau = -k (theta - theta_0) - d theta_dot on the support knee only.

    Reason (a probe, docs/lift_walker.md): with the support knee free and the
    support chain's gravity compensation off or at half, the squat mode's
    quasi-static stiffness under eq. 31 plus gravity is negative up to
    0.3-0.4 rad of flexion (-51 N m/rad near straight at f = 0), so the knee is
    straight or collapses; a spring of 60-120 N m/rad about a bent angle could
    make a bent knee an equilibrium. The swing knee gets nothing. theta is the
    sampled knee angle (the controller's 3 ms hold: explicit, stable while
    k T^2 / I and d T / I are small against the body's inertia about the knee).
    """

    name = "support_knee_spring"

    def __init__(self, config: SupportKneeSpringConfig, layout: HumanoidLayout):
        self.config = config
        self._layout = layout

    def torque(self, tick: Tick) -> float:
        """The spring's torque on the support knee at this tick [N m]."""
        c = self.config
        q_index, v_index = self._layout.joint_state_index[tick.support, "knee"]
        theta, theta_dot = float(tick.x[q_index]), float(tick.x[v_index])
        return -c.stiffness_nm_per_rad * (theta - c.flexion_rad) - c.damping_nms_per_rad * theta_dot

    def add_to(self, u: np.ndarray, tick: Tick) -> None:
        u[self._layout.rows[tick.support, "knee"]] += self.torque(tick)


# ================================================= joint-PD target parts


def _hold_sampled_state(layout: HumanoidLayout, desired: np.ndarray, x: np.ndarray,
                        joint: str) -> None:
    """Desired state of both sides' `joint` ("hip", "knee") = their own sampled state.

    The PD then acts only within one control period (no torque at the sample).
    """
    q_rows, v_rows, q_index, v_index = layout.sampled_state_index[joint]
    desired[q_rows] = x[q_index]
    desired[v_rows] = x[v_index]


@dataclass
class TrunkUprightConfig:
    """The pelvis held upright by Drake's PD on the support hip (TrunkUpright)."""

    # Hold it (augmented mode only; needs the hip gains joint_pd.gains.hips).
    enabled: bool = False
    # Desired world pitch of the pelvis [rad] (positive = leaning forward).
    pitch_rad: float = 0.0


class TrunkUpright:
    """Support hip's desired state so that its PD is a pelvis-pitch PD; the swing hip passive.

    The desired hip angle keeps the thigh where it is and brings the pelvis
    (waist body) to ``pitch_rad``: the hip PD torque is then
    kp (pitch - pitch_rad) + kd pitch_rate of the pelvis (the classical
    stance-hip trunk control; the ground holds the support leg). The swing
    hip gets its own sampled state (its PD acts within one period only;
    the SwingLegPlanner overwrites it). Reason: the cheapest way for Kp to
    move the head forward is to fold the body at the hips until the robot
    jackknifes (measured: the default without it falls at 1.44 s). Why
    implicit: the same PD written in this 3 ms system diverges (the light
    pelvis, Kd T / I > 2), measured.
    """

    name = "trunk_upright"

    def __init__(self, config: TrunkUprightConfig, layout: HumanoidLayout):
        self.config = config
        self._layout = layout

    def write_sampled(self, desired: np.ndarray, tick: Tick) -> None:
        _hold_sampled_state(self._layout, desired, tick.x, "hip")

    def write_targets(self, desired: np.ndarray, tick: Tick) -> None:
        layout = self._layout
        pitch = tick.pitch(layout.waist_body)
        rate = float(tick.velocity(layout.waist_body).rotational()[1])
        # Thigh pitch = pelvis pitch + hip angle.
        row = layout.rows[tick.support, "hip"]
        q_index, v_index = layout.joint_state_index[tick.support, "hip"]
        desired[row] = tick.x[q_index] + pitch - self.config.pitch_rad
        desired[layout.nu + row] = tick.x[v_index] + rate


@dataclass
class KneePdConfig:
    """Knee targets of Drake's knee PD (KneePd)."""

    # Drive the knees (augmented mode only; needs the knee gains
    # joint_pd.gains.knees).
    enabled: bool = False
    # Swing knee flexion target [rad] (positive = flexed), for foot clearance.
    swing_flexion_rad: float = 0.6
    # How long after an exchange the swing knee is flexed [s].
    swing_duration_s: float = 0.35
    # The swing knee is flexed only while the swing foot carries less than
    # this fraction of the robot's weight, in (0, 1]; the SwingLegPlanner's
    # path also holds only then.
    unload_fraction: float = 0.25
    # After swing_duration_s the swing knee's target is 0 (extended for
    # landing); False: its own sampled state (it lands bent).
    swing_extend: bool = True
    # End the flexion once the swing foot origin is extend_ahead_m ahead of
    # the reference point (mid-swing): with a time-only rule a short step
    # lands on a bent knee, which buckles (measured).
    extend_at_mid_swing: bool = False
    # Distance past the reference point that ends the flexion [m].
    extend_ahead_m: float = 0.0
    # Reference point: "support_foot" (its origin) or "pelvis" (the waist origin).
    extend_reference: str = "support_foot"
    # A swing foot carrying at least unload_fraction of the weight gets its
    # knee extended to landing_flexion_rad (not left passive): a passive
    # knee buckles when the body falls forward faster than the leg swings
    # (measured).
    extend_when_loaded: bool = False
    # Target of a loaded landing knee and, for landing_duration_s after t1,
    # of the new support knee [rad] (0 = straight).
    landing_flexion_rad: float = 0.0
    # How long after t1 the new support knee's target is landing_flexion_rad [s].
    landing_duration_s: float = 0.0
    # Hold the support knee at 0 (straight, against its limit) instead of free.
    support_straight: bool = True
    # Keep holding it straight while the support foot pivots on its toe;
    # False: free then (a straight rear leg on its toe lifts off as soon as
    # the landing leg raises the pelvis, measured).
    support_straight_on_toe: bool = True


class KneePd:
    """Knee targets: support knee straight, swing knee flexed after t1, then extended.

    Reason: the swing leg has no actuated knee in the paper's law, and with
    Table 1's knee damping (10 N m s/rad on a ~0.3 kg m^2 shank) the knee
    cannot flex passively: the straight swing leg scuffs the ground at
    mid-swing and stops (measured: the default without it falls at 1.22 s).
    Knees not driven by a rule hold their own sampled state (passive).
    """

    name = "knee_pd"

    def __init__(self, config: KneePdConfig, layout: HumanoidLayout, *,
                 path_follows_unloaded_swing: bool):
        self.config = config
        self._layout = layout
        # The SwingLegPlanner drives an unloaded swing knee: the mid-swing
        # test, which it would overwrite, is skipped then.
        self._path = path_follows_unloaded_swing

    def write_targets(self, desired: np.ndarray, tick: Tick) -> None:
        c = self.config
        layout = self._layout
        nu = layout.nu
        t, t1 = tick.t, tick.t1
        _hold_sampled_state(layout, desired, tick.x, "knee")
        if c.support_straight and (c.support_straight_on_toe or not tick.toe_pivot):
            row = layout.rows[tick.support, "knee"]
            desired[row] = c.landing_flexion_rad if t - t1 < c.landing_duration_s else 0.0
            desired[nu + row] = 0.0
        load = _swing_load(tick)
        unloaded = load < c.unload_fraction * layout.weight
        loaded = load >= c.unload_fraction * layout.weight  # (not "not unloaded": NaN)
        row = layout.rows[tick.swing, "knee"]
        flexing = t - t1 < c.swing_duration_s
        if flexing and c.extend_at_mid_swing and not (self._path and unloaded):
            if c.extend_reference == "pelvis":
                reference = float(tick.pose(layout.waist_body).translation()[0])
            else:
                reference = layout.foot_x(tick, tick.support)
            flexing = layout.foot_x(tick, tick.swing) - reference < c.extend_ahead_m
        if flexing and unloaded:
            desired[row] = c.swing_flexion_rad
            desired[nu + row] = 0.0
        elif c.extend_when_loaded and loaded:
            desired[row] = c.landing_flexion_rad
            desired[nu + row] = 0.0
        elif c.swing_extend and not flexing:
            desired[row] = 0.0
            desired[nu + row] = 0.0


@dataclass
class SwingLegPlannerConfig:
    """Swing-foot path and leg inverse kinematics feeding the swing hip and knee PDs."""

    # Plan the swing (augmented mode only; needs TrunkUpright and KneePd,
    # whose hip and knee PDs it drives).
    enabled: bool = False
    # Duration of the path from its start to the landing point [s].
    duration_s: float = 0.5
    # Landing point of the ankle ahead of the pelvis (waist origin) [m].
    landing_ahead_m: float = 0.2
    # Raibert speed gain of the landing point [m per m/s].
    speed_gain_s: float = 0.0
    # Reference pelvis speed of speed_gain_s [m/s] (0.597 m/s = 2.15 km/h).
    reference_speed_mps: float = 0.597
    # Peak ankle height above its standing height [m].
    clearance_m: float = 0.05
    # Depth of the target below the standing ankle height after the path [m].
    press_m: float = 0.01
    # "sin": clearance sin(pi s), then a step of press_m down at s = 1;
    # "sin2": clearance sin^2(pi s) - press (1 - cos(pi s)) / 2 (arrives with
    # zero vertical speed).
    vertical_profile: str = "sin"
    # Lift-off delay [s]: the path starts this long after t1; meanwhile the
    # trailing hip and knee hold their own sampled state (passive), so that
    # the trailing toe stays on the ground and the double support lasts.
    lift_delay_s: float = 0.0


class SwingLegPlanner:
    """The swing hip and knee PD targets follow the inverse kinematics of a swing-foot path.

    From t1 (+ the lift-off delay), while the swing foot carries less than
    the knee part's unload fraction of the weight, the desired ankle point
    moves over ``duration_s`` from where the foot was at t1 to a landing
    point ``landing_ahead_m`` ahead of the pelvis (+ Raibert's
    ``speed_gain_s`` (v_pelvis - reference)), blended by (1 - cos(pi s)) / 2,
    ``clearance_m`` above the standing ankle height (heights above the ground
    the law assumes: ``controller.assumed_ground``). The desired rates are
    the 1 ms finite difference of the inverse kinematics along the path with
    the pelvis moving at its current velocity (so the PD's damping does not
    brake the swing). Reason: with the head target far enough ahead to carry
    the body over the support toe, the body falls forward faster than eq. 32's
    open-loop 20 N m swings the leg, and the step length is set by where the
    foot happens to hit the ground (measured: the default without it falls at
    1.41 s). Foot placement decides it instead.
    """

    name = "swing_leg_planner"

    def __init__(self, config: SwingLegPlannerConfig, layout: HumanoidLayout, *,
                 unload_fraction: float, ground_tan: float = 0.0):
        self.config = config
        self._layout = layout
        self._unload_fraction = unload_fraction
        # tan of the slope of the ground the controller assumes (the law's
        # assumed_ground): the path's heights are above the ground under it.
        self._ground_tan = ground_tan

    def swing_foot_target(self, elapsed: float, start_x: float, pelvis_x: float,
                          pelvis_speed: float) -> np.ndarray:
        """Desired world (x, z) of the swing ankle, elapsed [s] after t1 [m]."""
        return np.array(self._target_xz(elapsed, start_x, pelvis_x, pelvis_speed))

    def _target_xz(self, elapsed: float, start_x: float, pelvis_x: float,
                   pelvis_speed: float) -> tuple[float, float]:
        """swing_foot_target as two floats (the same operations, no array)."""
        c = self.config
        ankle_height = self._layout.ankle_standing_height
        landing_x = pelvis_x + c.landing_ahead_m + c.speed_gain_s * (
            pelvis_speed - c.reference_speed_mps)
        phase = (elapsed - c.lift_delay_s) / c.duration_s
        if phase >= 1.0:
            return landing_x, self._above_ground(landing_x, ankle_height - c.press_m)
        phase = max(phase, 0.0)
        blend = 0.5 * (1.0 - math.cos(math.pi * phase))
        if c.vertical_profile == "sin2":
            z = c.clearance_m * math.sin(math.pi * phase) ** 2 - c.press_m * blend
        else:
            z = c.clearance_m * math.sin(math.pi * phase)
        x = start_x + blend * (landing_x - start_x)
        return x, self._above_ground(x, ankle_height + z)

    def _above_ground(self, x: float, height: float) -> float:
        """World z of a point height [m] above the assumed ground at world x (height itself when flat)."""
        if self._ground_tan == 0.0:
            return height
        return height + self._ground_tan * x

    def leg_inverse_kinematics(self, p_hip_xz, p_ankle_xz, pelvis_pitch: float) -> tuple[float, float]:
        """(hip, knee) angles [rad] that put the ankle at p_ankle_xz (2-link, sagittal).

        The knee flexes backward (positive); an unreachable point is met with
        the leg straight toward it.
        """
        dx, dz = p_ankle_xz[0] - p_hip_xz[0], p_ankle_xz[1] - p_hip_xz[1]
        l1, l2 = self._layout.leg_lengths
        r = min(max(math.hypot(dx, dz), abs(l1 - l2) + 1e-6), (l1 + l2) * (1.0 - 1e-9))
        knee = math.acos(clip_scalar((r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0))
        # Forward angle of the hip-ankle line, plus the thigh's angle ahead of it.
        thigh_forward = math.atan2(dx, -dz) + math.atan2(l2 * math.sin(knee),
                                                         l1 + l2 * math.cos(knee))
        # Thigh world pitch = pelvis pitch + hip angle = -thigh_forward.
        return -thigh_forward - pelvis_pitch, knee

    def joint_targets(self, tick: Tick, elapsed: float, start_x: float) -> np.ndarray:
        """[hip, knee, hip rate, knee rate] of the swing leg on the path [rad, rad/s]."""
        layout = self._layout
        X_WP = tick.pose(layout.waist_body)
        V_WP = tick.velocity(layout.waist_body)
        pitch = tick.pitch(layout.waist_body)
        pitch_rate = float(V_WP.rotational()[1])
        pelvis_x = float(X_WP.translation()[0])
        pelvis_speed = float(V_WP.translational()[0])
        # The hip joint's child frame is the thigh's body frame.
        thigh = layout.thigh_bodies[tick.swing]
        p = tick.pose(thigh).translation()
        v = tick.velocity(thigh).translational()
        # Floats, element by element as numpy's 2-vector arithmetic rounds them.
        p_hip = (float(p[0]), float(p[2]))
        dt = 1e-3
        p_hip_later = (p_hip[0] + dt * float(v[0]), p_hip[1] + dt * float(v[2]))
        now = self.leg_inverse_kinematics(
            p_hip, self._target_xz(elapsed, start_x, pelvis_x, pelvis_speed), pitch)
        later = self.leg_inverse_kinematics(
            p_hip_later,
            self._target_xz(elapsed + dt, start_x, pelvis_x + dt * pelvis_speed, pelvis_speed),
            pitch + dt * pitch_rate)
        return np.array([now[0], now[1], (later[0] - now[0]) / dt, (later[1] - now[1]) / dt])

    def write_targets(self, desired: np.ndarray, tick: Tick) -> None:
        layout = self._layout
        nu = layout.nu
        swing = tick.swing
        if tick.t - tick.t1 < self.config.lift_delay_s:
            # Lift-off delay: the trailing leg's hip and knee are passive.
            for joint in ("hip", "knee"):
                row = layout.rows[swing, joint]
                q_index, v_index = layout.joint_state_index[swing, joint]
                desired[row] = tick.x[q_index]
                desired[nu + row] = tick.x[v_index]
        elif _swing_load(tick) < self._unload_fraction * layout.weight:
            hip, knee, hip_rate, knee_rate = self.joint_targets(
                tick, tick.t - tick.t1, tick.swing_start_x)
            for joint, angle, rate in (("hip", hip, hip_rate), ("knee", knee, knee_rate)):
                row = layout.rows[swing, joint]
                desired[row] = angle
                desired[nu + row] = rate


__all__ = [
    "HumanoidLayout", "GravityCompensation", "GravityCompensationConfig", "SoleClip",
    "SoleClipConfig", "PushOff", "PushOffConfig", "SwingAnkleLevel", "SwingAnkleLevelConfig",
    "ControllerPartsConfig", "TrunkUpright", "TrunkUprightConfig", "KneePd",
    "KneePdConfig", "SwingLegPlanner", "SwingLegPlannerConfig",
    "SWING_KNEE_EXTEND_REFERENCES", "SOLE_TORQUE_LOADS", "SWING_FOOT_VERTICAL_PROFILES",
    "SupportKneeSpring", "SupportKneeSpringConfig", "HeadSpeedDamping", "HeadSpeedDampingConfig",
]


@dataclass
class ControllerPartsConfig:
    """Every part's own config, by the part's name (``controller.<name>`` in a scenario).

    systems/vls_controller.py builds the parts whose ``enabled`` flag is on
    (in ``mode: augmented`` only); the order of the torque parts is fixed
    there, not by this listing.
    """

    # + g(q) of the support-rooted chain, not on the swing leg (GravityCompensation).
    gravity_compensation: GravityCompensationConfig = field(
        default_factory=GravityCompensationConfig)
    # A horizontal damper at the camera point about a reference speed
    # (HeadSpeedDamping; exploratory: no shipped scenario uses it).
    head_speed_damping: HeadSpeedDampingConfig = field(default_factory=HeadSpeedDampingConfig)
    # The support ankle's torque clipped to the sole's reach (SoleClip).
    sole_clip: SoleClipConfig = field(default_factory=SoleClipConfig)
    # Support-ankle plantarflexion late in the swing, and the trailing push (PushOff).
    push_off: PushOffConfig = field(default_factory=PushOffConfig)
    # The swing sole held level while the swing foot touches nothing (SwingAnkleLevel).
    swing_ankle_level: SwingAnkleLevelConfig = field(default_factory=SwingAnkleLevelConfig)
    # A spring on the support knee about a bent angle (SupportKneeSpring;
    # exploratory: only the bent_knee_spring scenario uses it).
    support_knee_spring: SupportKneeSpringConfig = field(
        default_factory=SupportKneeSpringConfig)
    # The pelvis held upright by the support hip's joint PD (TrunkUpright).
    trunk_upright: TrunkUprightConfig = field(default_factory=TrunkUprightConfig)
    # Knee targets of the knee joint PDs (KneePd).
    knee_pd: KneePdConfig = field(default_factory=KneePdConfig)
    # Swing-foot path and leg inverse kinematics: the swing hip and knee
    # targets (SwingLegPlanner).
    swing_leg_planner: SwingLegPlannerConfig = field(default_factory=SwingLegPlannerConfig)
