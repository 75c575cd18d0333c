"""DRM along the walk: a monitor system and its Meshcat drawing (paper sections 1 and 5).

The paper evaluates Dynamic Reconfiguration Manipulability on the walking
humanoid, treated as a serial manipulator rooted at the support foot whose
"hand" is the head: the head's acceleration task (keeping its pose, in
particular its height) is the prior task, and DRM measures how freely the
joint torques can still accelerate the intermediate joints of the chain
without disturbing it. :class:`DrmMonitor` does this at every sample of the
walk; :class:`MeshcatDrmEllipsoids` draws the ellipsoids at their joints, as in
the paper's Fig. 13, and records them into the Meshcat animation.

Choices (each a field of :class:`DrmMonitorParams`)
---------------------------------------------------
Chain
    Support foot -> support ankle -> support knee -> support hip (= waist
    centre) -> lower/middle/upper body -> neck -> head, in the support-rooted
    coordinates of :class:`systems.support_rooted.SupportRootedDynamics`:
    q2..q18 while the support foot lies flat, q1..q18 (q1 = the toe pivot)
    while it pivots on its toe (``gait_report.toe_pivot``). Velocities map as
    ``v = T v_c``; the chain's ``M_c = T^T M T`` and ``J_c = J T``
    (``SupportRootedChain.M``, ``.jacobian``) go to the DRM library
    (:func:`systems.drm.reconfiguration_ellipsoids`, the same eq. 14 as the
    four-link study's). M_c is the whole robot's inertia in these coordinates (the
    swing leg and the arms included): their torques accelerate the chain
    through the inertial coupling, exactly as eq. 14 says.
Task ("hand")
    The head frame (origin = the neck, paper link 18 origin, plus the same
    camera offset the controller uses), rows (pitch, x, z) in world axes: the
    head's sagittal pose, the three components the VLS gain Kp acts on.
Intermediate points (the tips of links 1..n-1 on the chain)
    The joint origins ``{support}_ankle`` (tip of the foot / toe-pivot link),
    ``{support}_knee`` (tip of the lower leg), ``{support}_hip`` (tip of the
    upper leg; the waist_pitch and waist_roll joints sit at the same point,
    the hip midpoint, so they are not repeated), ``middle_body_pitch`` (tip of
    the lower body) and ``upper_body_pitch`` (tip of the middle body). The
    neck is not an intermediate point: it is the task point itself, so its
    ellipsoid is empty. ``{support}`` is replaced by the support side at every
    sample, so an entry always means "the support leg's joint", whichever leg
    that is; its label is ``support_ankle`` etc.
Rows of the intermediate points
    Translational (x, z) in the sagittal plane, world axes. With these rows:
    while the support foot is flat the ankle does not move (rank 0, no
    ellipsoid) and the knee can only move on a circle around the fixed ankle
    (rank 1: its ellipsoid is a segment); while the foot pivots on its toe the
    ankle gets a segment and the knee a 2-D ellipse (rank 2) -- the paper's
    observation in section 5. The upper-body pitch joint, 0.41 m below the
    neck whose position and the head's pitch are the task, turns about the
    neck and gets a segment (rank 1) -- the paper's "first and last
    intermediate links are segments" -- as long as the trunk does not roll
    (a rolled trunk moves it out of the sagittal plane too, and its (x, z)
    motion becomes 2-D).
    ``("x", "y", "z")`` is allowed (3-D ellipsoids where the trunk rolls).
Scale, weights and ranks
    Singular values multiplied by 100 (the paper's convention,
    :data:`systems.drm.PAPER_SCALE`) before measures, volumes and radii.
    DRMM / RMM of a point: the product of its nonzero scaled singular values
    (eq. 22). DRMSI / RMSI (eq. 25-26): ``sum_i a_i V_i`` with each point
    counted in a fixed dimension d_i, as eq. 26 fixes the weights: d = 1
    (a segment, a_i = 1 [1/m]) for the first and the last point, d = 2 (an
    ellipse, a_i = 1 [1/m^2]) for the others, ``V_i = c_d * prod_{j<=d}
    (100 sigma_j)``; a point whose rank is below d_i contributes 0 (the
    paper's "while the support foot is flat the knee has no ellipsoid"), and
    near a singularity V_i goes to 0 continuously instead of jumping to a
    lower-dimensional volume. ``shape_index_dimensions="rank"`` uses each
    sample's rank instead (systems.drm's default weights). Rank: the DRM
    library's relative tolerance (:data:`systems.drm.DEFAULT_RTOL`), after
    chain-Jacobian entries below ``jacobian_atol`` = 1e-12 are set to zero
    (exact zeros of the base elimination come out at ~1e-17 and would
    otherwise give a fixed ankle a spurious rank 1).
Singular configurations
    Standing straight, the trunk points (hip, middle and upper body joints)
    lie on one vertical line under the neck: their ellipses collapse to
    segments (rank 1) because the trunk chain is stretched. The knee of a
    straight leg is *not* such a case (the knee keeps its segment / ellipse).

Units: Lambda_i maps a torque [N m] to an acceleration [m/s^2], so a radius is
``100 * sigma`` in (m/s^2)/(N m); DRMM and RMM are products of such radii (RM:
(m/s)/(rad/s) = m). Only the drawing scale turns radii into metres.
"""


import dataclasses
import functools
import itertools
import math
import operator
from dataclasses import dataclass, field

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.geometry import Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import ValueProducer

from systems.drm import DEFAULT_RTOL, PAPER_SCALE, reconfiguration_spectra, unit_ball_volume
from systems.drm_drake import ROW_INDEX, DrmEvaluator, LinkPoint
from systems.leaf_system import ProjectLeafSystem
from systems.support_rooted import SupportRootedDynamics

