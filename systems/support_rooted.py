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

Cost: Calc evaluates only what every caller needs (the support toe's
Jacobian, T, q and v of the chain); M, gravity and bias are evaluated on
first access and cached on the chain, so a caller that needs only
Jacobians and gravity (the VLS controller) or only T (the DRM monitor)
does not pay for the mass matrix and the bias term.

Contexts: SupportRootedDynamics holds no context of its own (only the
plant and constant index layouts), so it may be used by several systems.
Calc reads the caller's plant context, and the chain evaluates its
Jacobians, M and gravity in that same context, so that the kinematics the
caller's context has already computed (body poses, its cache) are reused,
not recomputed in a scratch copy. A system keeps that plant context in a
cache entry of its own Context (as Drake's InverseDynamics does), filled
from its state input once per tick. If the caller's context has moved to
other positions before a lazy quantity is asked for, the chain evaluates in
a private context at its own positions instead (same numbers); the bias
term, which needs the constraint-consistent velocities, always evaluates
in a private context (the caller's context is never written).
"""

from __future__ import annotations

import numpy as np

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from models.humanoid import (
    BASE_JOINT_NAMES,
    SIDES,
    HumanoidModel,
    paper_joint_names,
)
from systems import lapack_kernels

TOE_PIVOT_COORDINATE = "toe_pivot"
# Rows of a spatial velocity [w; v] (Drake's order) by name.
_ROW_INDEX = {"roll": 0, "pitch": 1, "yaw": 2, "x": 3, "y": 4, "z": 5}
# Rows pitch, x, z of the support toe's spatial velocity (the constraints).
_CONSTRAINT_ROWS = [1, 3, 5]
# The same rows as a slice (a view: the base block, the joint block and the
# pitch row taken from it are the same values, in the same layouts, as from
# the list-indexed copy).
_CONSTRAINT_ROW_SLICE = slice(1, 6, 2)
assert list(range(6))[_CONSTRAINT_ROW_SLICE] == _CONSTRAINT_ROWS
# Row index arrays already built, by rows tuple (see _row_index).
_ROW_INDEX_CACHE = {}


def _row_index(rows) -> np.ndarray:
    """Indices of `rows` in a spatial velocity, as an int array.

    Indexing with it gives the same (C-contiguous) copy as indexing with the
    list of the same indices. Cached by rows when rows is a tuple.
    """
    if type(rows) is tuple:
        index = _ROW_INDEX_CACHE.get(rows)
        if index is not None:
            return index
    try:
        index = np.array([_ROW_INDEX[r] for r in rows], dtype=np.intp)
    except KeyError as e:
        raise ValueError(f"unknown Jacobian row {e.args[0]!r}; choose from "
                         f"{tuple(_ROW_INDEX)}") from None
    if type(rows) is tuple:
        _ROW_INDEX_CACHE[rows] = index
    return index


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

    M, gravity and bias are evaluated on first access (then cached); the
    chain is made by SupportRootedDynamics.Calc, not by callers.
    """

    def __init__(self, *, support_side: str, toe_pivot: bool,
                 coordinate_names: tuple[str, ...], q: np.ndarray,
                 v: np.ndarray, T: np.ndarray, dynamics: SupportRootedDynamics,
                 q_plant: np.ndarray, A_b_inv: np.ndarray,
                 actuator_columns: np.ndarray, plant_context):
        self.support_side = support_side
        self.toe_pivot = toe_pivot
        self.coordinate_names = coordinate_names
        self.q = q
        self.v = v
        self.T = T
        self._dynamics = dynamics
        self._q_plant = q_plant
        self._v_plant = None          # T @ v, the constraint-consistent v
        self._A_b_inv = A_b_inv
        self._actuator_columns = actuator_columns
        self._plant_context = plant_context  # the caller's (read only)
        self._private_context = None       # at q_plant (and T v), made on demand
        self._q_plant_bytes = None
        self._M_full = None
        self._M = None
        self._gravity = None
        self._bias = None

    def __repr__(self) -> str:
        return (f"SupportRootedChain(support_side={self.support_side!r}, "
                f"toe_pivot={self.toe_pivot!r}, "
                f"coordinate_names={self.coordinate_names!r}, q={self.q!r}, "
                f"v={self.v!r})")

    # ------------------------------------------------------- lazy dynamics
    def _context(self, *, velocities: bool = False):
        """A plant context at the chain's q (and its consistent v if asked).

        The caller's context while it still holds the chain's positions and
        no velocities are needed; otherwise a private context of the chain.
        """
        plant = self._dynamics._plant
        if not velocities:
            # Bitwise the same positions (cheaper than np.array_equal; a -0.0
            # against 0.0 only sends the chain to its private context).
            if self._q_plant_bytes is None:
                self._q_plant_bytes = self._q_plant.tobytes()
            if plant.GetPositions(self._plant_context).tobytes() == self._q_plant_bytes:
                return self._plant_context
        context = self._private_context
        if context is None:
            context = self._private_context = plant.CreateDefaultContext()
            plant.SetPositions(context, self._q_plant)
        if velocities and self._v_plant is None:
            self._v_plant = self.T @ self.v
            plant.SetVelocities(context, self._v_plant)
        return context

    def _mass_matrix_full(self) -> np.ndarray:
        if self._M_full is None:
            context = self._context()
            self._M_full = self._dynamics._plant.CalcMassMatrix(context)
        return self._M_full

    @property
    def M(self) -> np.ndarray:
        """(nc, nc) = T^T M T [kg m^2]."""
        if self._M is None:
            T = self.T
            M = T.T @ self._mass_matrix_full() @ T
            self._M = 0.5 * (M + M.T)
        return self._M

    @property
    def gravity(self) -> np.ndarray:
        """(nc,) generalized gravity force T^T tau_g [N m]."""
        if self._gravity is None:
            context = self._context()
            tau_g = self._dynamics._plant.CalcGravityGeneralizedForces(context)
            self._gravity = self.T.T @ tau_g
        return self._gravity

    @property
    def bias(self) -> np.ndarray:
        """(nc,) T^T (C v + M T' v_c) [N m], at the constraint-consistent v."""
        if self._bias is None:
            dynamics = self._dynamics
            plant = dynamics._plant
            M_full = self._mass_matrix_full()
            context = self._context(velocities=True)
            Cv = plant.CalcBiasTerm(context)
            world = plant.world_frame()
            Jdot_v = plant.CalcBiasSpatialAcceleration(
                context, JacobianWrtVariable.kV,
                dynamics._feet[self.support_side], dynamics._p_FootToe, world,
                world).get_coeffs()[_CONSTRAINT_ROWS]
            Tdot_v = np.zeros(plant.num_velocities())
            # The pitch row's bias is zero (a sum of rates about one fixed
            # axis); keeping it costs nothing and covers round-off.
            Tdot_v[dynamics._base_v] = -self._A_b_inv @ Jdot_v
            self._bias = self.T.T @ (Cv + M_full @ Tdot_v)
        return self._bias

    # ------------------------------------------------------------- methods
    def jacobian(self, frame: Frame, p_FoFp=(0.0, 0.0, 0.0),
                 rows=("pitch", "x", "z")) -> np.ndarray:
        """J_c = J T: (len(rows), nc), point Fp of `frame`, world frame.

        rows are chosen from ("roll", "pitch", "yaw", "x", "y", "z"): angular
        velocity components (about world x, y, z) and the point's
        translational velocity components.
        """
        index = _row_index(rows)
        dynamics = self._dynamics
        plant = dynamics._plant
        world = dynamics._world
        J = plant.CalcJacobianSpatialVelocity(
            self._context(),
            JacobianWrtVariable.kV, frame,
            np.asarray(p_FoFp, dtype=float).reshape(3, 1), world, world)
        return J.take(index, axis=0) @ self.T      # take: cheaper than J[index]

    def actuation_from_chain(self, tau_chain) -> np.ndarray:
        """Chain torques -> the humanoid's actuation vector.

        The result is in the order of the humanoid's actuation input port
        (plant.GetJointActuatorIndices(model_instance)). With toe_pivot the
        first (q1) entry is dropped: the toe carries no torque. The result is
        a new array (the caller may modify it).
        """
        tau_chain = np.asarray(tau_chain, dtype=float)
        if tau_chain.shape != (len(self.coordinate_names),):
            raise ValueError(f"tau_chain must have shape "
                             f"({len(self.coordinate_names)},), got "
                             f"{tau_chain.shape}")
        joints = tau_chain[1:] if self.toe_pivot else tau_chain
        return joints.take(self._actuator_columns)  # take: cheaper than joints[columns]


class SupportRootedDynamics:
    """Computes SupportRootedChain from the free sagittal humanoid plant.

    plant: a finalized MultibodyPlant holding `humanoid` added with
        weld_foot=None (the planar base chain).

    Holds no context: Calc reads the caller's plant context and the chains
    evaluate in it (see the module doc).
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
        # The same indices as a slice when they are consecutive (base_x,
        # base_z, base_pitch are the tree's first velocities): basic indexing
        # selects (and assigns) the same values as the index array, cheaper.
        b0 = int(self._base_v[0])
        self._base_index = (
            slice(b0, b0 + len(self._base_v))
            if np.array_equal(self._base_v, np.arange(b0, b0 + len(self._base_v)))
            else self._base_v)
        self._feet = {side: plant.GetBodyByName(f"{side}_foot", instance)
                      .body_frame() for side in SIDES}
        self._p_FootToe = np.array(humanoid.p_FootToe, dtype=float).reshape(3, 1)
        self._world = plant.world_frame()
        self._nq = plant.num_positions()
        nv = plant.num_velocities()
        # Per support side and toe_pivot: paper-ordered joint names, their
        # velocity and position indices, for each humanoid actuator its
        # column among the 17 joints, and the constant part of T.
        actuators = [plant.get_joint_actuator(i)
                     for i in plant.GetJointActuatorIndices(instance)]
        self._layout = {}
        for side in SIDES:
            names = tuple(paper_joint_names(side)[k] for k in range(2, 19))
            joints = [plant.GetJointByName(n, instance) for n in names]
            v_index = np.array([j.velocity_start() for j in joints])
            q_index = np.array([j.position_start() for j in joints])
            column = {n: k for k, n in enumerate(names)}
            act_cols = np.array([column[a.joint().name()] for a in actuators])
            for toe_pivot in (False, True):
                offset = 1 if toe_pivot else 0
                nc = 17 + offset
                T0 = np.zeros((nv, nc))
                T0[v_index, offset + np.arange(17)] = 1.0
                coordinate_names = (
                    (TOE_PIVOT_COORDINATE,) if toe_pivot else ()) + names
                base_block = (
                    (self._base_index, slice(offset, offset + 17))
                    if isinstance(self._base_index, slice)
                    else np.ix_(self._base_v, offset + np.arange(17)))
                self._layout[side, toe_pivot] = (
                    coordinate_names, v_index, q_index, act_cols, T0, base_block)

    def Calc(self, plant_context, support_side: str,
             toe_pivot: bool, *, x=None) -> SupportRootedChain:
        """The chain at the context's q and at the chain velocities implied
        by its v (joint rates; the support foot's pitch rate if toe_pivot).

        The base velocity is replaced by the constraint-consistent one
        before evaluating C v and J' v, so the context need not satisfy the
        constraints exactly. plant_context is only read; the chain's lazy
        quantities evaluate in it while it holds the same positions.
        x: the context's state [q; v], if the caller has it already (the
        controller's state input): saves reading it back from the context.
        """
        if support_side not in SIDES:
            raise ValueError(f"support_side must be one of {SIDES}, got "
                             f"{support_side!r}")
        toe_pivot = bool(toe_pivot)
        plant = self._plant
        (coordinate_names, v_index, q_index, act_cols, T0,
         base_block) = self._layout[support_side, toe_pivot]
        foot = self._feet[support_side]
        world = self._world
        context = plant_context
        x_full = plant.GetPositionsAndVelocities(plant_context) if x is None else x
        q_full = x_full[:self._nq]
        v_full = x_full[self._nq:]
        T, A, A_b_inv = self._velocity_map(context, support_side, toe_pivot)

        q_chain = q_full[q_index]
        v_chain = v_full[v_index]
        if toe_pivot:
            R = plant.CalcRelativeTransform(
                context, world, foot).rotation().matrix()
            q_chain = np.concatenate([[np.arctan2(R[0, 2], R[0, 0])], q_chain])
            v_chain = np.concatenate([[A[0] @ v_full], v_chain])
        chain = SupportRootedChain(
            support_side=support_side, toe_pivot=toe_pivot,
            coordinate_names=coordinate_names, q=q_chain, v=v_chain, T=T,
            dynamics=self, q_plant=q_full, A_b_inv=A_b_inv,
            actuator_columns=act_cols, plant_context=plant_context)
        return chain

    def CalcVelocityMap(self, plant_context, support_side: str,
                        toe_pivot: bool) -> np.ndarray:
        """T (nv, nc) of the chain at the context's q: ``v_plant = T v_chain``.

        The same matrix as ``Calc(...).T``, bit for bit (the base block's
        inverse by the same LAPACK kernel, without numpy's wrapper:
        systems.lapack_kernels), without the chain's q, v and lazy dynamics:
        for a caller that needs only the velocity map (the DRM monitor).
        plant_context is only read.
        """
        if support_side not in SIDES:
            raise ValueError(f"support_side must be one of {SIDES}, got "
                             f"{support_side!r}")
        return self._velocity_map(plant_context, support_side, bool(toe_pivot))[0]

    def coordinate_names(self, support_side: str, toe_pivot: bool) -> tuple[str, ...]:
        """The chain's coordinate names (``SupportRootedChain.coordinate_names``)."""
        return self._layout[support_side, bool(toe_pivot)][0]

    def _velocity_map(self, context, support_side: str, toe_pivot: bool):
        """(T, A, A_b^-1): the velocity map, the constraint rows (pitch, x, z)
        of the support toe's Jacobian and the inverse of their base block.

        The inverse is np.linalg.inv's LAPACK kernel without numpy's wrapper
        (systems.lapack_kernels: the same numbers; about 45 % of the chain's
        cost was that wrapper). The base block (the toe's pitch, x and z rates
        against the sagittal base's x, z and pitch rates: rows (0, 0, 1),
        (1, 0, .), (0, 1, .)) has determinant 1: never singular, so the
        wrapper's LinAlgError is never lost."""
        _, v_index, _, _, T0, base_block = self._layout[support_side, toe_pivot]
        world = self._world
        J_toe = self._plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, self._feet[support_side],
            self._p_FootToe, world, world)
        A = J_toe[_CONSTRAINT_ROW_SLICE]         # pitch, x, z
        A_b_inv = lapack_kernels.inv(A[:, self._base_index])
        A_j = A.take(v_index, axis=1)             # take: cheaper than [:, v_index]
        T = T0.copy()
        T[base_block] = -A_b_inv @ A_j
        if toe_pivot:
            T[self._base_index, 0] = A_b_inv[:, 0]
        return T, A, A_b_inv
