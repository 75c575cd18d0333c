"""Dynamic Reconfiguration Manipulability (DRM) and the indices it is built
from, in plain numpy (spec section 1, equations 9-26).

Every function takes the robot's joint-space inertia ``M`` (n x n) and
link-tip Jacobians ``J`` (rows x n) -- from Drake (see
``systems.drm_drake``), from a closed form, or from reduced coordinates -- and
works on *stacks*: any leading batch shape ``(...)`` is allowed, e.g.
``M.shape == (N, n, n)`` and ``J.shape == (N, m, n)`` evaluate N
configurations in one call with numpy's batched linear algebra
(``np.linalg.svd`` / ``np.linalg.solve`` on stacks). Leading shapes broadcast.

Quantities (spec numbering)
---------------------------
``J_i M^-1``                      link dynamic manipulability matrix (eq 9);
                                  the reachable link-tip accelerations for
                                  ``||tau~|| <= 1`` are the image of the unit
                                  ball, i.e. the ellipsoid
                                  ``r^T [J_i (M^T M)^-1 J_i^T]^+ r <= 1``.
``sqrt(det(J_n M^-2 J_n^T))``     Yoshikawa's dynamic manipulability.
``J_i (I - J_n^+ J_n)``           kinematic reconfiguration matrix (RM,
                                  Minami-Naito-Asakura 1999).
``J_i M^-1 [I - (J_n M^-1)^+ (J_n M^-1)]``
                                  first (dynamic) reconfiguration matrix
                                  Lambda_i (eq 14).
``J_i M^-1 (J_n M^-1)^+ r_nd''``  link-tip acceleration of the least-norm
                                  torque that meets the hand task (eq 13).

An :class:`Ellipsoid` is the image of the unit ball under one of these
matrices A (``x = A l``, ``||l|| <= 1``), i.e. eq 17 for ``A = Lambda_i``:
``x^T (A^+)^T A^+ x <= 1`` with ``x`` in the range of A. With the SVD
``A = U Sigma V^T`` its principal axes are the columns of U and its
semi-axis lengths the singular values. If ``rank(A) = r`` is smaller than the
row count, the ellipsoid is r-dimensional and lies in the range of A (eq 19).

Numerical conventions (all parameters with these defaults)
----------------------------------------------------------
``scale`` (default :data:`PAPER_SCALE` = 100)
    The paper multiplies every singular value by 100 before forming products
    and volumes. Here every singular value ``sigma_k`` is replaced by
    ``scale * sigma_k`` before the measure ``w = prod_k (scale * sigma_k)``
    (k = 1..rank), the volume ``V = c_rank * w`` and the drawing radii are
    formed; so ``w = scale**rank * prod_k sigma_k``. The matrices, axes,
    the raw ``singular_values`` and the quadratic form of eq 17 stay
    unscaled (physical units). ``scale=1`` gives the textbook numbers.
``rtol`` (default :data:`DEFAULT_RTOL` = 1e-9)
    Relative rank tolerance: a singular value counts as nonzero when
    ``sigma_k > rtol * sigma_ref``. For a pseudo-inverse and a general
    matrix sigma_ref is the matrix's own largest singular value. For
    Lambda_i = (J_i M^-1) P it is max(sigma_1(J_i M^-1), sigma_1(J_n M^-1)),
    for the RM matrix J_i (I - J_n^+ J_n) it is max(sigma_1(J_i),
    sigma_1(J_n)): the matrices before the null-space projection, i.e. the
    size of the robot's own mappings at this state. So a link that the hand
    task freezes completely (Lambda_i = 0 up to rounding), or that cannot
    move at all (J_i = 0 up to rounding, e.g. a point on a welded support
    foot), gets rank 0 instead of a rank made of round-off. The same rule
    (own sigma_1) truncates every pseudo-inverse formed here. Exact zeros of
    these matrices come out of floating point at about 1e-16 * sigma_1 (up to
    cond(M) * 1e-16 for a badly conditioned M), so 1e-9 separates them from
    genuinely small but nonzero singular values near a singular
    configuration, where the measure then goes continuously to zero. A
    matrix whose singular values are all zero has rank 0, measure 0 and
    volume 0.
Weights of the shape index (eqs 25-26)
    ``W = sum_i a_i V_i``. The paper sets ``a_i = 1 [1/m]`` for the links whose
    ellipsoid is a segment (one-dimensional) and ``a_i = 1 [1/m^2]`` for those
    whose ellipsoid is an ellipse. Here the dimension is the rank r_i of each
    link's matrix, and ``a_i = unit_length ** (-r_i)`` in 1/m^r_i, with
    ``unit_length = 1 m`` by default -- numerically ``a_i = 1``; the weight
    only records (and removes) the units. Explicit weights may be passed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from systems.lapack_kernels import einsum, solve_into, svd_reduced

PAPER_SCALE = 100.0
"""The paper's singular-value multiplier (spec 1.4)."""

DEFAULT_RTOL = 1e-9
"""Default relative rank tolerance (see module docstring)."""

__all__ = [
    "PAPER_SCALE",
    "DEFAULT_RTOL",
    "Ellipsoid",
    "DrmEvaluation",
    "unit_ball_volume",
    "pinv",
    "ellipsoid_of",
    "link_dynamic_manipulability_matrix",
    "link_dynamic_manipulability_ellipsoid",
    "dynamic_manipulability",
    "reconfiguration_matrix",
    "dynamic_reconfiguration_matrix",
    "null_space_torque_projector",
    "least_norm_torque",
    "least_norm_link_acceleration",
    "drm_ellipsoid",
    "rm_ellipsoid",
    "shape_index_weights",
    "shape_index",
    "reconfiguration_ellipsoids",
    "evaluate",
]