__all__ = [
    "SIDES",
    "DEFAULT_LINK_JOINTS",
    "DrmMonitorParams",
    "LinkEllipsoid",
    "DrmSample",
    "principal_frames",
    "shape_index_fixed_dimensions",
    "SHAPE_INDEX_DIMENSIONS",
    "HumanoidDrmEvaluator",
    "DrmMonitor",
    "MeshcatDrmEllipsoidsParams",
    "MeshcatDrmEllipsoids",
    "add_drm_monitor",
    "DrmMonitorConfig",
    "monitor_params_from_config",
    "drawing_params_from_config",
    "add_walk_drm_monitor",
]

SIDES = ("left", "right")
DEFAULT_LINK_JOINTS = (
    "{support}_ankle",
    "{support}_knee",
    "{support}_hip",
    "middle_body_pitch",
    "upper_body_pitch",
)
"""Joint origins whose DRM is evaluated, from the support foot up (see the module docstring)."""

_TRANSLATIONAL_ROWS = {"x": 0, "y": 1, "z": 2}
SHAPE_INDEX_DIMENSIONS = ("paper", "rank")


@dataclass(frozen=True)
class DrmMonitorParams:
    """Parameters of :class:`DrmMonitor` (module docstring explains each choice).

    Attributes:
        period_s: sample period [s]; default 3 ms = the controller's period.
        link_joints: joint names whose origins are the intermediate points;
            ``{support}`` is replaced by the support side.
        link_rows: Cartesian rows of the intermediate points (translational
            names from "x", "y", "z"), world axes.
        task_frame_body: body whose frame carries the task point ("head").
        task_point_m: task point in that body's frame [m] (the controller's
            camera offset; zero = the neck).
        task_rows: rows of the task (names of systems.drm_drake.ROW_INDEX).
        scale: singular-value multiplier (paper: 100).
        rtol: relative rank tolerance of the DRM library.
        jacobian_atol: chain-Jacobian entries smaller than this [m/rad or
            rad/rad] are exact zeros spoiled by round-off and are set to zero.
        shape_index_dimensions: the dimension d_i each point's volume V_i is
            counted in for DRMSI / RMSI (eq. 25-26). "paper": fixed per point,
            as eq. 26 fixes a_i: 1 (a segment, a_i = 1/m) for the first and the
            last point, ``len(link_rows)`` (an ellipse, a_i = 1/m^2) for the
            others; ``V_i = c_d * prod_{j<=d} (scale sigma_j)``, which is 0 when
            the rank is below d (the paper's "the knee has no ellipsoid" while
            the foot is flat) and goes to 0 continuously near a singularity.
            "rank": d_i = the rank at this sample (systems.drm's default; V_i
            jumps when a rank changes).
    """

    period_s: float = 3.0e-3
    link_joints: tuple[str, ...] = DEFAULT_LINK_JOINTS
    link_rows: tuple[str, ...] = ("x", "z")
    task_frame_body: str = "head"
    task_point_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    task_rows: tuple[str, ...] = ("pitch", "x", "z")
    scale: float = PAPER_SCALE
    rtol: float = DEFAULT_RTOL
    jacobian_atol: float = 1e-12
    shape_index_dimensions: str = "paper"

    def __post_init__(self):
        if self.shape_index_dimensions not in SHAPE_INDEX_DIMENSIONS:
            raise ValueError(
                f"DrmMonitorParams.shape_index_dimensions must be one of {SHAPE_INDEX_DIMENSIONS}, "
                f"got {self.shape_index_dimensions!r}")
        if not (self.period_s > 0 and np.isfinite(self.period_s)):
            raise ValueError(f"DrmMonitorParams.period_s must be > 0, got {self.period_s}")
        if len(self.link_joints) == 0:
            raise ValueError("DrmMonitorParams.link_joints must name at least one joint")
        if len(set(self.link_joints)) != len(self.link_joints):
            raise ValueError(f"DrmMonitorParams.link_joints has repeated names: {self.link_joints}")
        bad = [r for r in self.link_rows if r not in _TRANSLATIONAL_ROWS]
        if bad or not self.link_rows or len(set(self.link_rows)) != len(self.link_rows):
            raise ValueError(
                f"DrmMonitorParams.link_rows must be distinct names from ('x', 'y', 'z'), got {self.link_rows}")
        bad = [r for r in self.task_rows if r not in ROW_INDEX]
        if bad or not self.task_rows:
            raise ValueError(f"DrmMonitorParams.task_rows: unknown row(s) {bad}; choose from {sorted(ROW_INDEX)}")
        if len(tuple(self.task_point_m)) != 3:
            raise ValueError(f"DrmMonitorParams.task_point_m needs 3 numbers, got {self.task_point_m}")
        if not self.scale > 0:
            raise ValueError(f"DrmMonitorParams.scale must be > 0, got {self.scale}")

    def nominal_dimensions(self) -> np.ndarray | None:
        """d_i of the shape index ("paper"), or None ("rank": each sample's rank)."""
        if self.shape_index_dimensions == "rank":
            return None
        d = np.full(len(self.link_joints), len(self.link_rows), dtype=int)
        d[0] = 1
        d[-1] = 1
        return d

    @property
    def link_labels(self) -> tuple[str, ...]:
        """Side-independent labels of the intermediate points (``support_knee``, ...)."""
        return tuple(name.replace("{support}", "support") for name in self.link_joints)


