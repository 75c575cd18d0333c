"""Drake adapter for the DRM library: MultibodyPlant -> M(q), Jacobians ->
DRM / RM / dynamic-manipulability indices (``systems.drm``).

Usage::

    evaluator = DrmEvaluator(
        plant,
        task=LinkPoint(hand_frame, p_HandTip_Hand, "hand"),
        links=[LinkPoint(frame_Lk, p_LkTip_Lk, f"link{k}") for k ...],
        rows=("x", "y"))            # a planar robot in the x-y plane
    result = evaluator.Calc(plant_context)   # a systems.drm.DrmEvaluation
    result.drm.measure                       # DRMM of every link, shape (L,)

Jacobians are ``plant.CalcJacobianSpatialVelocity`` with respect to the
generalized velocities v (``JacobianWrtVariable.kV``), measured in and
expressed in the world frame W, of a point Q fixed on a frame F. Its six rows
are Drake's spatial-velocity order ``[w_WQ; v_WQ]``; ``rows`` picks the ones
that count, by name:

    "rx" (alias "roll"), "ry" ("pitch"), "rz" ("yaw")   angular, [rad/s]
    "x", "y", "z"                                       translational, [m/s]

The mass matrix is ``plant.CalcMassMatrix`` (nv x nv).

Reduced coordinates: a caller whose robot is really a smaller chain (the
humanoid rooted at its support foot) passes a velocity map ``T`` (nv x nc)
with ``v = T v_c``; then ``M_c = T^T M T`` and ``J_c = J T`` are used, so
the indices are those of the nc-coordinate chain. ``T`` can be fixed at
construction or given per call (it changes when the support leg changes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Sequence

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from systems.drm import DEFAULT_RTOL, PAPER_SCALE, DrmEvaluation, evaluate

__all__ = ["ROW_INDEX", "LinkPoint", "DrmMatrices", "row_indices", "DrmEvaluator"]

ROW_INDEX = MappingProxyType({
    "rx": 0,
    "ry": 1,
    "rz": 2,
    "roll": 0,
    "pitch": 1,
    "yaw": 2,
    "x": 3,
    "y": 4,
    "z": 5,
})
"""Row of Drake's 6 x nv spatial-velocity Jacobian for each row name (read-only)."""


def row_indices(rows: Sequence[str]) -> tuple[int, ...]:
    """Indices into the spatial-velocity Jacobian for row names (see module
    docstring); raises ValueError for unknown or repeated names."""
    if isinstance(rows, str) or len(rows) == 0:
        raise ValueError(f"rows must be a non-empty sequence of names from {sorted(ROW_INDEX)}, got {rows!r}")
    unknown = [r for r in rows if r not in ROW_INDEX]
    if unknown:
        raise ValueError(f"unknown Jacobian row name(s) {unknown}; choose from {sorted(ROW_INDEX)}")
    indices = tuple(ROW_INDEX[r] for r in rows)
    if len(set(indices)) != len(indices):
        raise ValueError(f"repeated Jacobian rows in {rows!r}")
    return indices


@dataclass(frozen=True)
class LinkPoint:
    """A point Q fixed on a frame F: a link tip, a joint, the hand.

    Attributes:
        frame: the Drake Frame F the point moves with.
        p_FQ: position of Q in F, expressed in F [m], shape (3,).
        name: label used in reports.
    """

    frame: object
    p_FQ: np.ndarray = field(default_factory=lambda: np.zeros(3))
    name: str = ""

    def __post_init__(self):
        p = np.asarray(self.p_FQ, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"LinkPoint {self.name!r}: p_FQ must be 3 finite numbers, got {self.p_FQ!r}")
        object.__setattr__(self, "p_FQ", p)


@dataclass(frozen=True)
class DrmMatrices:
    """The inputs of ``systems.drm.evaluate`` for one state (or a stack).

    Attributes:
        M: (..., nc, nc) mass matrix (reduced by T if given).
        J_task: (..., m, nc) task (hand) Jacobian, selected rows.
        J_links: (..., L, p, nc) intermediate-link Jacobians, selected rows.
    """

    M: np.ndarray
    J_task: np.ndarray
    J_links: np.ndarray


