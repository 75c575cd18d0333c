"""The VLS controller of a scenario: the paper's law, plus the named parts of ``mode: augmented``.

    controller = law (systems/vls_law.py, eq. 30-33)
               + torque parts, summed in this order after the law:
                   gravity compensation, head speed damping, sole clip, push-off,
                   swing ankle level
               + joint-PD target parts (the desired state of Drake's joint PD):
                   trunk upright, knee PD, swing-leg planner
    Drake's joint-PD gains: one driver config applied before Finalize
    (systems/joint_pd.py, the scenario's ``joint_pd:`` section).

``make_vls_controller`` builds it: ``mode: paper`` is systems.vls_law.VlsLaw
and nothing else; ``mode: augmented`` is :class:`AugmentedVlsController`,
the same LeafSystem with the parts whose ``enabled`` flag is on. Each part's
reason, measurement and test: systems/controller_parts.py,
docs/controller.md.

:class:`VlsControllerConfig` is the scenario's ``controller:`` section, in
the shape of the code: the law's parameters (``controller.kp``, ...), the
mode, and each part's config under the part's name
(``controller.gravity_compensation.enabled``, ...). ``law_config()`` and
``parts_config()`` hand the law and the parts their own configs.
"""

import copy
import dataclasses
from dataclasses import dataclass

import numpy as np

from systems.controller_parts import (
    SOLE_TORQUE_LOADS, SWING_FOOT_VERTICAL_PROFILES, SWING_KNEE_EXTEND_REFERENCES,
    ControllerPartsConfig, GravityCompensation, HeadSpeedDamping, HumanoidLayout, KneePd, PushOff,
    SoleClip, SupportKneeSpring, SwingAnkleLevel, SwingLegPlanner, TrunkUpright)
from systems.vls_law import (
    ASSUMED_GROUNDS, DESIRED_HEAD_RULES, HIP_FEEDFORWARD_DIRECTIONS, PAPER_PATTERN, Tick, VlsLaw, VlsLawConfig,
    clip_scalar, feedforward_torques, sagittal_pose_error)

CONTROLLER_MODES = ("paper", "augmented")


@dataclass
class VlsControllerConfig(ControllerPartsConfig, VlsLawConfig):
    """The scenario's ``controller:`` section: the law's parameters, the mode, each part's config.

    Composed, not copied: the law's fields (VlsLawConfig: ``controller.kp``,
    ``controller.hip_feedforward_amplitude_nm``, ...) and each part's config
    under its name (ControllerPartsConfig: ``controller.gravity_compensation``,
    ``controller.knee_pd``, ...) are declared once, in systems/vls_law.py and
    systems/controller_parts.py. The joint-PD gains are not here: they are the
    scenario's ``joint_pd:`` driver config (systems/joint_pd.py).
    """

    # "paper": exactly eq. 30-33 (tau = J_h^T Kp dpsi + tau_t5 + tau_w11),
    # every part and the joint-PD driver ignored. "augmented": eq. 30-33 plus
    # each part whose `enabled` flag is on.
    mode: str = "augmented"

    def law_config(self) -> VlsLawConfig:
        """The law's own config (the paper's parameters and its open choices)."""
        return VlsLawConfig(**{f.name: copy.deepcopy(getattr(self, f.name))
                               for f in dataclasses.fields(VlsLawConfig)})

    def parts_config(self) -> ControllerPartsConfig:
        """Each part's own config; a part is enabled only in augmented mode with its flag on."""
        parts = {}
        for f in dataclasses.fields(ControllerPartsConfig):
            part = copy.deepcopy(getattr(self, f.name))
            part.enabled = self.mode == "augmented" and part.enabled
            parts[f.name] = part
        return ControllerPartsConfig(**parts)

    def uses(self, part: str) -> bool:
        """True when a part is active (augmented mode and its `enabled` flag on)."""
        return self.mode == "augmented" and getattr(self, part).enabled