@dataclass(frozen=True)
class LinkEllipsoid:
    """One ellipsoid at one intermediate point, in the world frame.

    Attributes:
        label: side-independent label (``support_knee``).
        joint_name: the model joint whose origin is the centre (``right_knee``).
        p_WC: centre (the joint origin) in world [m], shape (3,).
        R_WE: 3x3 rotation whose columns are the principal axes in world; the
            first ``dimension`` columns span the ellipsoid, the others complete
            a right-handed frame.
        radii: (3,) scaled semi-axis lengths (``scale * sigma``), zero beyond
            ``dimension`` [(m/s^2)/(N m) for DRM, m/rad for RM].
        dimension: rank of the link's matrix (0 = a point, 1 = a segment,
            2 = an ellipse, 3 = an ellipsoid).
    """

    label: str
    joint_name: str
    p_WC: np.ndarray
    R_WE: np.ndarray
    radii: np.ndarray
    dimension: int


@dataclass(frozen=True)
class DrmSample:
    """Everything the monitor computed at one sample (its abstract state).

    Per-link arrays follow ``DrmMonitorParams.link_joints`` (L points).

    Attributes:
        time: sample time [s].
        support_side, toe_pivot: the chain used (from the gait report).
        coordinate_names: the chain coordinates (q1 = "toe_pivot" first when
            toe_pivot, then the 17 joints in paper order q2..q18).
        labels, joint_names: (L,) side-independent labels and model joint names.
        drmsi, rmsi: shape indices (eq. 25, scaled units).
        drmm, rmm: (L,) DRMM (eq. 22) and RMM of each point (scaled units).
        drm_rank, rm_rank: (L,) dimensions of the ellipsoids.
        dynamic_manipulability: Yoshikawa measure of the head task (scaled).
        p_WC: (L, 3) joint origins in world [m].
        axes: (2L, p, k) left singular vectors of the DRM (first L) and RM
            matrices in the link rows' coordinates (columns, descending).
        rows_in_world: (3, p) embeds those coordinates in world 3-vectors.
        scaled_singular_values: (2L, k) ``scale * sigma``, DRM then RM.

    Derived (computed when first read, for drawing; a sample that is only
    logged never builds them):
        drm_R_WE, rm_R_WE: (L, 3, 3) principal axes in world (columns; the
            first ``rank`` span the ellipsoid).
        drm_radii, rm_radii: (L, 3) scaled semi-axes, zero beyond the rank.
    """

    time: float
    support_side: str
    toe_pivot: bool
    coordinate_names: tuple[str, ...]
    labels: tuple[str, ...]
    joint_names: tuple[str, ...]
    drmsi: float
    rmsi: float
    drmm: np.ndarray
    rmm: np.ndarray
    drm_rank: np.ndarray
    rm_rank: np.ndarray
    dynamic_manipulability: float
    p_WC: np.ndarray
    axes: np.ndarray
    rows_in_world: np.ndarray
    scaled_singular_values: np.ndarray

    # The array fields, made read-only (the sample is immutable, so a copy can share them).
    _ARRAY_FIELDS = ("drmm", "rmm", "drm_rank", "rm_rank", "p_WC", "axes",
                     "scaled_singular_values")

    def __post_init__(self):
        self._freeze_arrays()

    def _freeze_arrays(self) -> None:
        for name in self._ARRAY_FIELDS:
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                # setflags: a third of the cost of ``value.flags.writeable = False``.
                value.setflags(write=False)

    @classmethod
    def _of_fields(cls, **fields) -> "DrmSample":
        """``DrmSample(**fields)`` given every field, at a fifth of its cost (the monitor makes one
        every 3 ms): the generated __init__ of a frozen dataclass sets each of the 17 fields
        through object.__setattr__; this fills the instance's __dict__ at once (the same
        instance: fields, equality, repr, immutability, read-only arrays)."""
        sample = object.__new__(cls)
        sample.__dict__.update(fields)
        sample._freeze_arrays()
        return sample

    def __deepcopy__(self, memo):
        # Drake clones abstract values (deepcopy for Python objects), e.g. an
        # output port's cached sample; a frozen sample with read-only arrays
        # needs no copy.
        return self

    @functools.cached_property
    def _frames_and_radii(self) -> tuple[np.ndarray, np.ndarray]:
        """(R_WE (2L, 3, 3), radii (2L, 3)): DRM then RM."""
        R = principal_frames(self.rows_in_world @ self.axes)
        rank = np.concatenate([self.drm_rank, self.rm_rank])
        sigma = self.scaled_singular_values
        k = min(3, sigma.shape[-1])
        radii = np.zeros((len(rank), 3))
        radii[:, :k] = np.where(np.arange(k)[None, :] < rank[:, None], sigma[:, :k], 0.0)
        R.flags.writeable = False
        radii.flags.writeable = False
        return R, radii

    @property
    def drm_R_WE(self) -> np.ndarray:
        return self._frames_and_radii[0][:len(self.labels)]

    @property
    def rm_R_WE(self) -> np.ndarray:
        return self._frames_and_radii[0][len(self.labels):]

    @property
    def drm_radii(self) -> np.ndarray:
        return self._frames_and_radii[1][:len(self.labels)]

    @property
    def rm_radii(self) -> np.ndarray:
        return self._frames_and_radii[1][len(self.labels):]

    def _ellipsoids(self, R_WE, radii, rank) -> tuple[LinkEllipsoid, ...]:
        return tuple(
            LinkEllipsoid(label=self.labels[k], joint_name=self.joint_names[k],
                          p_WC=self.p_WC[k], R_WE=R_WE[k], radii=radii[k], dimension=int(rank[k]))
            for k in range(len(self.labels)))

    @property
    def drm_ellipsoids(self) -> tuple[LinkEllipsoid, ...]:
        """The DRM ellipsoid of every intermediate point (eq. 17-19)."""
        return self._ellipsoids(self.drm_R_WE, self.drm_radii, self.drm_rank)

    @property
    def rm_ellipsoids(self) -> tuple[LinkEllipsoid, ...]:
        """The kinematic RM ellipsoid of every intermediate point."""
        return self._ellipsoids(self.rm_R_WE, self.rm_radii, self.rm_rank)

    def vector(self) -> np.ndarray:
        """The ``drm_vector`` layout (see :meth:`DrmMonitor.vector_names`)."""
        # One concatenation (the integer ranks become floats in it).
        return np.concatenate([
            (self.drmsi, self.rmsi),
            self.drmm, self.rmm,
            self.drm_rank, self.rm_rank,
            (self.dynamic_manipulability, 1.0 if self.toe_pivot else 0.0,
             1.0 if self.support_side == "left" else 0.0),
        ])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (L, 3) arrays (cheaper than np.cross on small stacks)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def principal_frames(axes_W: np.ndarray) -> np.ndarray:
    """Right-handed rotations (L, 3, 3) whose leading columns are ``axes_W``.

    ``axes_W`` (L, 3, p), p = 1..3, has orthonormal columns (the SVD's U
    embedded in world). Missing columns are completed by cross products.
    """
    L, _, p = axes_W.shape
    R = np.zeros((L, 3, 3))
    R[:, :, :p] = axes_W
    if p == 1:
        a = axes_W[:, :, 0]
        # A unit vector perpendicular to a: cross with the world axis least aligned with it.
        helper = np.eye(3)[np.argmin(np.abs(a), axis=1)]
        b = _cross(a, helper)
        R[:, :, 1] = b / np.linalg.norm(b, axis=1, keepdims=True)
        p = 2
    if p == 2:
        R[:, :, 2] = _cross(R[:, :, 0], R[:, :, 1])
    else:
        flip = np.linalg.det(R) < 0
        R[flip, :, 2] *= -1.0
    return R