class DrmEvaluator:
    """Evaluates DRM and its companion indices of a MultibodyPlant.

    Args:
        plant: a finalized MultibodyPlant (double).
        task: the hand (end link) point; its acceleration is the prior task.
        links: the intermediate link points i = 1..n-1 (any number >= 1).
        rows: Jacobian rows of the task, by name (module docstring).
        link_rows: rows of the intermediate links (default: ``rows``).
        T: optional default velocity map (nv x nc), ``v = T v_c``.
        scale, rtol, weights, unit_length: passed to ``systems.drm.evaluate``.
    """

    def __init__(
        self,
        plant,
        task: LinkPoint,
        links: Sequence[LinkPoint],
        *,
        rows: Sequence[str] = ("x", "y"),
        link_rows: Sequence[str] | None = None,
        T=None,
        scale: float = PAPER_SCALE,
        rtol: float = DEFAULT_RTOL,
        weights=None,
        unit_length: float = 1.0,
    ):
        if not plant.is_finalized():
            raise ValueError("DrmEvaluator: the plant must be finalized")
        if len(links) == 0:
            raise ValueError("DrmEvaluator: give at least one intermediate link")
        self._plant = plant
        self._task = task
        self._links = tuple(links)
        self._task_rows = row_indices(rows)
        self._link_rows = row_indices(rows if link_rows is None else link_rows)
        self._task_row_array = np.array(self._task_rows, dtype=int)
        self._link_row_array = np.array(self._link_rows, dtype=int)
        # The selected rows of the task's and every link's 6 x nv Jacobians,
        # stacked in that order: one index into their concatenation.
        self._stacked_rows = np.concatenate(
            [self._task_row_array]
            + [6 * (k + 1) + self._link_row_array for k in range(len(self._links))])
        self._points = (task,) + self._links
        self._world = plant.world_frame()
        self._nv = plant.num_velocities()
        self._T = None if T is None else self._check_T(T)
        self._scale = float(scale)
        self._rtol = float(rtol)
        self._weights = weights
        self._unit_length = float(unit_length)

    @property
    def plant(self):
        return self._plant

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(link.name for link in self._links)

    def _check_T(self, T) -> np.ndarray:
        T = np.asarray(T, dtype=float)
        nv = self._nv
        if T.ndim != 2 or T.shape[0] != nv:
            raise ValueError(f"T must be an (nv x nc) = ({nv} x nc) matrix, got shape {T.shape}")
        return T

    def CalcMatrices(self, context, T=None, *, zero_below: float = 0.0) -> DrmMatrices:
        """M and the selected Jacobians at the plant ``context``, reduced by
        ``T`` (argument, else the constructor's, else none). Jacobian entries
        smaller in magnitude than ``zero_below`` (after the reduction) are set
        to zero (e.g. exact zeros spoiled by round-off; 0: none)."""
        T = self._T if T is None else self._check_T(T)
        plant, world = self._plant, self._world
        M = plant.CalcMassMatrix(context)
        # The task's rows, then every link's, in one array (one row selection,
        # one product with T).
        J_all = np.concatenate([
            plant.CalcJacobianSpatialVelocity(
                context, JacobianWrtVariable.kV, point.frame, point.p_FQ, world, world)
            for point in self._points]).take(self._stacked_rows, axis=0)  # take: cheaper than [rows]
        if T is not None:
            M = T.T @ M @ T
            J_all = J_all @ T
        if zero_below > 0.0:
            J_all[np.abs(J_all) < zero_below] = 0.0
        m = len(self._task_rows)
        J_links = J_all[m:].reshape(len(self._links), len(self._link_rows), J_all.shape[-1])
        return DrmMatrices(M=M, J_task=J_all[:m], J_links=J_links)

    def CalcMatricesAtPositions(self, context, positions, T=None) -> DrmMatrices:
        """Stacks of M and Jacobians for each row of ``positions`` (N x nq).

        Sets the plant positions in ``context`` (the context is modified);
        velocities do not enter M or J.
        """
        positions = np.asarray(positions, dtype=float)
        nq = self._plant.num_positions()
        if positions.ndim != 2 or positions.shape[1] != nq:
            raise ValueError(f"positions must be (N x {nq}), got shape {positions.shape}")
        Ms, Jts, Jls = [], [], []
        for q in positions:
            self._plant.SetPositions(context, q)
            mats = self.CalcMatrices(context, T)
            Ms.append(mats.M)
            Jts.append(mats.J_task)
            Jls.append(mats.J_links)
        return DrmMatrices(M=np.stack(Ms), J_task=np.stack(Jts), J_links=np.stack(Jls))

    def Evaluate(self, matrices: DrmMatrices) -> DrmEvaluation:
        """Indices from precomputed matrices (single or stacked)."""
        return evaluate(
            matrices.M,
            matrices.J_task,
            matrices.J_links,
            scale=self._scale,
            rtol=self._rtol,
            weights=self._weights,
            unit_length=self._unit_length,
        )

    def Calc(self, context, T=None) -> DrmEvaluation:
        """All indices at the plant ``context`` (batch shape ())."""
        return self.Evaluate(self.CalcMatrices(context, T))

    def CalcAtPositions(self, context, positions, T=None) -> DrmEvaluation:
        """All indices for each row of ``positions``; batch shape (N,)."""
        return self.Evaluate(self.CalcMatricesAtPositions(context, positions, T))
