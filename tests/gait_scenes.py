"""Physical scenes for the gait-state tests: the humanoid on the ground, held by Drake's joint PD.

One diagram (plant + scene graph + gait-state systems) is built once and reused
for every scene: a scene is an initial state [q0; v0], the joint PD's desired
state (fixed, or changed by a list of timed commands: a ramp that lowers a
foot, extends a leg, lifts a knee) and a constant gravity feed-forward of the
initial posture. Postures are solved numerically: the support foot is placed
flat or pitched about its toe (or heel) with its lowest contact point on the
ground, the swing foot is placed by a small Newton solve of its three leg
joints, and the support ankle is chosen so that the centre of mass lies over a
requested point. Options: a slippery floor under the left foot (to make it
slide), collision spheres on head and upper body (to fall on), an extra foot
sphere unknown to the model's heel/toe lists.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable, PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from models.humanoid import SIDES, add_ground, add_humanoid, other_side
from systems.gait_state import GaitStateParams, GaitStateSystem

LEG_JOINTS = ("hip", "knee", "ankle")


def _contact_properties(table, friction) -> ProximityProperties:
    """Point-contact properties like the project's ground (stiffness, dissipation, SAP relaxation
    time from the humanoid's parameter table) with the given Coulomb friction."""
    properties = ProximityProperties()
    AddContactMaterial(dissipation=table.hunt_crossley_dissipation, point_stiffness=table.point_contact_stiffness,
                       friction=CoulombFriction(friction, friction), properties=properties)
    properties.AddProperty("material", "relaxation_time", table.relaxation_time)
    return properties


def _pitch_of(R) -> float:
    """Angle about +y of a rotation that is a pure pitch."""
    M = R.matrix()
    return float(np.arctan2(M[0, 2], M[0, 0]))


@dataclass(frozen=True)
class SwingFootTarget:
    """Where the swing foot goes: foot-frame origin x [m] (world), the height
    of its lowest contact-sphere point [m] and its pitch [rad] (+ = toe down)."""

    x: float
    lowest_height: float
    pitch: float


@dataclass(frozen=True)
class Posture:
    """A posture of the humanoid (see module doc).

    support_side: the foot that carries the body.
    support_pitch: world pitch of the support foot (+ toe down: heel raised,
        - heel down: toe raised); its lowest contact point touches z = 0 at
        the sphere nearest the ground.
    joints: joint angles [rad] (others 0); the swing leg's are overwritten
        when swing is given, the support ankle when com_x is given.
    swing: target of the swing foot, or None to keep joints as given.
    com_x: desired world x of the centre of mass, or None.
    support_depth: initial penetration of the support foot [m].
    """

    support_side: str
    support_pitch: float = 0.0
    joints: Mapping[str, float] = field(default_factory=dict)
    swing: SwingFootTarget | None = None
    com_x: float | None = None
    support_depth: float = 0.0