def shape_index_fixed_dimensions(ellipsoids, dimensions, ball_volumes=None) -> float:
    """``W = sum_i a_i V_i`` with fixed dimensions d_i (eq. 25-26, a_i = 1 [1/m^d_i]).

    ``V_i = c_{d_i} prod_{j=1..d_i} (scale sigma_ij)`` over the d_i largest
    singular values, 0 when rank_i < d_i (the ellipsoid has collapsed below
    its nominal dimension), for the links on the last axis of ``ellipsoids``
    (a systems.drm.Ellipsoid stack). ``ball_volumes``: c_{d_i}, if precomputed.
    """
    d = np.asarray(dimensions, dtype=int)
    sigma = ellipsoids.scale * ellipsoids.singular_values  # (L, k)
    k = sigma.shape[-1]
    use = np.arange(k)[None, :] < d[:, None]
    product = np.where(use, sigma, 1.0).prod(axis=-1)
    ball = unit_ball_volume(d) if ball_volumes is None else ball_volumes
    volume = np.where(ellipsoids.rank >= d, ball * product, 0.0)
    return float(np.sum(volume))


class HumanoidDrmEvaluator:
    """DRM / RM of the support-rooted humanoid at one configuration (no System).

    Used by :class:`DrmMonitor` at every sample, and directly by scripts that
    re-evaluate logged states (``vls-gains`` snapshots). DRM and RM are the
    DRM library's (:func:`systems.drm.reconfiguration_ellipsoids`, the one
    eq. 14 of the project, with its rank rule); this class builds the
    support-rooted matrices, the fixed-dimension shape index and the world
    frames of the ellipsoids.

    Args:
        plant: the finalized MultibodyPlant holding the humanoid.
        humanoid: the models.humanoid.HumanoidModel.
        support_rooted: a systems.support_rooted.SupportRootedDynamics of it
            (None: the evaluator makes its own; one is not to be shared
            between systems, see its docstring).
        params: DrmMonitorParams.
    """

    def __init__(self, plant, humanoid, support_rooted=None, params: DrmMonitorParams | None = None):
        self._plant = plant
        self._humanoid = humanoid
        self._support_rooted = (SupportRootedDynamics(plant, humanoid) if support_rooted is None
                                else support_rooted)
        self._params = DrmMonitorParams() if params is None else params
        p = self._params
        instance = humanoid.model_instance
        task_body = plant.GetBodyByName(p.task_frame_body, instance)
        self._task = LinkPoint(task_body.body_frame(), np.asarray(p.task_point_m, dtype=float),
                               "task")
        self._labels = p.link_labels
        self._joint_names = {}
        self._evaluators = {}
        self._link_frames = {}
        for side in SIDES:
            names = tuple(name.replace("{support}", side) for name in p.link_joints)
            links = []
            for name in names:
                if not plant.HasJointNamed(name, instance):
                    raise ValueError(f"DRM monitor: the humanoid has no joint named '{name}'")
                joint = plant.GetJointByName(name, instance)
                # A revolute joint's origin is the same point in its parent and child frames.
                links.append(LinkPoint(joint.frame_on_child(), np.zeros(3), name))
            self._joint_names[side] = names
            self._link_frames[side] = [link.frame for link in links]
            self._evaluators[side] = DrmEvaluator(
                plant, task=self._task, links=links, rows=p.task_rows, link_rows=p.link_rows,
                scale=p.scale, rtol=p.rtol)
        self._dims = p.nominal_dimensions()
        self._ball = None if self._dims is None else unit_ball_volume(self._dims)
        # The fixed dimensions and unit-ball volumes of DRM then RM, as lists
        # for Evaluate's loop (None: each sample's rank is its dimension).
        L2 = 2 * self.num_links
        self._dims_list = [None] * L2 if self._dims is None else 2 * self._dims.tolist()
        self._balls_list = [None] * L2 if self._dims is None else 2 * np.asarray(self._ball).tolist()
        self._ball_of_rank = [unit_ball_volume(r) for r in range(len(p.link_rows) + 1)]
        # Embeds the link rows into world 3-vectors: E (3 x p).
        self._E = np.zeros((3, len(p.link_rows)))
        for j, row in enumerate(p.link_rows):
            self._E[_TRANSLATIONAL_ROWS[row], j] = 1.0
        self._E.flags.writeable = False

    @property
    def params(self) -> DrmMonitorParams:
        return self._params

    @property
    def num_links(self) -> int:
        return len(self._params.link_joints)

    @property
    def support_rooted(self) -> SupportRootedDynamics:
        """The support-rooted chain this evaluator uses (its own unless one was given)."""
        return self._support_rooted

    def joint_names(self, support_side: str) -> tuple[str, ...]:
        """Model joint names of the intermediate points with this support side."""
        return self._joint_names[support_side]

    def CalcMatrices(self, plant_context, support_side: str, toe_pivot: bool):
        """(chain, DrmMatrices) of the support-rooted chain: M_c = T^T M T,
        task and link Jacobians J T, with entries below ``jacobian_atol``
        set to zero (exact structural zeros come out of the elimination of the
        base at round-off level, ~1e-17, and would otherwise count as a
        rank -- e.g. the support ankle of a flat foot, which cannot move)."""
        if support_side not in SIDES:
            raise ValueError(f"support_side must be 'left' or 'right', got {support_side!r}")
        chain = self._support_rooted.Calc(plant_context, support_side, bool(toe_pivot))
        return chain, self._matrices(plant_context, support_side, chain.T)

    def _matrices(self, plant_context, support_side: str, T: np.ndarray):
        """The DrmMatrices of :meth:`CalcMatrices` for the chain's velocity map T."""
        return self._evaluators[support_side].CalcMatrices(
            plant_context, T=T, zero_below=self._params.jacobian_atol)

    def Evaluate(self, plant_context, support_side: str, toe_pivot: bool, time: float = 0.0) -> DrmSample:
        """All indices at the configuration held in ``plant_context``."""
        if support_side not in SIDES:
            raise ValueError(f"support_side must be 'left' or 'right', got {support_side!r}")
        toe_pivot = bool(toe_pivot)
        # Only the chain's velocity map is needed (not its q, v or dynamics).
        mats = self._matrices(plant_context, support_side, self._support_rooted.CalcVelocityMap(
            plant_context, support_side, toe_pivot))
        p = self._params
        L = self.num_links
        # Eq. 14-19 and RM: the DRM library, all points at once (the singular
        # systems only: no matrix is kept); DRM then RM along the first axis, (2L, ...).
        stack = reconfiguration_spectra(mats.M, mats.J_task, mats.J_links, rtol=p.rtol)
        scale = p.scale
        yoshikawa = math.prod(scale * s for s in stack.task_singular_values[0].tolist())
        k = stack.singular_values.shape[-1]
        sigma = scale * stack.singular_values.reshape(2 * L, k)
        rank = stack.rank.reshape(2 * L)
        # The measure (the product of the counted radii, 0 for a point) and
        # the volume (eq. 26) of each of the 2L ellipsoids, in plain Python:
        # for 2L = 10 rows of k = 2 radii a loop is cheaper than numpy's
        # calls. The running products are np.cumprod's (the same order of
        # multiplication) and the sums np.sum's (for so few terms numpy adds
        # in order), so the numbers are those of the vectorised form.
        measures, volumes = [], []
        for radii, r, d, ball in zip(sigma.tolist(), rank.tolist(), self._dims_list,
                                     self._balls_list):
            # products[j] = the product of the j + 1 largest radii.
            products = list(itertools.accumulate(radii, operator.mul))
            measures.append(products[r - 1] if r > 0 else 0.0)
            if d is None:
                # Each sample's rank as the dimension (systems.drm.shape_index).
                volumes.append(self._ball_of_rank[r] * measures[-1])
            else:
                # Fixed dimensions d_i (eq. 26): the d_i largest radii, 0 below rank d_i.
                volumes.append(ball * products[d - 1] if r >= d else 0.0)
        drmsi = sum(volumes[:L])
        rmsi = sum(volumes[L:])
        measure = np.array(measures)
        # The frames' origins (one call each; cheaper than CalcPointsPositions).
        p_WC = np.array([frame.CalcPoseInWorld(plant_context).translation()
                         for frame in self._link_frames[support_side]])
        return DrmSample._of_fields(
            time=float(time),
            support_side=support_side,
            toe_pivot=bool(toe_pivot),
            coordinate_names=self._support_rooted.coordinate_names(support_side, toe_pivot),
            labels=self._labels,
            joint_names=self._joint_names[support_side],
            drmsi=drmsi,
            rmsi=rmsi,
            drmm=measure[:L],
            rmm=measure[L:],
            drm_rank=rank[:L],
            rm_rank=rank[L:],
            dynamic_manipulability=yoshikawa,
            p_WC=p_WC,
            axes=stack.axes.reshape((2 * L,) + stack.axes.shape[-2:]),
            rows_in_world=self._E,
            scaled_singular_values=sigma,
        )

    def drawing_vector(self, sample: DrmSample) -> np.ndarray:
        """What a DrmSample holds beyond its ``vector()``, as one vector:
        [time, p_WC (L x 3), axes (2L x p x p), scaled singular values (2L x p)],
        row-major (:meth:`SampleFromVectors` reads it back)."""
        return np.concatenate(((sample.time,), sample.p_WC.ravel(), sample.axes.ravel(),
                               sample.scaled_singular_values.ravel()))

    def SampleFromVectors(self, vector, drawing) -> DrmSample:
        """The DrmSample whose ``vector()`` and :meth:`drawing_vector` these are (the same numbers)."""
        L, p = self.num_links, len(self._params.link_rows)
        # Copies: the arguments may be views of a Context's discrete state.
        vector, drawing = np.array(vector, dtype=float), np.array(drawing, dtype=float)
        support_side = "left" if vector[4 * L + 4] > 0.5 else "right"
        toe_pivot = bool(vector[4 * L + 3] > 0.5)
        rank = vector[2 + 2 * L:2 + 4 * L].astype(int)
        end_p, end_axes = 1 + 3 * L, 1 + 3 * L + 2 * L * p * p
        return DrmSample._of_fields(
            time=float(drawing[0]),
            support_side=support_side,
            toe_pivot=toe_pivot,
            coordinate_names=self._support_rooted.coordinate_names(support_side, toe_pivot),
            labels=self._labels,
            joint_names=self._joint_names[support_side],
            drmsi=float(vector[0]),
            rmsi=float(vector[1]),
            drmm=vector[2:2 + L],
            rmm=vector[2 + L:2 + 2 * L],
            drm_rank=rank[:L],
            rm_rank=rank[L:],
            dynamic_manipulability=float(vector[2 + 4 * L]),
            p_WC=drawing[1:end_p].reshape(L, 3),
            axes=drawing[end_p:end_axes].reshape(2 * L, p, p),
            rows_in_world=self._E,
            scaled_singular_values=drawing[end_axes:].reshape(2 * L, p),
        )


