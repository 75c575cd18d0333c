"""Support-rooted dynamics of the humanoid: the paper's serial chain.

The paper models the humanoid as a manipulator rooted at the support foot
(joint q1 = toe pivot, q2..q18 the actuated joints). Drake simulates the
free sagittal model instead (base_x, base_z, base_pitch + 17 joints). This
module eliminates the base through the support foot's sagittal contact
constraints and returns the chain's mass matrix, gravity, bias and
Jacobians in the paper's coordinates.

Foot flat (toe_pivot=False): the support foot's pitch and the x, z of its
toe point are fixed, three constraints; the chain coordinates are the 17
joints in the paper's order q2..q18.

Heel off (toe_pivot=True): only the toe point's x, z are fixed; the foot's
pitch angle about the toe line becomes coordinate q1 ("toe_pivot", zero when
flat, positive when the heel is raised), 18 chain coordinates.

With A v = S v_c the active constraints (rows pitch, x, z of the toe
point's spatial velocity, A = J_toe), the base velocity is solved from the
3x3 base block (always invertible: base_x, base_z, base_pitch move the toe
point along x, z and turn it about y), which gives v = T v_c. The chain's
equation of motion is

    M_c v_c' + bias = gravity + tau_chain,
    M_c = T^T M T,   gravity = T^T tau_g,   bias = T^T (C(q, v) v + M T' v_c),

where tau_g is Drake's generalized gravity force (on the right-hand side,
the paper's -g(q)), C(q, v) v Drake's bias term and T' v_c = the base
acceleration that keeps the toe point's bias acceleration J_toe' v from
moving it: T' v_c = [-A_b^-1 (J_toe' v)_rows ; 0]. Joint damping D is not
included (the paper's D q' term: the joints' Table 1 damping, in the
plant). Joint torques map one to one: the chain force of joint k is the
actuator torque of joint k, and the toe pivot's chain force from the
actuators is identically zero (tau_1 = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from models.humanoid import (
    BASE_JOINT_NAMES,
    SIDES,
    HumanoidModel,
    paper_joint_names,
)

TOE_PIVOT_COORDINATE = "toe_pivot"
# Rows of a spatial velocity [w; v] (Drake's order) by name.
_ROW_INDEX = {"roll": 0, "pitch": 1, "yaw": 2, "x": 3, "y": 4, "z": 5}


@dataclass
class SupportRootedChain:
    """The support-rooted chain at one configuration.

    support_side: "left" or "right".
    toe_pivot: True if q1 (the support toe pivot) is a coordinate.
    coordinate_names: ("toe_pivot",) when toe_pivot, then the 17 joint names
        in the paper's order q2..q18.
    q, v: the chain coordinates [rad] and velocities [rad/s]; the toe pivot
        angle is the support foot's pitch (zero when flat).
    T: (nv, nc), v_plant = T @ v_chain (plant velocity order).
    M: (nc, nc) = T^T M T [kg m^2].
    gravity: (nc,) generalized gravity force T^T tau_g [N m] (right-hand
        side: M v' + bias = gravity + tau).
    bias: (nc,) T^T (C v + M T' v_c) [N m].
    """
    support_side: str
    toe_pivot: bool
    coordinate_names: tuple[str, ...]
    q: np.ndarray
    v: np.ndarray
    T: np.ndarray
    M: np.ndarray
    gravity: np.ndarray
    bias: np.ndarray
    _plant: MultibodyPlant = field(repr=False)
    _context: object = field(repr=False)
    _actuator_columns: np.ndarray = field(repr=False)

    def jacobian(self, frame: Frame, p_FoFp=(0.0, 0.0, 0.0),
                 rows=("pitch", "x", "z")) -> np.ndarray:
        """J_c = J T: (len(rows), nc), point Fp of `frame`, world frame.

        rows are chosen from ("roll", "pitch", "yaw", "x", "y", "z"): angular
        velocity components (about world x, y, z) and the point's
        translational velocity components.
        """
        try:
            index = [_ROW_INDEX[r] for r in rows]
        except KeyError as e:
            raise ValueError(f"unknown Jacobian row {e.args[0]!r}; choose from "
                             f"{tuple(_ROW_INDEX)}") from None
        J = self._plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, frame,
            np.asarray(p_FoFp, dtype=float).reshape(3, 1),
            self._plant.world_frame(), self._plant.world_frame())
        return J[index, :] @ self.T

    def actuation_from_chain(self, tau_chain) -> np.ndarray:
        """Chain torques -> the humanoid's actuation vector.

        The result is in the order of the humanoid's actuation input port
        (plant.GetJointActuatorIndices(model_instance)). With toe_pivot the
        first (q1) entry is dropped: the toe carries no torque.
        """
        tau_chain = np.asarray(tau_chain, dtype=float)
        if tau_chain.shape != (len(self.coordinate_names),):
            raise ValueError(f"tau_chain must have shape "
                             f"({len(self.coordinate_names)},), got "
                             f"{tau_chain.shape}")
        joints = tau_chain[1:] if self.toe_pivot else tau_chain
        u = np.zeros(len(self._actuator_columns))
        u[:] = joints[self._actuator_columns]
        return u


class SupportRootedDynamics:
    """Computes SupportRootedChain from the free sagittal humanoid plant.

    plant: a finalized MultibodyPlant holding `humanoid` added with
        weld_foot=None (the planar base chain).
    """

    def __init__(self, plant: MultibodyPlant, humanoid: HumanoidModel):
        if not plant.is_finalized():
            raise ValueError("SupportRootedDynamics needs a finalized plant")
        if humanoid.weld_foot is not None:
            raise ValueError("SupportRootedDynamics needs the free humanoid "
                             "(add_humanoid(..., weld_foot=None))")
        self._plant = plant
        self._humanoid = humanoid
        instance = humanoid.model_instance
        self._base_v = np.array([
            plant.GetJointByName(name, instance).velocity_start()
            for name in BASE_JOINT_NAMES])
        self._scratch = plant.CreateDefaultContext()
        self._feet = {side: plant.GetBodyByName(f"{side}_foot", instance)
                      .body_frame() for side in SIDES}
        # Per support side: paper-ordered joint names and velocity indices,
        # and for each humanoid actuator its column among the 17 joints.
        actuators = [plant.get_joint_actuator(i)
                     for i in plant.GetJointActuatorIndices(instance)]
        self._layout = {}
        for side in SIDES:
            names = tuple(paper_joint_names(side)[k] for k in range(2, 19))
            v_index = np.array([
                plant.GetJointByName(n, instance).velocity_start()
                for n in names])
            column = {n: k for k, n in enumerate(names)}
            act_cols = np.array([column[a.joint().name()] for a in actuators])
            self._layout[side] = (names, v_index, act_cols)

    def Calc(self, plant_context, support_side: str,
             toe_pivot: bool) -> SupportRootedChain:
        """The chain at the context's q and at the chain velocities implied
        by its v (joint rates; the support foot's pitch rate if toe_pivot).

        The base velocity is replaced by the constraint-consistent one
        before evaluating C v and J' v, so the context need not satisfy the
        constraints exactly.
        """
        if support_side not in SIDES:
            raise ValueError(f"support_side must be one of {SIDES}, got "
                             f"{support_side!r}")
        plant = self._plant
        names, v_index, act_cols = self._layout[support_side]
        foot = self._feet[support_side]
        p_FootToe = self._humanoid.p_FootToe.reshape(3, 1)
        world = plant.world_frame()
        context = self._scratch
        q_full = plant.GetPositions(plant_context)
        v_full = plant.GetVelocities(plant_context)
        plant.SetPositions(context, q_full)
        nv = plant.num_velocities()

        J_toe = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, foot, p_FootToe, world, world)
        A = J_toe[[1, 3, 5], :]           # pitch, x, z
        A_b_inv = np.linalg.inv(A[:, self._base_v])
        A_j = A[:, v_index]
        nc = 17 + (1 if toe_pivot else 0)
        offset = 1 if toe_pivot else 0
        T = np.zeros((nv, nc))
        T[v_index, offset + np.arange(17)] = 1.0
        T[np.ix_(self._base_v, offset + np.arange(17))] = -A_b_inv @ A_j
        if toe_pivot:
            T[self._base_v, 0] = A_b_inv[:, 0]

        R_WF = plant.CalcRelativeTransform(context, world, foot).rotation()
        R = R_WF.matrix()
        q_chain = q_full[[plant.GetJointByName(
            n, self._humanoid.model_instance).position_start() for n in names]]
        v_chain = v_full[v_index]
        if toe_pivot:
            q_chain = np.concatenate([[np.arctan2(R[0, 2], R[0, 0])], q_chain])
            v_chain = np.concatenate([[A[0] @ v_full], v_chain])
        v_consistent = T @ v_chain
        plant.SetVelocities(context, v_consistent)

        M_full = plant.CalcMassMatrix(context)
        Cv = plant.CalcBiasTerm(context)
        tau_g = plant.CalcGravityGeneralizedForces(context)
        Jdot_v = plant.CalcBiasSpatialAcceleration(
            context, JacobianWrtVariable.kV, foot, p_FootToe, world,
            world).get_coeffs()[[1, 3, 5]]
        Tdot_v = np.zeros(nv)
        # The pitch row's bias is zero (a sum of rates about one fixed
        # axis); keeping it costs nothing and covers round-off.
        Tdot_v[self._base_v] = -A_b_inv @ Jdot_v
        M = T.T @ M_full @ T
        coordinate_names = ((TOE_PIVOT_COORDINATE,) if toe_pivot else ()) + names
        return SupportRootedChain(
            support_side=support_side, toe_pivot=bool(toe_pivot),
            coordinate_names=coordinate_names, q=q_chain, v=v_chain, T=T,
            M=0.5 * (M + M.T), gravity=T.T @ tau_g,
            bias=T.T @ (Cv + M_full @ Tdot_v),
            _plant=plant, _context=context.Clone(),
            _actuator_columns=act_cols)