# ---------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------


def unit_ball_volume(m):
    """Volume c_m of the m-dimensional unit ball, spec eq 24.

    ``c_m = 2 (2 pi)^((m-1)/2) / (1*3*...*m)`` for odd m and
    ``c_m = (2 pi)^(m/2) / (2*4*...*m)`` for even m; c_0 = 1 (a point).
    Gives c_1 = 2 (segment length), c_2 = pi, c_3 = 4 pi / 3,
    c_4 = pi^2 / 2. Accepts an int or an integer array (elementwise).
    """
    m_arr = np.asarray(m)
    if m_arr.size and (np.any(m_arr < 0) or not np.issubdtype(m_arr.dtype, np.integer)):
        raise ValueError(f"unit_ball_volume: dimension must be a non-negative integer, got {m!r}")
    max_m = int(m_arr.max()) if m_arr.size else 0
    table = np.empty(max_m + 1)
    for k in range(max_m + 1):
        if k == 0:
            table[k] = 1.0
        elif k % 2 == 1:
            table[k] = 2.0 * (2.0 * math.pi) ** ((k - 1) / 2) / math.prod(range(1, k + 1, 2))
        else:
            table[k] = (2.0 * math.pi) ** (k / 2) / math.prod(range(2, k + 1, 2))
    result = table[m_arr]
    return float(result) if result.ndim == 0 else result


def _check_rtol(rtol: float) -> float:
    rtol = float(rtol)
    if not (0.0 < rtol < 1.0):
        raise ValueError(f"rtol must be in (0, 1), got {rtol}")
    return rtol


def _as_stack(name: str, a, min_ndim: int = 2) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim < min_ndim:
        raise ValueError(f"{name} must have at least {min_ndim} dimensions (..., rows, cols), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains non-finite entries")
    return arr


def _transpose(a: np.ndarray) -> np.ndarray:
    return np.swapaxes(a, -1, -2)


def _rank_mask(singular_values: np.ndarray, rtol: float) -> np.ndarray:
    """Boolean mask (..., k): singular value counts as nonzero."""
    sigma_max = singular_values[..., :1]
    return (singular_values > rtol * sigma_max) & (singular_values > 0.0)