class DrmMonitor(ProjectLeafSystem):
    """Samples DRM and RM along the support-rooted chain of the walking humanoid.

    Input ports:
      - ``state``: plant state [q; v] (q in m and rad; only q enters DRM).
      - ``gait_report``: abstract GaitReport (systems.gait_state): the support
        side and whether the support foot pivots on its toe (``toe_pivot``)
        choose the chain (q2..q18 or q1..q18).

    Output ports (held between samples):
      - ``drm_vector``: vector of :meth:`vector_names`, in this order:
        DRMSI, RMSI (eq. 25; scaled units, see module docstring);
        DRMM of each intermediate point (eq. 22), RMM of each;
        rank (ellipsoid dimension) of each DRM matrix, of each RM matrix;
        Yoshikawa dynamic manipulability of the head task (scaled);
        toe_pivot (0/1); support_is_left (0/1).
        Points in ``params.link_joints`` order (default: support ankle, knee,
        hip, middle_body_pitch, upper_body_pitch).
      - ``drm_ellipsoids``: abstract :class:`DrmSample` (``drm_ellipsoids`` and
        ``rm_ellipsoids``: per point the centre in world [m], principal axes,
        scaled radii and dimension), for drawing.

    State: the sample's numbers in two discrete groups, recomputed by a
    periodic discrete update every ``params.period_s`` (and at
    initialization, so outputs are valid at t = 0): its ``drm_vector``, so
    that the ``drm_vector`` output is a state output port (served by Drake:
    no Python call per evaluation, e.g. by its logger), and the rest of the
    DrmSample (:meth:`HumanoidDrmEvaluator.drawing_vector`: time, centres,
    axes, radii). The ``drm_ellipsoids`` output rebuilds the DrmSample from
    them, in a cache entry, only when it is read (by the Meshcat drawing).
    A discrete update rides along with the plant's and the controller's at
    the same times; an unrestricted one (what this monitor used) made the
    Simulator copy the whole diagram's state, invalidate every cache in it
    and ask every system for witness functions at each sample, which cost
    about as much as the evaluation itself (docs/performance.md).

    The plant context the kinematics and M(q) are evaluated in lives in a
    cache entry of the monitor's own Context (``plant_context``, depending on
    the ``state`` input only), as Drake's InverseDynamics keeps its plant
    context: nothing outside the Context, nothing shared between contexts.
    The support-rooted chain is the monitor's own SupportRootedDynamics
    unless one is given (not the controller's: it is not to be shared).
    """

    def __init__(self, *, plant, humanoid, gait_report_model, support_rooted=None,
                 params: DrmMonitorParams | None = None):
        super().__init__()
        self._params = DrmMonitorParams() if params is None else params
        self._plant = plant
        self._evaluator = HumanoidDrmEvaluator(plant, humanoid, support_rooted, self._params)
        self._state_input = self.DeclareVectorInputPort(
            name="state", size=plant.num_multibody_states())
        self._gait_report_input = self.DeclareAbstractInputPort(
            name="gait_report", model_value=AbstractValue.Make(gait_report_model))
        default_plant_context = plant.CreateDefaultContext()
        self._plant_context_cache = self.DeclareCacheEntry(
            description="plant_context",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(default_plant_context).Clone,
                calc=self._CalcPlantContext),
            prerequisites_of_calc={self.input_port_ticket(self._state_input.get_index())})
        # Model value: evaluate at the plant's default configuration, right support, flat.
        model_sample = self._evaluator.Evaluate(default_plant_context, "right", False)
        self._names = self._vector_names()
        self._vector_state = self.DeclareDiscreteState(model_sample.vector())
        self._drawing_state = self.DeclareDiscreteState(
            self._evaluator.drawing_vector(model_sample))
        self.DeclareInitializationDiscreteUpdateEvent(self._Update)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._params.period_s, offset_sec=0.0, update=self._Update)
        self._drm_vector_output = self.DeclareStateOutputPort("drm_vector", self._vector_state)
        self._drm_ellipsoids_output = self.DeclareAbstractOutputPort(
            "drm_ellipsoids", alloc=AbstractValue.Make(model_sample).Clone,
            calc=self._CalcSample,
            prerequisites_of_calc={self.discrete_state_ticket(self._vector_state),
                                   self.discrete_state_ticket(self._drawing_state)})

    @property
    def params(self) -> DrmMonitorParams:
        return self._params

    @property
    def evaluator(self) -> HumanoidDrmEvaluator:
        return self._evaluator

    def _vector_names(self) -> tuple[str, ...]:
        labels = self._params.link_labels
        return (("drmsi", "rmsi")
                + tuple(f"drmm.{l}" for l in labels) + tuple(f"rmm.{l}" for l in labels)
                + tuple(f"drm_rank.{l}" for l in labels) + tuple(f"rm_rank.{l}" for l in labels)
                + ("dynamic_manipulability", "toe_pivot", "support_is_left"))

    def vector_names(self) -> tuple[str, ...]:
        """Names of the ``drm_vector`` entries, in order."""
        return self._names

    def vector_index(self, name: str) -> int:
        """Index of one ``drm_vector`` entry by name (e.g. ``"drm_rank.support_knee"``)."""
        return self._names.index(name)

    def _CalcPlantContext(self, context, value):
        self._plant.SetPositionsAndVelocities(value.get_mutable_value(),
                                              self._state_input.Eval(context))

    def _Update(self, context, discrete_state):
        report = self._gait_report_input.Eval(context)
        plant_context = self._plant_context_cache.Eval(context)
        sample = self._evaluator.Evaluate(plant_context, report.support_side,
                                          bool(report.toe_pivot), context.get_time())
        discrete_state.set_value(self._vector_state, sample.vector())
        discrete_state.set_value(self._drawing_state, self._evaluator.drawing_vector(sample))

    def _CalcSample(self, context, value):
        value.set_value(self._evaluator.SampleFromVectors(
            context.get_discrete_state(self._vector_state).value(),
            context.get_discrete_state(self._drawing_state).value()))

    def get_state_input_port(self):
        return self._state_input

    def get_gait_report_input_port(self):
        return self._gait_report_input

    def get_drm_vector_output_port(self):
        return self._drm_vector_output

    def get_drm_ellipsoids_output_port(self):
        return self._drm_ellipsoids_output