class AugmentedVlsController(VlsLaw):
    """The law (VlsLaw, eq. 30-33) plus the enabled named parts, 3 ms zero-order hold.

    Ports: VlsLaw's, and ``pd_desired_state`` (when the plant has joint-PD
    actuators, the joint_pd driver's, or a joint-PD part is on: trunk
    upright, knee PD): desired [q; v] of Drake's joint PD, actuator order
    [rad, rad/s]; entries of actuators without PD gains are ignored by the
    plant.

    State (named discrete groups): VlsLaw's, ``swing_start_x`` (the world x
    of the swing ankle at the last exchange [m], where the swing-foot path
    starts), with the head speed damper ``head_speed`` (its low-passed
    camera-point speed [m/s]) and, with a joint-PD part, ``posture_targets`` (the initial
    joint angles, actuator order [rad]) and the held ``pd_desired_state``.

    The torques of one update, in one place (:meth:`_add_parts`):
    u = law(tick); then for each torque part in order, u = part(u, tick).
    """

    def __init__(self, *, plant, humanoid, law_config: VlsLawConfig,
                 parts_config: ControllerPartsConfig, X_WR, gait_report_model,
                 ground_slope_rad: float = 0.0):
        super().__init__(plant=plant, humanoid=humanoid, config=law_config, X_WR=X_WR,
                         gait_report_model=gait_report_model, ground_slope_rad=ground_slope_rad)
        p = parts_config
        self._parts_config = p
        layout = HumanoidLayout(plant, humanoid)
        self._layout = layout
        # The torque parts, in the order their torques are applied.
        self.torque_parts = []
        if p.gravity_compensation.enabled:
            self.torque_parts.append(GravityCompensation(p.gravity_compensation, layout))
        self.head_speed_damping = None
        if p.head_speed_damping.enabled:
            self.head_speed_damping = HeadSpeedDamping(
                p.head_speed_damping, layout, head_body=self._law.head_body, p_BC=self._law.p_BC)
            self.torque_parts.append(self.head_speed_damping)
            # The damper's low-passed camera-point speed [m/s].
            self._head_speed_state = self.DeclareDiscreteState(1)
        if p.sole_clip.enabled:
            self.torque_parts.append(SoleClip(p.sole_clip, layout))
        if p.push_off.enabled:
            self.torque_parts.append(PushOff(
                p.push_off, layout, path_duration_s=p.swing_leg_planner.duration_s,
                lift_delay_s=p.swing_leg_planner.lift_delay_s))
        if p.swing_ankle_level.enabled:
            self.torque_parts.append(SwingAnkleLevel(p.swing_ankle_level, layout))
        if p.support_knee_spring.enabled:
            self.torque_parts.append(SupportKneeSpring(p.support_knee_spring, layout))
        # The joint-PD target parts.
        self.trunk_upright = (TrunkUpright(p.trunk_upright, layout)
                              if p.trunk_upright.enabled else None)
        self.knee_pd = (KneePd(p.knee_pd, layout,
                               path_follows_unloaded_swing=p.swing_leg_planner.enabled)
                        if p.knee_pd.enabled else None)
        self.swing_leg_planner = (SwingLegPlanner(p.swing_leg_planner, layout,
                                                  unload_fraction=p.knee_pd.unload_fraction,
                                                  ground_tan=self._law.ground_tan)
                                  if p.swing_leg_planner.enabled else None)
        self._swing_start_x_state = self.DeclareDiscreteState(1)
        self._pd_state = None
        plant_has_pd = any(plant.get_joint_actuator(index).has_controller()
                           for index in plant.GetJointActuatorIndices())
        if plant_has_pd or p.trunk_upright.enabled or p.knee_pd.enabled:
            self._posture_targets_state = self.DeclareDiscreteState(layout.nu)
            self._pd_state = self.DeclareDiscreteState(2 * layout.nu)
            self.DeclareStateOutputPort("pd_desired_state", self._pd_state)

    @property
    def parts_config(self) -> ControllerPartsConfig:
        return self._parts_config

    def head_speed(self, context) -> float:
        """The head speed damper's low-passed camera-point speed held in this system's Context [m/s]."""
        if self.head_speed_damping is None:
            raise ValueError("the head speed damper is not enabled")
        return float(context.get_discrete_state(self._head_speed_state).get_value()[0])

    def _swing_ankle_x(self, tick: Tick) -> float:
        return self._layout.foot_x(tick, tick.swing)

    def _initialize_parts(self, tick: Tick, discrete_state) -> None:
        tick.swing_start_x = self._swing_ankle_x(tick)
        if self.head_speed_damping is not None:
            # The filter starts at the first measure.
            discrete_state.get_mutable_vector(self._head_speed_state).SetAtIndex(
                0, self.head_speed_damping.camera_speed(tick))
        discrete_state.get_mutable_vector(self._swing_start_x_state).SetAtIndex(
            0, tick.swing_start_x)
        if self._pd_state is not None:
            q0 = np.zeros(self._layout.nu)
            q0[self._layout.actuator_rows] = tick.x[self._layout.actuator_q_index]
            discrete_state.get_mutable_vector(self._posture_targets_state).SetFromVector(q0)

    def _on_exchange(self, context, tick: Tick) -> None:
        tick.swing_start_x = self._swing_ankle_x(tick)

    def _write_step_memory(self, tick: Tick, discrete_state) -> None:
        super()._write_step_memory(tick, discrete_state)
        discrete_state.get_mutable_vector(self._swing_start_x_state).SetAtIndex(
            0, tick.swing_start_x)

    def _between_exchanges(self, context, tick: Tick) -> None:
        tick.swing_start_x = float(context.get_discrete_state(self._swing_start_x_state)[0])

    def _add_parts(self, u: np.ndarray, tick: Tick, discrete_state) -> float:
        """u = each torque part applied to the law's u, in order; the joint-PD targets."""
        tau_g_norm = 0.0
        for part in self.torque_parts:
            if part is self.head_speed_damping:
                speed_state = discrete_state.get_mutable_vector(self._head_speed_state)
                speed = part.filtered_speed(speed_state.GetAtIndex(0), tick, self._law.config.control_period_s)
                speed_state.SetAtIndex(0, speed)
                norm = part.add_to(u, tick, speed=speed)
            else:
                norm = part.add_to(u, tick)
            if norm is not None:
                tau_g_norm = norm
        if self._pd_state is not None:
            discrete_state.set_value(self._pd_state, self.pd_desired_state(
                tick, discrete_state.get_value(self._posture_targets_state)))
        return tau_g_norm

    def pd_desired_state(self, tick: Tick, posture_targets) -> np.ndarray:
        """Desired [q; v] (actuator order) of Drake's joint PD at this tick.

        Every actuator's target starts at its initial angle at rest
        (posture_targets); the trunk, knee and swing-leg parts then write theirs.
        """
        layout = self._layout
        desired = np.zeros(2 * layout.nu)
        rows = layout.actuator_rows
        desired[rows] = np.asarray(posture_targets)[rows]
        if self.trunk_upright is not None:
            self.trunk_upright.write_sampled(desired, tick)
        if self.knee_pd is not None:
            self.knee_pd.write_targets(desired, tick)
        if self.swing_leg_planner is not None:
            self.swing_leg_planner.write_targets(desired, tick)
        if self.trunk_upright is not None:
            self.trunk_upright.write_targets(desired, tick)
        return desired