class GaitScenes:
    """The humanoid on a ground half-space, Drake joint PD on every actuator,
    and one GaitStateSystem per entry of gait_params (system name -> params).
    leg_gains: side -> (kp, kd) of that leg's hip, knee and ankle (default (2000, 50)).
    left_floor_friction: None for the project's ground half-space (friction 0.7); a number
        for a floor made of two boxes with their tops at z = 0, the half y < 0 (under the right
        foot) with friction 0.7 and the half y > 0 (under the left foot) with this friction:
        a slippery patch on which the left foot slides (same contact stiffness and relaxation
        time as the project's ground).
    body_collision: also give the head (its sphere) and the upper body (two spheres along its
        axis) collision geometry, so that a robot that falls touches the floor with them (the
        model itself has body collision geometry too; these extra spheres remain for
        scenes that want more contact points on the trunk).
    extra_heel_sphere: one more contact sphere on the left foot, midway between its two heel
        spheres, that is in neither HumanoidModel.heel_geometries nor toe_geometries."""

    def __init__(self, gait_params: Mapping[str, GaitStateParams], *, time_step: float = 1e-3,
                 leg_gains: Mapping[str, tuple[float, float]] | None = None,
                 trunk_gains=(2000.0, 50.0), arm_gains=(200.0, 5.0), left_floor_friction: float | None = None,
                 body_collision: bool = False, extra_heel_sphere: bool = False):
        builder = DiagramBuilder()
        config = MultibodyPlantConfig(
            time_step=time_step, discrete_contact_approximation="sap", contact_model="point")
        plant, scene_graph = AddMultibodyPlant(config, builder)
        humanoid = add_humanoid(plant)
        if left_floor_friction is None:
            add_ground(plant)
        else:
            for name, y_center, friction in (("floor_right", -5.0, 0.7), ("floor_left", 5.0, left_floor_friction)):
                properties = _contact_properties(humanoid.params, friction)
                plant.RegisterCollisionGeometry(
                    plant.world_body(), RigidTransform([0.0, y_center, -0.5]), Box(20.0, 10.0, 1.0), name,
                    properties)
        instance = humanoid.model_instance
        if body_collision:
            properties = _contact_properties(humanoid.params, 0.7)
            for body_name, z, radius in (("head", 0.12, 0.12), ("upper_body", 0.1, 0.1), ("upper_body", 0.3, 0.1)):
                plant.RegisterCollisionGeometry(
                    plant.GetBodyByName(body_name, instance), RigidTransform([0.0, 0.0, z]), Sphere(radius),
                    f"{body_name}_test_collision_{z}", properties)
        if extra_heel_sphere:
            properties = _contact_properties(humanoid.params, 0.7)
            radius = humanoid.params.contact_sphere_radius
            self.extra_heel_sphere = plant.RegisterCollisionGeometry(
                plant.GetBodyByName("left_foot", instance),
                RigidTransform(humanoid.p_FootHeel + np.array([0.0, 0.0, radius])), Sphere(radius),
                "left_heel_extra_test_sphere", properties)
        for name in humanoid.actuated_joint_names:
            actuator = plant.GetJointActuatorByName(name, instance)
            if any(name.endswith(leg) for leg in LEG_JOINTS):
                side = name.split("_")[0]
                p, d = (leg_gains or {}).get(side, (2000.0, 50.0))
            elif any(key in name for key in ("shoulder", "elbow", "wrist")):
                p, d = arm_gains
            else:
                p, d = trunk_gains
            actuator.set_controller_gains(PdControllerGains(p=p, d=d))
        plant.Finalize()
        self.gait_systems = {}
        for system_name, params in gait_params.items():
            system = builder.AddNamedSystem(system_name, GaitStateSystem(plant, humanoid, params))
            builder.Connect(plant.get_contact_results_output_port(), system.get_contact_results_input_port())
            builder.Connect(plant.get_state_output_port(), system.get_state_input_port())
            self.gait_systems[system_name] = system
        self.diagram = builder.Build()
        self.diagram.set_name("gait_scenes")
        self.plant = plant
        self.scene_graph = scene_graph
        self.humanoid = humanoid
        self.simulator = Simulator(self.diagram)
        self._scratch = plant.CreateDefaultContext()
        self._references = {}
        inspector = scene_graph.model_inspector()
        self._foot_spheres = {}
        for side in SIDES:
            spheres = []
            for geometry_id in plant.GetCollisionGeometriesForBody(self.foot_body(side)):
                shape = inspector.GetShape(geometry_id)
                assert isinstance(shape, Sphere)
                spheres.append((inspector.GetPoseInFrame(geometry_id).translation(), shape.radius()))
            self._foot_spheres[side] = spheres
        self.actuated_joints = [plant.GetJointByName(name, instance) for name in humanoid.actuated_joint_names]
        self.actuator_joints = [
            plant.get_joint_actuator(index).joint() for index in plant.GetJointActuatorIndices(instance)]

    # --- kinematics helpers -------------------------------------------------------------------
    def joint(self, name):
        return self.plant.GetJointByName(name, self.humanoid.model_instance)

    def foot_body(self, side):
        return self.plant.GetBodyByName(f"{side}_foot", self.humanoid.model_instance)

    def sphere_bottoms(self, context, side) -> np.ndarray:
        """World positions (n x 3) of the lowest points of a foot's contact spheres (heel, heel, toe, toe,
        then any extra sphere)."""
        X_WF = self.plant.EvalBodyPoseInWorld(context, self.foot_body(side))
        points = []
        for p_FS, radius in self._foot_spheres[side]:
            points.append(X_WF.multiply(p_FS) - np.array([0.0, 0.0, radius]))
        return np.array(points)

    def contact_point_velocity(self, context, side) -> np.ndarray:
        """World velocities (n x 3) of the foot's material points at its sphere bottoms."""
        X_WF = self.plant.EvalBodyPoseInWorld(context, self.foot_body(side))
        V_WF = self.plant.EvalBodySpatialVelocityInWorld(context, self.foot_body(side))
        velocities = []
        for p_WP in self.sphere_bottoms(context, side):
            velocities.append(V_WF.Shift(p_WP - X_WF.translation()).translational())
        return np.array(velocities)

    def _set_joints(self, context, joints):
        for joint in self.actuated_joints:
            joint.set_angle(context, float(joints.get(joint.name(), 0.0)))

    def _place_support(self, context, posture: Posture):
        base_x, base_z, base_pitch = (self.joint(n) for n in ("base_x", "base_z", "base_pitch"))
        base_x.set_translation(context, 0.0)
        base_z.set_translation(context, 0.0)
        base_pitch.set_angle(context, 0.0)
        foot = self.foot_body(posture.support_side)
        pitch0 = _pitch_of(self.plant.EvalBodyPoseInWorld(context, foot).rotation())
        base_pitch.set_angle(context, posture.support_pitch - pitch0)
        bottoms = self.sphere_bottoms(context, posture.support_side)
        lowest = bottoms[np.argmin(bottoms[:, 2])]
        base_z.set_translation(context, -lowest[2] - posture.support_depth)
        # Support foot's toe line at x = 0 for flat or toe-down feet, heel line for heel-down.
        reference = bottoms[2:, 0].mean() if posture.support_pitch >= 0.0 else bottoms[:2, 0].mean()
        base_x.set_translation(context, -reference)

    def _solve_swing(self, context, posture: Posture):
        target = posture.swing
        side = other_side(posture.support_side)
        joints = [self.joint(f"{side}_{name}") for name in LEG_JOINTS]
        foot = self.foot_body(side)

        def residual():
            X_WF = self.plant.EvalBodyPoseInWorld(context, foot)
            lowest = self.sphere_bottoms(context, side)[:, 2].min()
            return np.array([X_WF.translation()[0] - target.x, lowest - target.lowest_height,
                             _pitch_of(X_WF.rotation()) - target.pitch])

        for joint, guess in zip(joints, (-0.3, 0.6, -0.3)):
            if joint.name() not in posture.joints:
                joint.set_angle(context, guess)  # a bent knee, away from the straight-leg singularity
        for _ in range(50):
            r = residual()
            if np.max(np.abs(r)) < 1e-9:
                break
            angles = np.array([j.get_angle(context) for j in joints])
            J = np.zeros((3, 3))
            for k, j in enumerate(joints):
                j.set_angle(context, angles[k] + 1e-6)
                J[:, k] = (residual() - r) / 1e-6
                j.set_angle(context, angles[k])
            step = np.linalg.lstsq(J, r, rcond=None)[0]
            angles = angles - step * min(1.0, 0.3 / max(np.max(np.abs(step)), 1e-12))
            for k, j in enumerate(joints):
                j.set_angle(context, float(angles[k]))
        if np.max(np.abs(residual())) > 1e-5:
            raise RuntimeError(f"swing foot target {target} not reached, residual {residual()}")

    def positions(self, posture: Posture) -> np.ndarray:
        """Full plant q for a posture."""
        context = self._scratch
        joints = dict(posture.joints)
        self._set_joints(context, joints)
        ankle = self.joint(f"{posture.support_side}_ankle")

        def place_all():
            self._place_support(context, posture)
            if posture.swing is not None:
                self._solve_swing(context, posture)
                self._place_support(context, posture)  # the swing leg does not move the support foot

        place_all()
        if posture.com_x is not None:
            for _ in range(30):
                error = self.plant.CalcCenterOfMassPositionInWorld(context)[0] - posture.com_x
                if abs(error) < 1e-6:
                    break
                a0 = ankle.get_angle(context)
                ankle.set_angle(context, a0 + 1e-5)
                place_all()
                slope = (self.plant.CalcCenterOfMassPositionInWorld(context)[0] - posture.com_x - error) / 1e-5
                ankle.set_angle(context, a0 - error / slope)
                place_all()
            else:
                raise RuntimeError("centre of mass target not reached")
        return self.plant.GetPositions(context).copy()

    def joint_positions(self, q) -> np.ndarray:
        """Actuated joint positions in actuator order from a full q."""
        self.plant.SetPositions(self._scratch, q)
        return np.array([joint.get_angle(self._scratch) for joint in self.actuator_joints])

    def _rooted_reference(self, support_side):
        """A plant with the humanoid pinned at the support toe line (weld_foot, toe_pivot)."""
        if support_side not in self._references:
            plant = MultibodyPlant(0.0)
            model = add_humanoid(plant, weld_foot=support_side, toe_pivot=True)
            plant.Finalize()
            self._references[support_side] = (plant, model, plant.CreateDefaultContext())
        return self._references[support_side]

    def gravity_feedforward(self, q, support_side=None) -> np.ndarray:
        """Actuator efforts (actuator order) holding the posture q statically against gravity.

        support_side None: cancels the free-floating generalized gravity forces (each joint holds
        its distal subtree: right for a leg in the air). Otherwise: the gravity torques of the same
        posture in a reference model pinned at that foot's toe line with the foot at its actual
        pitch, i.e. the support leg carries the whole body (single support)."""
        self.plant.SetPositions(self._scratch, q)
        if support_side is None:
            tau_g = self.plant.CalcGravityGeneralizedForces(self._scratch)
            return np.array([-tau_g[joint.velocity_start()] for joint in self.actuator_joints])
        plant, model, context = self._rooted_reference(support_side)
        pitch = _pitch_of(self.plant.EvalBodyPoseInWorld(self._scratch, self.foot_body(support_side)).rotation())
        plant.GetJointByName("toe_pivot", model.model_instance).set_angle(context, pitch)
        for joint in self.actuator_joints:
            plant.GetJointByName(joint.name(), model.model_instance).set_angle(context, joint.get_angle(self._scratch))
        tau_g = plant.CalcGravityGeneralizedForces(context)
        return np.array([-tau_g[plant.GetJointByName(joint.name(), model.model_instance).velocity_start()]
                         for joint in self.actuator_joints])

    def com(self, q) -> np.ndarray:
        self.plant.SetPositions(self._scratch, q)
        return self.plant.CalcCenterOfMassPositionInWorld(self._scratch)

    # --- simulation ---------------------------------------------------------------------------
    def run(self, q0, v0=None, *, q_desired=None, v_desired=None, duration=0.2, sample_period=1e-3,
            probe=None, support_side=None, commands=()):
        """Simulates from [q0; v0] with the joint PD holding q_desired (actuator order; default the
        joints of q0) and v_desired (default 0), plus gravity_feedforward(q0, support_side). commands: (time, q_desired, v_desired) changes of the
        PD's desired state during the run (a step command). Returns one sample per sample_period
        after t = 0: dict(time, reports={system name: GaitReport}, probe=probe(plant_context) or None).
        """
        plant = self.plant
        context = self.diagram.CreateDefaultContext()
        plant_context = plant.GetMyMutableContextFromRoot(context)
        plant.SetPositions(plant_context, q0)
        plant.SetVelocities(plant_context, np.zeros(plant.num_velocities()) if v0 is None else v0)
        qd = self.joint_positions(q0) if q_desired is None else np.asarray(q_desired, dtype=float)
        vd = np.zeros_like(qd) if v_desired is None else np.asarray(v_desired, dtype=float)
        desired_port = plant.get_desired_state_input_port(self.humanoid.model_instance)
        desired_port.FixValue(plant_context, np.concatenate([qd, vd]))
        # Feed-forward: the gravity torques of the initial posture (see gravity_feedforward), so
        # that the PD holds the posture without sagging.
        plant.get_actuation_input_port(self.humanoid.model_instance).FixValue(
            plant_context, self.gravity_feedforward(q0, support_side))
        self.simulator.reset_context(context)
        self.simulator.Initialize()
        pending = sorted(commands, key=lambda command: command[0])
        samples = []
        steps = int(round(duration / sample_period))
        for k in range(1, steps + 1):
            while pending and pending[0][0] <= context.get_time() + 1e-12:
                _, qd, vd = pending.pop(0)
                vd = np.zeros_like(qd) if vd is None else vd
                desired_port.FixValue(plant_context, np.concatenate([qd, vd]))
            self.simulator.AdvanceTo(k * sample_period)
            reports = {name: system.get_gait_report_output_port().Eval(system.GetMyContextFromRoot(context))
                       for name, system in self.gait_systems.items()}
            samples.append(dict(time=context.get_time(), reports=reports,
                                probe=probe(plant_context) if probe is not None else None))
        return samples

    def swing_velocity(self, q, side, vx, *, vz=0.0) -> np.ndarray:
        """Plant v (rest of the body still) that moves the foot `side` at (vx, vz) [m/s] in world
        without turning it, through its hip, knee and ankle velocities."""
        plant, context = self.plant, self._scratch
        plant.SetPositions(context, q)
        plant.SetVelocities(context, np.zeros(plant.num_velocities()))
        foot = self.foot_body(side)
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, foot.body_frame(), np.zeros(3),
            plant.world_frame(), plant.world_frame())
        columns = [self.joint(f"{side}_{name}").velocity_start() for name in LEG_JOINTS]
        A = J[[1, 3, 5]][:, columns]  # pitch rate, x, z
        leg_v = np.linalg.solve(A, np.array([0.0, vx, vz]))
        v = np.zeros(plant.num_velocities())
        v[columns] = leg_v
        return v

    def landing(self, *, support_pitch, swing_x, swing_pitch, com_x, joints, hover=0.005, press=0.001,
                settle=0.1, descend=0.06, duration=0.25, support_side="right", probe=None):
        """A landing: the swing foot held `hover` above the ground for `settle` s, then lowered by
        the joint PD's desired state (one command per millisecond, a ramp over `descend` s) to
        `press` below the ground, where the ground stops it."""
        def posture(height):
            return Posture(support_side, support_pitch=support_pitch, joints=joints, com_x=com_x,
                           swing=SwingFootTarget(x=swing_x, lowest_height=height, pitch=swing_pitch))

        q0 = self.positions(posture(hover))
        n = max(1, int(round(descend / 1e-3)))
        commands = [(settle + k * 1e-3, self.joint_positions(self.positions(posture(hover - (hover + press) * k / n))),
                     None) for k in range(1, n + 1)]
        return self.run(q0, duration=duration, commands=commands, probe=probe, support_side=support_side)