@dataclass(frozen=True)
class MeshcatDrmEllipsoidsParams:
    """Drawing of the DRM ellipsoids in Meshcat.

    Attributes:
        publish_period_s: how often the drawing (and the recording) is updated [s].
        meters_per_unit: drawing scale: a scaled radius of 1 (m/s^2)/(N m) is
            drawn this many metres long ("scaled for visibility", paper Fig. 13).
        thickness_m: semi-axis drawn for the directions an ellipsoid does not
            have (a segment is a thin cigar, an ellipse a thin disc) [m].
        max_radius_m: drawn semi-axes are clipped to this [m] (near-singular
            links stay readable).
        rgba: colour of the DRM ellipsoids.
        prefix: Meshcat path under which they are drawn.
        on_top: draw them over the robot's bodies (no depth test): the
            joints they sit on are inside the bodies, which would hide them.
    """

    publish_period_s: float = 1.0 / 30.0
    meters_per_unit: float = 1.0e-3
    thickness_m: float = 0.02
    max_radius_m: float = 0.4
    rgba: tuple[float, float, float, float] = (1.0, 0.55, 0.0, 0.8)
    prefix: str = "/drm_ellipsoids"
    on_top: bool = True


class MeshcatDrmEllipsoids(ProjectLeafSystem):
    """Draws the monitor's DRM ellipsoids at their joints in Meshcat (paper Fig. 13).

    Input ports:
      - ``drm_ellipsoids``: abstract DrmSample (:class:`DrmMonitor` output).

    No outputs. Each point k gets a unit sphere at ``{prefix}/{label}/shape``,
    posed at ``{prefix}/{label}`` (centre at the joint, axes = principal
    axes) and scaled per axis by the scaled radii times ``meters_per_unit``;
    a zero-dimensional ellipsoid is hidden. Every update passes the context
    time as ``time_in_recording``, so while Meshcat records
    (``meshcat.StartRecording()``, as MeshcatVisualizer's recording does) the
    ellipsoids become part of the animation and of ``meshcat.StaticHtml()``.
    """

    def __init__(self, *, meshcat, labels, sample_model: DrmSample,
                 params: MeshcatDrmEllipsoidsParams | None = None):
        super().__init__()
        self._meshcat = meshcat
        self._params = MeshcatDrmEllipsoidsParams() if params is None else params
        self._labels = tuple(labels)
        self._ellipsoids_input = self.DeclareAbstractInputPort(
            name="drm_ellipsoids", model_value=AbstractValue.Make(sample_model))
        self.DeclareInitializationPublishEvent(self._Initialize)
        self.DeclarePeriodicPublishEvent(
            period_sec=self._params.publish_period_s, offset_sec=0.0, publish=self._Draw)
        self.DeclareForcedPublishEvent(self._Draw)

    def _path(self, label: str) -> str:
        return f"{self._params.prefix}/{label}"

    def _Initialize(self, context):
        rgba = Rgba(*self._params.rgba)
        for label in self._labels:
            self._meshcat.SetObject(f"{self._path(label)}/shape", Sphere(1.0), rgba)
            if self._params.on_top:
                # three.js material fields of the drawn mesh (Meshcat's property chain).
                self._meshcat.SetProperty(f"{self._path(label)}/shape/<object>",
                                          "material.depthTest", False)
                self._meshcat.SetProperty(f"{self._path(label)}/shape/<object>", "renderOrder", 10.0)
        self._Draw(context)

    def _Draw(self, context):
        sample = self._ellipsoids_input.Eval(context)
        t = context.get_time()
        p = self._params
        for ellipsoid in sample.drm_ellipsoids:
            path = self._path(ellipsoid.label)
            visible = ellipsoid.dimension > 0
            X_WE = RigidTransform(RotationMatrix(ellipsoid.R_WE), ellipsoid.p_WC)
            drawn = np.clip(ellipsoid.radii * p.meters_per_unit, 0.0, p.max_radius_m)
            drawn = np.where(np.arange(3) < ellipsoid.dimension, np.maximum(drawn, p.thickness_m),
                             p.thickness_m)
            self._meshcat.SetTransform(path, X_WE, t)
            self._meshcat.SetProperty(f"{path}/shape", "scale", [float(s) for s in drawn], t)
            self._meshcat.SetProperty(path, "visible", bool(visible), t)