def make_vls_controller(*, plant, humanoid, config: "VlsControllerConfig", X_WR,
                        gait_report_model, ground_slope_rad: float = 0.0):
    """The controller LeafSystem of a scenario's controller config.

    ``ground_slope_rad``: the scenario's ground slope [rad], which the
    controller assumes when ``config.assumed_ground`` is "scenario".

    ``mode: paper``: systems.vls_law.VlsLaw (eq. 30-33 and nothing else);
    ``mode: augmented``: AugmentedVlsController with the parts whose switch is on.
    """
    if config.mode not in CONTROLLER_MODES:
        raise ValueError(f"controller.mode '{config.mode}' not in {CONTROLLER_MODES}")
    if config.mode == "paper":
        return VlsLaw(plant=plant, humanoid=humanoid, config=config.law_config(), X_WR=X_WR,
                      gait_report_model=gait_report_model, ground_slope_rad=ground_slope_rad)
    return AugmentedVlsController(
        plant=plant, humanoid=humanoid, law_config=config.law_config(),
        parts_config=config.parts_config(), X_WR=X_WR, gait_report_model=gait_report_model,
        ground_slope_rad=ground_slope_rad)


__all__ = [
    "VlsControllerConfig", "AugmentedVlsController", "make_vls_controller", "VlsLaw", "ASSUMED_GROUNDS",
    "VlsLawConfig", "sagittal_pose_error", "feedforward_torques", "clip_scalar",
    "PAPER_PATTERN", "HIP_FEEDFORWARD_DIRECTIONS", "SWING_KNEE_EXTEND_REFERENCES",
    "SOLE_TORQUE_LOADS", "SWING_FOOT_VERTICAL_PROFILES", "DESIRED_HEAD_RULES",
    "CONTROLLER_MODES",
]