def pinv(a, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Moore-Penrose pseudo-inverse of a stack (..., m, n) via the SVD.

    Singular values ``<= rtol * sigma_1`` are treated as zero (the same rank
    rule as everywhere in this module).
    """
    rtol = _check_rtol(rtol)
    a = _as_stack("a", a)
    return _pinv_from_svd(*np.linalg.svd(a, full_matrices=False), rtol)


def _pinv_from_svd(u: np.ndarray, s: np.ndarray, vh: np.ndarray, rtol: float) -> np.ndarray:
    """The pseudo-inverse ``V Sigma^+ U^T`` of an SVD (:func:`pinv`'s rank rule)."""
    mask = _rank_mask(s, rtol)
    s_inv = np.where(mask, 1.0 / np.where(mask, s, 1.0), 0.0)
    return _transpose(vh) @ (s_inv[..., :, None] * _transpose(u))


def _minv_right(a: np.ndarray, mass_matrix: np.ndarray) -> np.ndarray:
    """A M^-1 for symmetric positive definite M, via a batched solve."""
    # (A M^-1)^T = M^-1 A^T because M is symmetric.
    batch = np.broadcast_shapes(a.shape[:-2], mass_matrix.shape[:-2])
    a_full = np.broadcast_to(a, batch + a.shape[-2:])
    m_full = np.broadcast_to(mass_matrix, batch + mass_matrix.shape[-2:])
    return _transpose(np.linalg.solve(m_full, _transpose(a_full)))


def _check_dims(mass_matrix: np.ndarray, *jacobians: np.ndarray) -> int:
    n = mass_matrix.shape[-1]
    if mass_matrix.shape[-2] != n:
        raise ValueError(f"M must be square (..., n, n), got shape {mass_matrix.shape}")
    for jac in jacobians:
        if jac.shape[-1] != n:
            raise ValueError(f"Jacobian has {jac.shape[-1]} columns but M is {n} x {n}")
    return n


# ---------------------------------------------------------------------------
# Ellipsoids
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Ellipsoid:
    """Image of the unit ball under ``matrix`` (batched over leading axes).

    Attributes (``...`` is the batch shape, k = min(rows, cols)):
        matrix: (..., rows, cols) the mapping A (unscaled, physical units).
        axes: (..., rows, k) left singular vectors U: column j is the
            direction of the j-th principal semi-axis (only the first
            ``rank`` columns span the ellipsoid).
        singular_values: (..., k) unscaled, descending.
        rank: (...) integer, number of singular values above the tolerance
            = the ellipsoid's dimension.
        scale: the singular-value multiplier applied to ``radii``,
            ``measure`` and ``volume``.
        rtol: the relative rank tolerance used.
    """

    matrix: np.ndarray
    axes: np.ndarray
    singular_values: np.ndarray
    rank: np.ndarray
    scale: float
    rtol: float

    @property
    def dimension(self) -> np.ndarray:
        """Dimension of the ellipsoid (= rank)."""
        return self.rank

    @property
    def nonzero_mask(self) -> np.ndarray:
        """(..., k) True for the singular values that count (index < rank)."""
        k = self.singular_values.shape[-1]
        return np.arange(k) < self.rank[..., None]

    @property
    def radii(self) -> np.ndarray:
        """(..., k) scaled semi-axis lengths ``scale * sigma_j``, zero beyond
        the rank. Pair column j of ``axes`` with ``radii[..., j]`` to draw."""
        return np.where(self.nonzero_mask, self.scale * self.singular_values, 0.0)

    @property
    def measure(self) -> np.ndarray:
        """(...) product of the scaled nonzero singular values (eq 22 for
        Lambda_i: the DRMM; for the kinematic RM matrix: the RMM). Zero for
        rank 0."""
        prod = np.where(self.nonzero_mask, self.scale * self.singular_values, 1.0).prod(axis=-1)
        return np.where(self.rank > 0, prod, 0.0)

    @property
    def volume(self) -> np.ndarray:
        """(...) ``c_rank * measure`` (eqs 23-24 with the rank as dimension),
        in scaled units."""
        return unit_ball_volume(self.rank) * self.measure

    def quadratic_form(self, x) -> np.ndarray:
        """Left-hand side of eq 17, ``x^T (A^+)^T A^+ x``, unscaled.

        ``x`` has shape (..., rows) (broadcast against the batch) and may
        carry extra leading sample axes. Points of the ellipsoid give <= 1;
        its boundary gives 1 (for x in the range of A, see :meth:`project`).
        """
        x = np.asarray(x, dtype=float)
        coords = np.einsum("...rk,...r->...k", self.axes, x)
        mask = self.nonzero_mask
        inv = np.where(mask, 1.0 / np.where(mask, self.singular_values, 1.0), 0.0)
        return np.sum((coords * inv) ** 2, axis=-1)

    def project(self, x) -> np.ndarray:
        """``A A^+ x``: the part of x in the range of A (eq 19's dr*)."""
        x = np.asarray(x, dtype=float)
        u_r = np.where(self.nonzero_mask[..., None, :], self.axes, 0.0)
        coords = np.einsum("...rk,...r->...k", u_r, x)
        return np.einsum("...rk,...k->...r", u_r, coords)

    def __getitem__(self, index) -> "Ellipsoid":
        """Select batch entries (e.g. one configuration or one link)."""
        index = index if isinstance(index, tuple) else (index,)
        if Ellipsoid._uses_ellipsis(index):
            raise IndexError("Ellipsoid indexing with Ellipsis is not supported")
        return Ellipsoid(
            matrix=self.matrix[index],
            axes=self.axes[index],
            singular_values=self.singular_values[index],
            rank=self.rank[index],
            scale=self.scale,
            rtol=self.rtol,
        )

    @staticmethod
    def _uses_ellipsis(index: tuple) -> bool:
        return any(item is Ellipsis for item in index)


def ellipsoid_of(
    matrix, *, scale: float = PAPER_SCALE, rtol: float = DEFAULT_RTOL, reference_norm=None
) -> Ellipsoid:
    """The ellipsoid ``{A l : ||l|| <= 1}`` of a stack of matrices (..., m, n).

    ``reference_norm`` (...): the size against which the rank tolerance is
    measured; a singular value counts when ``> rtol * max(sigma_1,
    reference_norm)``. Without it the matrix's own sigma_1 is used. A matrix
    formed as ``B P`` with an orthogonal projector P (Lambda_i, the RM
    matrix) passes ``sigma_1(B)``: when P annihilates B completely, the
    product is floating-point noise of size 1e-16 * sigma_1(B), which its own
    sigma_1 could not recognise as zero.
    """
    rtol = _check_rtol(rtol)
    scale = float(scale)
    if not scale > 0.0:
        raise ValueError(f"scale must be positive, got {scale}")
    a = _as_stack("matrix", matrix)
    u, s, _ = np.linalg.svd(a, full_matrices=False)
    if reference_norm is None:
        rank = _rank_mask(s, rtol).sum(axis=-1)
    else:
        ref = np.maximum(np.asarray(reference_norm, dtype=float), s[..., 0])
        rank = (s > rtol * ref[..., None]).sum(axis=-1)
    return Ellipsoid(matrix=a, axes=u, singular_values=s, rank=rank, scale=scale, rtol=rtol)


# ---------------------------------------------------------------------------
# The matrices of section 1
# ---------------------------------------------------------------------------


def link_dynamic_manipulability_matrix(J_i, M) -> np.ndarray:
    """``J_i M^-1`` (eq 8-9): link-tip acceleration r~_i'' per unit torque tau~."""
    J_i = _as_stack("J_i", J_i)
    M = _as_stack("M", M)
    _check_dims(M, J_i)
    return _minv_right(J_i, M)


def link_dynamic_manipulability_ellipsoid(J_i, M, *, scale: float = PAPER_SCALE, rtol: float = DEFAULT_RTOL) -> Ellipsoid:
    """Eq 9: accelerations of link i's tip reachable with ``||tau~|| <= 1``
    and no hand task; ``r^T [J_i (M^T M)^-1 J_i^T]^+ r <= 1``. Its dimension
    is rank(J_i)."""
    return ellipsoid_of(link_dynamic_manipulability_matrix(J_i, M), scale=scale, rtol=rtol)


def dynamic_manipulability(J_n, M, *, scale: float = PAPER_SCALE) -> np.ndarray:
    """Yoshikawa's dynamic manipulability (spec 1.5), batched.

    With ``scale=1``: ``sqrt(det(J_n (M^T M)^-1 J_n^T))``, the product of all
    ``min(m, n)`` singular values of ``J_n M^-1`` (zero at a singular
    configuration). With the default scale each singular value is first
    multiplied by ``scale`` (the paper's x100 convention), i.e. the result is
    ``scale**m`` times the textbook value (m = rows of J_n <= n).
    """
    a = link_dynamic_manipulability_matrix(J_n, M)
    s = np.linalg.svd(a, compute_uv=False)
    return np.prod(float(scale) * s, axis=-1)


def reconfiguration_matrix(J_i, J_n, *, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Kinematic reconfiguration matrix ``J_i (I_n - J_n^+ J_n)`` (RM, spec
    1.5): velocity of link i's tip from joint velocities that keep the hand
    still."""
    J_i = _as_stack("J_i", J_i)
    J_n = _as_stack("J_n", J_n)
    n = J_n.shape[-1]
    if J_i.shape[-1] != n:
        raise ValueError(f"J_i has {J_i.shape[-1]} columns, J_n has {n}")
    projector = np.eye(n) - pinv(J_n, rtol) @ J_n
    return J_i @ projector


def null_space_torque_projector(J_n, M, *, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """``I_n - (J_n M^-1)^+ (J_n M^-1)`` (eq 11): projects a torque l1 onto the
    torques that produce no hand acceleration."""
    J_n = _as_stack("J_n", J_n)
    M = _as_stack("M", M)
    n = _check_dims(M, J_n)
    a = _minv_right(J_n, M)
    return np.eye(n) - pinv(a, rtol) @ a


def dynamic_reconfiguration_matrix(J_i, J_n, M, *, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """The first reconfiguration matrix (eq 14),
    ``Lambda_i = J_i M^-1 [I_n - (J_n M^-1)^+ (J_n M^-1)]``.

    ``J_i`` may carry an extra link axis, e.g. J_i (..., L, p, n) with
    J_n (..., m, n) and M (..., n, n): pass ``J_n[..., None, :, :]`` and
    ``M[..., None, :, :]`` -- or use :func:`evaluate`, which does this.
    """
    J_i = _as_stack("J_i", J_i)
    M = _as_stack("M", M)
    _check_dims(M, J_i)
    projector = null_space_torque_projector(J_n, M, rtol=rtol)
    return _minv_right(J_i, M) @ projector


def least_norm_torque(J_n, M, r_nd_ddot, *, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """First term of eq 11: ``(J_n M^-1)^+ r_nd''`` (..., n), the smallest
    torque tau~ that produces the desired hand acceleration r_nd'' (..., m)."""
    J_n = _as_stack("J_n", J_n)
    M = _as_stack("M", M)
    _check_dims(M, J_n)
    a = _minv_right(J_n, M)
    r = np.asarray(r_nd_ddot, dtype=float)
    return np.einsum("...nm,...m->...n", pinv(a, rtol), r)


def least_norm_link_acceleration(J_i, J_n, M, r_nd_ddot, *, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """The term subtracted in eq 13, ``J_i M^-1 (J_n M^-1)^+ r_nd''``: link
    i's tip acceleration caused by the least-norm torque of the hand task.
    ``r_id'' = this + Lambda_i l1`` (eqs 12, 15)."""
    J_i = _as_stack("J_i", J_i)
    M = _as_stack("M", M)
    tau = least_norm_torque(J_n, M, r_nd_ddot, rtol=rtol)
    return np.einsum("...pn,...n->...p", _minv_right(J_i, M), tau)


def _spectral_norm(a: np.ndarray) -> np.ndarray:
    return np.linalg.svd(a, compute_uv=False)[..., 0]


def drm_ellipsoid(J_i, J_n, M, *, scale: float = PAPER_SCALE, rtol: float = DEFAULT_RTOL) -> Ellipsoid:
    """The DRM ellipsoid of link i (eqs 17-19); its ``measure`` is the DRMM
    (eq 22) and its ``volume`` V_i (eq 23). Rank tolerance relative to
    ``max(sigma_1(J_i M^-1), sigma_1(J_n M^-1))`` (module docstring)."""
    J_i = _as_stack("J_i", J_i)
    J_n = _as_stack("J_n", J_n)
    M = _as_stack("M", M)
    matrix = dynamic_reconfiguration_matrix(J_i, J_n, M, rtol=rtol)
    reference = np.maximum(
        _spectral_norm(link_dynamic_manipulability_matrix(J_i, M)),
        _spectral_norm(link_dynamic_manipulability_matrix(J_n, M)),
    )
    return ellipsoid_of(matrix, scale=scale, rtol=rtol, reference_norm=reference)


def rm_ellipsoid(J_i, J_n, *, scale: float = PAPER_SCALE, rtol: float = DEFAULT_RTOL) -> Ellipsoid:
    """The kinematic RM ellipsoid of link i; ``measure`` is the RMM. Rank
    tolerance relative to ``max(sigma_1(J_i), sigma_1(J_n))``."""
    J_i = _as_stack("J_i", J_i)
    J_n = _as_stack("J_n", J_n)
    matrix = reconfiguration_matrix(J_i, J_n, rtol=rtol)
    reference = np.maximum(_spectral_norm(J_i), _spectral_norm(J_n))
    return ellipsoid_of(matrix, scale=scale, rtol=rtol, reference_norm=reference)


# ---------------------------------------------------------------------------
# Shape indices (eqs 25-26)
# ---------------------------------------------------------------------------


def shape_index_weights(rank, *, unit_length: float = 1.0) -> np.ndarray:
    """Weights ``a_i = unit_length ** (-rank_i)`` [1/m^rank_i] (eq 26).

    With the default unit length of 1 m every weight is numerically 1 and
    carries the unit 1/m^dim of its link's ellipsoid (1/m for a segment,
    1/m^2 for an ellipse), as in the paper.
    """
    unit_length = float(unit_length)
    if not unit_length > 0.0:
        raise ValueError(f"unit_length must be positive, got {unit_length}")
    return unit_length ** (-np.asarray(rank, dtype=float))


def shape_index(ellipsoids: Ellipsoid, *, weights=None, unit_length: float = 1.0) -> np.ndarray:
    """``W = sum_i a_i V_i`` over the LAST batch axis of ``ellipsoids`` (the
    link axis): DRMSI for DRM ellipsoids, RMSI for RM ellipsoids (eq 25).

    ``weights``: optional explicit a_i, broadcast against (..., L); by
    default :func:`shape_index_weights` of each ellipsoid's rank.
    """
    volume = ellipsoids.volume
    a = shape_index_weights(ellipsoids.rank, unit_length=unit_length) if weights is None else np.asarray(weights, dtype=float)
    return np.sum(a * volume, axis=-1)


# ---------------------------------------------------------------------------
# Everything at once
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class DrmEvaluation:
    """All indices of one robot state (or a batch of them).

    Batch shape ``(...)``; links on the axis after it (L links).
        drm: Ellipsoid (..., L) DRM ellipsoids; ``drm.measure`` = DRMM.
        rm: Ellipsoid (..., L) kinematic RM ellipsoids; ``rm.measure`` = RMM.
        link_dm: Ellipsoid (..., L) link dynamic manipulability (eq 9, no
            hand task).
        task_dm: Ellipsoid (...) dynamic manipulability ellipsoid of the hand
            (the task), ``J_n M^-1``.
        dynamic_manipulability: (...) Yoshikawa measure of the hand (scaled
            as ``scale`` says).
        drmsi: (...) DRM shape index (eq 25) over the L links.
        rmsi: (...) RM shape index over the L links.
    """

    drm: Ellipsoid
    rm: Ellipsoid
    link_dm: Ellipsoid
    task_dm: Ellipsoid
    dynamic_manipulability: np.ndarray
    drmsi: np.ndarray
    rmsi: np.ndarray


def _left_singular_system(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(U, sigma) of a stack (..., p, n) with p <= n, sigma descending: A = U diag(sigma) V^T.

    What the ellipsoids need of an SVD is its left half. U is taken from the
    eigenvectors of the p x p Gram matrix ``A A^T`` (one batched ``eigh``),
    and each singular value is then computed from A itself, as the norm of
    the row ``u_j^T A``. The Gram matrix only turns the axes: an error
    ``delta`` in U moves ``|u_j^T A|`` by ``delta * sigma_1`` at most, and
    ``delta`` is of the order of round-off when the singular values are
    apart (when they are close, U is not determined by A anyway and any
    rotation of the pair gives the same norms to second order). So sigma has
    an absolute error of a few ``eps * sigma_1``, as LAPACK's SVD has (unlike
    ``sqrt`` of the Gram eigenvalues, which cannot resolve a singular value
    below ``sqrt(eps) * sigma_1``: a rank-1 matrix would seem to have rank 2
    at the 1e-9 rank tolerance). tests/test_drm.py compares it with
    ``np.linalg.svd`` on random, rank-deficient and zero stacks. For the
    humanoid's ten 2 x 17 matrices it is about a third cheaper than the SVD
    call.
    """
    _, v = np.linalg.eigh(a @ _transpose(a))
    u = v[..., ::-1]                                      # descending
    b = _transpose(u) @ a                                 # rows sigma_j v_j^T
    return u, np.sqrt(np.einsum("...ij,...ij->...i", b, b))


class ReconfigurationStack(NamedTuple):
    """Eq 14 and RM for L links, stacked: index 0 of the leading axis is DRM, 1 is RM.

    matrices: (2, ..., L, p, n) ``Lambda_i`` (eq 14) and ``J_i (I - J_n^+ J_n)``.
    axes: (2, ..., L, p, p) their left singular vectors (columns, descending).
    singular_values: (2, ..., L, p) unscaled, descending.
    rank: (2, ..., L) the rank rule of the module docstring.
    task_matrices: (2, ..., m, n) ``J_n M^-1`` and ``J_n``.
    task_axes, task_singular_values: their SVD's U (2, ..., m, k) and sigma (2, ..., k).
    task_mask: (2, ..., k) the task's singular values that count.
    link_dynamic: (..., L, p, n) ``J_i M^-1`` (eq 9's matrices).
    """

    matrices: np.ndarray
    axes: np.ndarray
    singular_values: np.ndarray
    rank: np.ndarray
    task_matrices: np.ndarray
    task_axes: np.ndarray
    task_singular_values: np.ndarray
    task_mask: np.ndarray
    link_dynamic: np.ndarray


def reconfiguration_stack(M, J_task, J_links, *, rtol: float = DEFAULT_RTOL) -> ReconfigurationStack:
    """The arithmetic of :func:`reconfiguration_ellipsoids`, as stacked arrays (no Ellipsoid objects).

    For a caller that evaluates every sample of a walk (the humanoid's DRM
    monitor) and takes the DRM and RM results together. Same arguments,
    same numbers.
    """
    M = _as_stack("M", M)
    J_task = _as_stack("J_task", J_task)
    J_links = _as_stack("J_links", J_links, min_ndim=3)
    n = _check_dims(M, J_task, J_links)
    rtol = _check_rtol(rtol)
    # One batch shape for everything (broadcast only when the inputs differ;
    # np.broadcast_shapes is pure Python, so not called when they agree).
    batch = M.shape[:-2]
    if not batch == J_task.shape[:-2] == J_links.shape[:-3]:
        batch = np.broadcast_shapes(M.shape[:-2], J_task.shape[:-2], J_links.shape[:-3])
    if M.shape[:-2] != batch:
        M = np.broadcast_to(M, batch + M.shape[-2:])
    if J_task.shape[:-2] != batch:
        J_task = np.broadcast_to(J_task, batch + J_task.shape[-2:])
    if J_links.shape[:-3] != batch:
        J_links = np.broadcast_to(J_links, batch + J_links.shape[-3:])
    m = J_task.shape[-2]
    L, p = J_links.shape[-3:-1]

    # J_n M^-1 and every J_i M^-1 in one linear solve ((J M^-1)^T = M^-1 J^T, M symmetric).
    stacked = np.concatenate((J_task, J_links.reshape(batch + (L * p, n))), axis=-2)
    a_all = _transpose(np.linalg.solve(M, _transpose(stacked)))
    a_task = a_all[..., :m, :]                              # J_n M^-1, (..., m, n)
    a_links = a_all[..., m:, :].reshape(J_links.shape)      # J_i M^-1, (..., L, p, n)

    # Per configuration: one SVD call for J_n M^-1 and J_n. With A = U S V^T
    # of rank r, A^+ A = V_r V_r^T, so the null-space projectors (eq 11, and
    # RM's I - J_n^+ J_n) are I - V_r V_r^T ((2, ..., n, n): dynamic, kinematic).
    task_matrices = np.concatenate((a_task[None], J_task[None]))
    u_t, s_t, vh_t = np.linalg.svd(task_matrices, full_matrices=False)
    task_mask = s_t > rtol * s_t[..., :1]
    v_r = vh_t * task_mask[..., None]
    projectors = np.eye(n) - _transpose(v_r) @ v_r

    # Per link, both matrices in one product:
    # [Lambda_i (eq 14); J_i (I - J_n^+ J_n)] = [J_i M^-1; J_i] [P_dyn; P_kin].
    before = np.concatenate((a_links[None], J_links[None]))       # (2, ..., L, p, n)
    matrices = before @ projectors[..., None, :, :]
    if p <= n:
        # The projected matrices' left singular system and, in the same
        # calls, the largest singular value of the matrices before the
        # projection (a rank reference).
        u_both, s_both = _left_singular_system(np.concatenate((matrices[None], before[None])))
        u, s, sigma1_before = u_both[0], s_both[0], s_both[1][..., 0]
    else:
        u, s, _ = np.linalg.svd(matrices, full_matrices=False)
        sigma1_before = np.linalg.svd(before, compute_uv=False)[..., 0]
    # Rank references (module docstring): the matrix itself, the link's
    # matrix before the projection and the task's, whichever is largest.
    reference = np.maximum(np.maximum(sigma1_before, s_t[..., :1]), s[..., 0])
    rank = (s > rtol * reference[..., None]).sum(axis=-1)
    return ReconfigurationStack(matrices=matrices, axes=u, singular_values=s, rank=rank,
                                task_matrices=task_matrices, task_axes=u_t,
                                task_singular_values=s_t, task_mask=task_mask,
                                link_dynamic=a_links)



# ---------------------------------------------------------------------------
# One configuration, fast: the singular systems without the matrices
# ---------------------------------------------------------------------------


@functools.lru_cache(maxsize=8)
def _identity(n: int) -> np.ndarray:
    """The n x n identity, read-only (made once per size)."""
    eye = np.eye(n)
    eye.flags.writeable = False
    return eye


# U = [[cos t, -sin t], [sin t, cos t]] = cos(t + _ROTATION_PHASES).
_ROTATION_PHASES = np.array([[0.0, 0.5 * math.pi], [-0.5 * math.pi, 0.0]])
_ROTATION_PHASES.flags.writeable = False


def _symmetric_2x2_eigenvectors(gram: np.ndarray) -> np.ndarray:
    """Orthonormal eigenvectors (columns, the larger eigenvalue's first) of a
    stack of symmetric 2 x 2 matrices (..., 2, 2), in closed form.

    For ``[[a, b], [b, c]]`` the eigenvector of the larger eigenvalue is
    ``(cos t, sin t)`` with ``t = atan2(2 b, a - c) / 2`` (the angle that
    diagonalises the matrix, Jacobi's rotation), the other ``(-sin t, cos t)``;
    the rotation matrix is formed as ``cos(t + phases)`` (one call). The
    angle's error is of the order of ``eps |G| / (lambda_1 - lambda_2)``, as
    LAPACK's; a zero matrix gives the identity (to ``cos(pi/2)`` = 6e-17).
    """
    b = gram[..., 0, 1]
    angle = 0.5 * np.arctan2(b + b, gram[..., 0, 0] - gram[..., 1, 1])
    return np.cos(angle[..., None, None] + _ROTATION_PHASES)


class ReconfigurationSpectra(NamedTuple):
    """Eq 14 and RM for L links at one configuration, without the matrices: index 0 is DRM, 1 is RM.

    axes: (2, L, p, p) left singular vectors of ``Lambda_i`` (eq 14) and of
        ``J_i (I - J_n^+ J_n)`` (columns, descending; a column's sign is free).
    singular_values: (2, L, p) unscaled, descending.
    rank: (2, L) the rank rule of the module docstring.
    task_singular_values: (2, m) of ``J_n M^-1`` and of ``J_n``, unscaled, descending.
    """

    axes: np.ndarray
    singular_values: np.ndarray
    rank: np.ndarray
    task_singular_values: np.ndarray


def reconfiguration_spectra(M, J_task, J_links, *, rtol: float = DEFAULT_RTOL) -> ReconfigurationSpectra:
    """The singular systems of :func:`reconfiguration_stack` at one configuration, cheaply.

    What the humanoid's DRM monitor needs at every sample: the axes (up to
    the sign of each column), singular values, ranks (the same rule) and the
    task's singular values of :func:`reconfiguration_stack`, equal to
    rounding (tests/test_drm.py compares the two), without the matrices and
    at about half its cost.

    Method, for one configuration with two-row link points (p = 2): the same
    solve, task SVD and products as :func:`reconfiguration_stack` (so the same
    matrices ``Lambda_i`` and ``J_i (I - J_n^+ J_n)``, bit for bit), with
    numpy's LAPACK kernels called without numpy's Python wrappers
    (:mod:`systems.lapack_kernels`); then, instead of a symmetric eigensolver for
    the links' 2 x 2 Gram matrices (after and before the projection: the
    largest singular value before it is a rank reference), their
    eigenvectors in closed form (:func:`_symmetric_2x2_eigenvectors`) and the
    singular values from the rows ``u_j^T A``, as :func:`_left_singular_system`
    does. Everything else
    (batches, p != 2, fewer joints than rows, a task whose rank the rule
    does not find full, non-finite results) goes through
    :func:`reconfiguration_stack` (its numbers, its errors for bad input).

    Args:
        M: (n, n) joint-space inertia, symmetric positive definite.
        J_task: (m, n) Jacobian of the task point.
        J_links: (L, p, n) Jacobians of the L intermediate points.
    """
    rtol = _check_rtol(rtol)
    M = np.asarray(M, dtype=float)
    J_task = np.asarray(J_task, dtype=float)
    J_links = np.asarray(J_links, dtype=float)
    if J_task.ndim == 2 and J_links.ndim == 3 and M.ndim == 2:
        m, n = J_task.shape
        L, p = J_links.shape[:2]
        if p == 2 and m + p <= n and M.shape == (n, n) and J_links.shape[2] == n:
            spectra = _planar_spectra(M, J_task, J_links, rtol)
            if spectra is not None:
                return spectra
    return _spectra_of_stack(reconfiguration_stack(M, J_task, J_links, rtol=rtol))


def _spectra_of_stack(stack: ReconfigurationStack) -> ReconfigurationSpectra:
    """A ReconfigurationStack's singular systems (the general path of :func:`reconfiguration_spectra`)."""
    return ReconfigurationSpectra(
        axes=stack.axes, singular_values=stack.singular_values, rank=stack.rank,
        task_singular_values=stack.task_singular_values)


def _planar_spectra(M, J_task, J_links, rtol: float) -> ReconfigurationSpectra | None:
    """:func:`reconfiguration_spectra` for p = 2 and a full-rank task (None: take the general path)."""
    m, n = J_task.shape
    L, p = J_links.shape[:2]
    # transposed[0] = (J M^-1)^T = M^-1 J^T (M symmetric), transposed[1] = J^T,
    # the task's columns first: DRM and RM.
    transposed = np.empty((2, n, m + L * p))
    transposed[1, :, :m] = J_task.T
    transposed[1, :, m:] = J_links.reshape(L * p, n).T
    solve_into(M, transposed[1], transposed[0])
    # The task's SVD, J_n M^-1 = U S V^T (resp. J_n): with full rank (the rank
    # rule keeps all m singular values) its null-space projector is I - V V^T.
    _, task_sigma, task_vh = svd_reduced(transposed[:, :, :m].swapaxes(-1, -2))
    (dynamic_first, *_, dynamic_last), (kinematic_first, *_, kinematic_last) = task_sigma.tolist()
    if not (dynamic_last > rtol * dynamic_first and kinematic_last > rtol * kinematic_first):
        return None
    projectors = _identity(n) - task_vh.swapaxes(-1, -2) @ task_vh
    # both[1] = the links' matrices before the projection, [J_i M^-1; J_i] (2, L, p, n);
    # both[0] = after it, [Lambda_i; J_i (I - J_n^+ J_n)] = both[1] [P_dyn; P_kin]
    # (eq 14 and RM: reconfiguration_stack's products, the same numbers).
    both = np.empty((2, 2, L, p, n))
    both[1].reshape(2, L * p, n)[...] = transposed[:, :, m:].swapaxes(-1, -2)
    np.matmul(both[1], projectors[:, None], out=both[0])
    # The left singular systems of all of them (the largest singular value
    # before the projection is a rank reference).
    axes = _symmetric_2x2_eigenvectors(both @ both.swapaxes(-1, -2))
    rows = axes.swapaxes(-1, -2) @ both                     # rows sigma_j v_j^T
    sigma_both = np.sqrt(einsum("...ij,...ij->...i", rows, rows))
    sigma = sigma_both[0]
    if not math.isfinite(sigma.sum()):
        return None
    # Rank references (module docstring): the matrix itself, the link's
    # matrix before the projection and the task's, whichever is largest
    # (for 2 x L rows of two singular values a Python loop is cheaper than
    # numpy's calls, and gives the same products and comparisons).
    (dynamic_after, kinematic_after), (dynamic_before, kinematic_before) = sigma_both.tolist()
    rank = np.array([
        [(s_1 > tolerance) + (s_2 > tolerance)
         for (s_1, s_2), (before_1, _) in zip(after, before)
         for tolerance in (rtol * max(before_1, task_first, s_1),)]
        for after, before, task_first in ((dynamic_after, dynamic_before, dynamic_first),
                                          (kinematic_after, kinematic_before, kinematic_first))])
    return ReconfigurationSpectra(axes=axes[0], singular_values=sigma, rank=rank,
                                  task_singular_values=task_sigma)


def reconfiguration_ellipsoids(
    M,
    J_task,
    J_links,
    *,
    scale: float = PAPER_SCALE,
    rtol: float = DEFAULT_RTOL,
    with_link_dm: bool = True,
) -> tuple[Ellipsoid, Ellipsoid, Ellipsoid | None, Ellipsoid]:
    """The ellipsoids of eq 9, 14-19 and RM for L links at once: (drm, rm, link_dm, task_dm).

    The one implementation of eq 14 in this project (its arithmetic is
    :func:`reconfiguration_stack`): :func:`evaluate` and the walking
    humanoid's DRM monitor (systems/drm_monitor.py) call it; the per-link
    functions (:func:`drm_ellipsoid`, :func:`rm_ellipsoid`) give the same
    ranks and radii (tests/test_drm.py, tests/test_drm_monitor.py).

    Args:
        M: (..., n, n) joint-space inertia, symmetric positive definite.
        J_task: (..., m, n) Jacobian of the hand (task) point.
        J_links: (..., L, p, n) Jacobians of the L intermediate link tips (p <= n).
        with_link_dm: also return the links' dynamic manipulability
            ellipsoids ``J_i M^-1`` (eq 9); None in their place otherwise.

    Returns Ellipsoid stacks (..., L) for ``Lambda_i = J_i M^-1 [I - (J_n
    M^-1)^+ (J_n M^-1)]`` (drm), ``J_i (I - J_n^+ J_n)`` (rm) and ``J_i M^-1``
    (link_dm), and the task's ``J_n M^-1`` (task_dm, (...)). The rank of drm
    and rm is relative to the matrices before the null-space projection
    (module docstring): ``max(sigma_1(J_i M^-1), sigma_1(J_n M^-1))`` and
    ``max(sigma_1(J_i), sigma_1(J_n))``. Cost: one linear solve, one SVD
    call for the task's two matrices and one symmetric eigensolver call for
    all links' matrices (:func:`_left_singular_system`), whatever L.
    """
    scale = float(scale)
    if not scale > 0.0:
        raise ValueError(f"scale must be positive, got {scale}")
    rtol = _check_rtol(rtol)
    st = reconfiguration_stack(M, J_task, J_links, rtol=rtol)
    drm = Ellipsoid(matrix=st.matrices[0], axes=st.axes[0], singular_values=st.singular_values[0],
                    rank=st.rank[0], scale=scale, rtol=rtol)
    rm = Ellipsoid(matrix=st.matrices[1], axes=st.axes[1], singular_values=st.singular_values[1],
                   rank=st.rank[1], scale=scale, rtol=rtol)
    link_dm = ellipsoid_of(st.link_dynamic, scale=scale, rtol=rtol) if with_link_dm else None
    task_dm = Ellipsoid(matrix=st.task_matrices[0], axes=st.task_axes[0],
                        singular_values=st.task_singular_values[0],
                        rank=st.task_mask[0].sum(axis=-1), scale=scale, rtol=rtol)
    return drm, rm, link_dm, task_dm


def evaluate(
    M,
    J_task,
    J_links,
    *,
    scale: float = PAPER_SCALE,
    rtol: float = DEFAULT_RTOL,
    weights=None,
    unit_length: float = 1.0,
) -> DrmEvaluation:
    """Evaluate DRM, RM, link dynamic manipulability and the shape indices.

    Args:
        M: (..., n, n) joint-space inertia, symmetric positive definite.
        J_task: (..., m, n) Jacobian of the hand (task) point.
        J_links: (..., L, p, n) Jacobians of the L intermediate link tips.
        scale, rtol: see the module docstring.
        weights, unit_length: shape-index weights, see :func:`shape_index`.
    """
    drm, rm, link_dm, task_dm = reconfiguration_ellipsoids(
        M, J_task, J_links, scale=scale, rtol=rtol)
    yoshikawa = np.prod(float(scale) * task_dm.singular_values, axis=-1)
    return DrmEvaluation(
        drm=drm,
        rm=rm,
        link_dm=link_dm,
        task_dm=task_dm,
        dynamic_manipulability=yoshikawa,
        drmsi=shape_index(drm, weights=weights, unit_length=unit_length),
        rmsi=shape_index(rm, weights=weights, unit_length=unit_length),
    )