def add_drm_monitor(builder, *, plant, humanoid, gait_report_port, gait_report_model,
                    support_rooted=None, params: DrmMonitorParams | None = None,
                    meshcat=None, meshcat_params: MeshcatDrmEllipsoidsParams | None = None):
    """Adds a DrmMonitor (and, with a meshcat, its drawing) to a DiagramBuilder.

    Connects ``plant.get_state_output_port()`` and ``gait_report_port`` (the
    GaitStateSystem's "gait_report") to the monitor. Returns
    ``(monitor, drawer)``; ``drawer`` is None without meshcat. Systems are named
    "drm_monitor" and "drm_meshcat".
    """
    monitor = builder.AddNamedSystem("drm_monitor", DrmMonitor(
        plant=plant, humanoid=humanoid, support_rooted=support_rooted,
        gait_report_model=gait_report_model, params=params))
    builder.Connect(plant.get_state_output_port(), monitor.get_state_input_port())
    builder.Connect(gait_report_port, monitor.get_gait_report_input_port())
    drawer = None
    if meshcat is not None:
        model = monitor.get_drm_ellipsoids_output_port().Allocate().get_value()
        drawer = builder.AddNamedSystem("drm_meshcat", MeshcatDrmEllipsoids(
            meshcat=meshcat, labels=monitor.params.link_labels, sample_model=model,
            params=meshcat_params))
        builder.Connect(monitor.get_drm_ellipsoids_output_port(), drawer.get_input_port(0))
    return monitor, drawer


@dataclass
class DrmMonitorConfig:
    """The DRM monitor in the walking scenario (a field of diagrams.scenario.Scenario).

    Plain YAML types (lists, not tuples), loaded by Drake's typed YAML loader.
    """

    # Add the DRM monitor (and, with Meshcat, its ellipsoids) to the walk.
    enabled: bool = False
    # Sample period [s]; default the paper's controller period, 3 ms.
    period_s: float = 3.0e-3
    # Joint origins evaluated, from the support foot up; "{support}" is
    # replaced by the support side at every sample.
    link_joints: list[str] = field(default_factory=lambda: list(DEFAULT_LINK_JOINTS))
    # Cartesian rows of those points, world axes: ["x", "z"] (sagittal plane)
    # or ["x", "y", "z"] (3-D, where the upper body rolls).
    link_rows: list[str] = field(default_factory=lambda: ["x", "z"])
    # Rows of the head task ("hand"): the head's sagittal pose.
    task_rows: list[str] = field(default_factory=lambda: ["pitch", "x", "z"])
    # Singular-value multiplier (the paper: 100).
    scale: float = PAPER_SCALE
    # Dimension of each point's volume in DRMSI / RMSI: "paper" (fixed: 1 for
    # the first and last point, 2 for the others, as eq. 26) or "rank".
    shape_index_dimensions: str = "paper"
    # Meshcat drawing scale: metres per unit of scaled radius, (m/s^2)/(N m).
    # Along the default walk the scaled radii are mostly 50-200 (knee ~160,
    # upper body ~110, middle body up to ~860), so 1 mm per unit draws them
    # 0.05-0.2 m long, the size of the links they sit on (walk.html's legend
    # states the scale).
    meshcat_meters_per_unit: float = 1.0e-3
    # Largest drawn semi-axis [m].
    meshcat_max_radius_m: float = 0.4


def monitor_params_from_config(config: DrmMonitorConfig, *, task_point_m=(0.0, 0.0, 0.0)) -> DrmMonitorParams:
    """DrmMonitorParams of a scenario's DrmMonitorConfig (task point: the
    controller's camera offset in the head frame)."""
    return DrmMonitorParams(
        period_s=config.period_s, link_joints=tuple(config.link_joints),
        link_rows=tuple(config.link_rows), task_rows=tuple(config.task_rows),
        task_point_m=tuple(float(x) for x in task_point_m), scale=config.scale,
        shape_index_dimensions=config.shape_index_dimensions)


def drawing_params_from_config(config: DrmMonitorConfig, *, publish_period_s: float) -> MeshcatDrmEllipsoidsParams:
    """MeshcatDrmEllipsoidsParams of a scenario's DrmMonitorConfig."""
    return MeshcatDrmEllipsoidsParams(
        publish_period_s=publish_period_s, meters_per_unit=config.meshcat_meters_per_unit,
        max_radius_m=config.meshcat_max_radius_m)


def add_walk_drm_monitor(builder, *, scenario, plant, humanoid, gait_state, meshcat=None):
    """The walking builder's hook: adds the monitor configured by
    ``scenario.drm_monitor`` (task point = ``scenario.controller.camera_offset_m``,
    drawn at ``scenario.logging.meshcat_period_s``), with its own
    support-rooted chain; returns (monitor, drawer)."""
    config = scenario.drm_monitor
    port = gait_state.GetOutputPort("gait_report")
    return add_drm_monitor(
        builder, plant=plant, humanoid=humanoid,
        gait_report_port=port, gait_report_model=port.Allocate().get_value(),
        params=monitor_params_from_config(config, task_point_m=scenario.controller.camera_offset_m),
        meshcat=meshcat,
        meshcat_params=drawing_params_from_config(
            config, publish_period_s=scenario.logging.meshcat_period_s))
