"""Floquet multipliers of a walk: the stride map on a Poincare section, by central differences.

The method (:func:`floquet_multipliers`) is independent of the walker: given a
batch stride map ``P`` (a list of perturbations delta -> a list of P(z* + delta))
and a fixed point z*, the Jacobian of P at z* is estimated column by column by
central differences,

    J[:, i] = (P(z* + h s_i e_i) - P(z* - h s_i e_i)) / (2 h s_i),

and its eigenvalues are the Floquet multipliers; the limit cycle is locally
stable when they all lie inside the unit circle. ``tests/test_stability.py``
checks it on maps whose multipliers are known in closed form.

The event section (``section="event"``, vls-stability --section event)
----------------------------------------------------------------------
A hypersurface of the state: g = base x - support (right) foot x - value
crossed upward, once per stride, z interpolated linearly between the 1 ms
plant samples around the crossing (:func:`interpolated_crossing`). The runs
start at a plant sample ``restart_lead_s`` before the walk's crossing, from
the walk's own Context (all discrete states as the walk had them), the
perturbation written into the plant state; each run gives the crossing of its
own stride z_s and of the next z_e, and the map's Jacobian on the section's
tangent space solves A (B^T DS) = B^T DE (:func:`section_map_jacobian`).
The walker's map is piecewise smooth (the gait-state system's decisions on
its 3 ms grid), so each column is decision-clean
(:func:`decision_clean_column`): its step shrinks until the perturbed runs
take the unperturbed run's decisions. docs/stability.md has the reasons and
the measurements.

The delay section (``section="delay"``, vls-stability's default)
----------------------------------------------------------------
Section: ``section_delay_s`` (default 0.15 s, a whole number of gait
periods) after the gait-state system's update that exchanges the legs and
makes the scenario's initial support leg the support leg again (every second
exchange), just after that gait update. One stride is two steps, so the map
returns to the same support leg and needs no left-right mirroring (the waist
feed-forward of eq. 33 changes sign with the support leg). The section is
timed by the controller's own clock (t1): at 0.15 s the landing impact is
over and the swing foot is in the air, so a perturbed posture does not push a
foot into the ground, and the section moves with the exchange instead of
cutting the impact.

Section coordinates z (39 for the humanoid), relative to the support foot,
its forward position left out (the walk is invariant to it): the support
foot's height (above the ground at its x) and pitch, the 17 joint angles, the
support foot's forward, vertical and pitch velocities, and the 17 joint
rates. The base (x, z, pitch and their rates) follows from the support foot:
:meth:`WalkerStrideMap.set_section_state` writes z with the support foot kept
at its forward position, so perturbing a joint moves the body about the
support foot, not the foot into the ground.

The discrete states of the controller and the gait-state system:

- the gait-state memory and the controller's exchange memory (desired-head
  reference, accepted t1, swing-foot start) are reset at the exchange from the
  plant state and the contact (tests/test_stability.py proves both); at the
  section they hold what the exchange 0.15 s earlier set: the support side,
  t1 (the section time minus the delay), and two positions, the desired-head
  reference and the swing foot's start, which are functions of the state at
  that exchange;
- the controller's zero-order-hold outputs (actuation, joint-PD targets) are
  those of its last update (0.25 ms to 3 ms before the section).

These are not perturbed: every perturbed run keeps the walk's own values of
them at the section, so the Jacobian computed is the plant block of the full
map's (the stated approximation of docs/stability.md).

Each perturbed run starts from the walk's own section state (the warm-up walk
is simulated in every worker: the same scenario gives the same bits; the
workers' section states are compared), changes z, and simulates with
initialization events suppressed to the section of the next stride (or a
fall, or ``max_stride_s``); its columns are decision-clean as the event
section's, the decisions including each foot's contact flags
(:meth:`WalkerStrideMap._decision`). The runs go through the project's Dask
engine (diagrams/engine.py, :func:`map_engine`), one task per worker
(:func:`walker_clean_columns`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np


# ---------------------------------------------------------------- the method
def central_difference_deltas(dimension: int, h: float, scales=None) -> list:
    """[0, +h s_0 e_0, -h s_0 e_0, +h s_1 e_1, ...]: the runs of one central-difference Jacobian."""
    scales = np.ones(dimension) if scales is None else np.asarray(scales, dtype=float)
    deltas = [np.zeros(dimension)]
    for i in range(dimension):
        for sign in (+1.0, -1.0):
            delta = np.zeros(dimension)
            delta[i] = sign * h * scales[i]
            deltas.append(delta)
    return deltas


def central_difference_jacobian(map_batch, dimension: int, h: float, scales=None):
    """Jacobian of a batch map at z* by central differences; returns (J, P(z*), results).

    map_batch: list of perturbation vectors delta -> list of P(z* + delta)
    (arrays, NaN where a run failed). scales: per-coordinate scale s_i of the
    step (default 1): coordinate i is perturbed by +-h s_i.
    """
    scales = np.ones(dimension) if scales is None else np.asarray(scales, dtype=float)
    results = [np.asarray(r, dtype=float)
               for r in map_batch(central_difference_deltas(dimension, h, scales))]
    p_star = results[0]
    J = np.empty((len(p_star), dimension))
    for i in range(dimension):
        J[:, i] = (results[1 + 2 * i] - results[2 + 2 * i]) / (2.0 * h * scales[i])
    return J, p_star, results


def floquet_multipliers_at_sizes(map_batch, dimension: int, sizes, scales=None) -> list:
    """floquet_multipliers at several perturbation sizes, all runs in one batch (one pool).

    The zero perturbation is run once per size (the runs are independent; a
    deterministic map gives the same P(z*) each time).
    """
    deltas_per_size = [central_difference_deltas(dimension, h, scales) for h in sizes]
    results = map_batch([d for deltas in deltas_per_size for d in deltas])
    estimates, start = [], 0
    for h, deltas in zip(sizes, deltas_per_size):
        chunk = results[start:start + len(deltas)]
        start += len(deltas)
        estimates.append(floquet_multipliers(lambda _d, chunk=chunk: chunk, dimension, h, scales))
    return estimates


def multipliers_of(J: np.ndarray) -> np.ndarray:
    """Eigenvalues of J sorted by decreasing modulus (then by real part)."""
    eigenvalues = np.linalg.eigvals(J)
    order = np.lexsort((-eigenvalues.real, -np.abs(eigenvalues)))
    return eigenvalues[order]


def floquet_multipliers(map_batch, dimension: int, h: float, scales=None) -> dict:
    """Multipliers of a batch stride map at its fixed point (see the module doc)."""
    J, p_star, results = central_difference_jacobian(map_batch, dimension, h, scales)
    failed = [i for i, r in enumerate(results) if not np.all(np.isfinite(r))]
    if failed:
        return {"jacobian": J, "p_star": p_star, "multipliers": None, "failed_runs": failed}
    return {"jacobian": J, "p_star": p_star, "multipliers": multipliers_of(J), "failed_runs": []}


# ------------------------------------------- a section defined by the state
def interpolated_crossing(g_before: float, g_after: float, z_before, z_after):
    """(s, z): where g crosses 0 between two samples, z interpolated linearly at that fraction.

    g_before < 0 <= g_after; s = -g_before / (g_after - g_before) in (0, 1].
    The interpolated point moves continuously when the crossing moves past a
    sample (s -> 1 before, s -> 0 after give the same point), which is what
    makes a sampled orbit's section map continuous.
    """
    s = -g_before / (g_after - g_before)
    z_before, z_after = np.asarray(z_before, dtype=float), np.asarray(z_after, dtype=float)
    return float(s), z_before + s * (z_after - z_before)


def tangent_basis(gradient) -> np.ndarray:
    """An orthonormal basis (n x n-1) of the section's tangent space {dz : gradient . dz = 0}."""
    gradient = np.asarray(gradient, dtype=float)
    _, _, vt = np.linalg.svd(gradient.reshape(1, -1))
    return vt[1:].T


def section_map_jacobian(DS: np.ndarray, DE: np.ndarray, gradient) -> dict:
    """The section map's Jacobian on the section's tangent space, from perturbations off it.

    The perturbations are applied to a state before the section (a plant
    sample before the crossing, where a state exists); DS[:, i] is the
    derivative of the crossing in that stride (z_s) along perturbation i and
    DE[:, i] of the crossing one stride later (z_e). Both lie on the section,
    and z_e = P(z_s), so DP DS = DE. In a basis B of the tangent space
    (gradient . B = 0), A (B^T DS) = B^T DE is solved by least squares
    (n equations per row for n - 1 unknowns: the flow direction, which moves
    neither crossing of an autonomous flow, is in the null space of both);
    ``residual`` is |A B^T DS - B^T DE| / |B^T DE| (Frobenius), 0 for a map
    of the section alone, larger where the run depends on more than z_s (the
    walker's controller schedule relative to the state).
    """
    B = tangent_basis(gradient)
    S, E = B.T @ DS, B.T @ DE
    A = E @ np.linalg.pinv(S)
    norm = float(np.linalg.norm(E))
    singular = np.linalg.svd(S, compute_uv=False)
    return {"A": A, "basis": B,
            "residual": float(np.linalg.norm(A @ S - E) / norm) if norm > 0 else 0.0,
            "start_singular_values": singular,
            "off_section": float(np.abs(np.asarray(gradient) @ DS).max())}


def floquet_multipliers_on_section(map_batch, dimension: int, h: float, gradient,
                                   scales=None) -> dict:
    """Multipliers of a section map from runs that start before the section.

    map_batch: perturbations delta -> list of [z_s, z_e] (2 n values: the
    crossing of the run's own stride and the next one, NaN where a run
    failed); gradient: the section function's gradient in z at the fixed
    point. Central differences give DS and DE (:func:`section_map_jacobian`),
    the multipliers are the eigenvalues of A (n - 1 of them).
    """
    J, p_star, results = central_difference_jacobian(map_batch, dimension, h, scales)
    n = dimension
    failed = [i for i, r in enumerate(results) if not np.all(np.isfinite(r))]
    out = {"jacobian_start": J[:n], "jacobian_end": J[n:], "z_start": p_star[:n],
           "p_star": p_star[n:], "failed_runs": failed, "multipliers": None,
           "jacobian": None, "residual": None}
    if failed:
        return out
    section = section_map_jacobian(J[:n], J[n:], gradient)
    out.update(jacobian=section["A"], basis=section["basis"], residual=section["residual"],
               start_singular_values=section["start_singular_values"],
               off_section=section["off_section"], multipliers=multipliers_of(section["A"]))
    return out


def decision_clean_column(run, index: int, dimension: int, *, size: float, min_size: float,
                          reference, shrink: float = 4.0, halving: bool = False,
                          scale: float = 1.0) -> dict:
    """Central-difference column i of a piecewise-smooth map, within the piece that holds z*.

    run(delta) -> (P(z* + delta), decisions): the map's value and the discrete
    decisions taken on the way (any comparable value; for the walker, the
    gait-state updates at which an exchange or a toe pivot changed);
    reference: the decisions of the unperturbed run. The step starts at
    ``size`` and is divided by ``shrink`` until both runs (+h and -h) take the
    reference's decisions (the column is then that of the smooth piece, not a
    jump divided by 2h) or the step would fall below ``min_size`` (the column
    is kept, marked not clean). With ``halving`` the runs at h/2 are added
    (``half``), with their own clean flag. ``tried`` lists each step and
    whether it was clean.
    """
    h, tried = float(size), []
    while True:
        delta = np.zeros(dimension)
        delta[index] = h * scale
        plus, plus_decisions = run(delta)
        minus, minus_decisions = run(-delta)
        clean = plus_decisions == reference and minus_decisions == reference
        tried.append({"h": h, "clean": bool(clean)})
        if clean or h / shrink < min_size:
            break
        h /= shrink
    record = {"index": index, "h": h, "clean": bool(clean), "tried": tried,
              "plus": np.asarray(plus, dtype=float).tolist(),
              "minus": np.asarray(minus, dtype=float).tolist()}
    if halving:
        delta = np.zeros(dimension)
        delta[index] = 0.5 * h * scale
        half_plus, half_plus_decisions = run(delta)
        half_minus, half_minus_decisions = run(-delta)
        record["half"] = {"h": 0.5 * h,
                          "clean": bool(half_plus_decisions == reference
                                        and half_minus_decisions == reference),
                          "plus": np.asarray(half_plus, dtype=float).tolist(),
                          "minus": np.asarray(half_minus, dtype=float).tolist()}
    return record


def jacobian_from_columns(records, dimension: int, *, half: bool = False,
                          scales=None) -> np.ndarray:
    """J[:, i] = (P(+h_i) - P(-h_i)) / 2 h_i s_i from decision_clean_column records."""
    scales = np.ones(dimension) if scales is None else np.asarray(scales, dtype=float)
    by_index = {r["index"]: (r["half"] if half else r) for r in records}
    first = np.asarray(by_index[0]["plus"])
    J = np.empty((len(first), dimension))
    for i in range(dimension):
        r = by_index[i]
        J[:, i] = (np.asarray(r["plus"]) - np.asarray(r["minus"])) / (2.0 * r["h"] * scales[i])
    return J


def multiplier_change(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance between two multiplier sets matched one to one (optimal for small sets).

    Greedy matching by distance over the sorted lists is enough for well
    separated multipliers; pairs are matched by the Hungarian-free greedy rule:
    repeatedly the closest remaining pair.
    """
    a, b = list(np.asarray(a)), list(np.asarray(b))
    worst = 0.0
    while a:
        distances = np.abs(np.subtract.outer(np.array(a), np.array(b)))
        i, j = np.unravel_index(np.argmin(distances), distances.shape)
        worst = max(worst, float(distances[i, j]))
        a.pop(i)
        b.pop(j)
    return worst


def map_serial(function, payloads):
    """Applies function to each payload in this process (the engine's interface, serially)."""
    return [function(payload) for payload in payloads]


def map_engine(function, payloads, *, workers: int | None = None,
               scheduler: str | None = None, finished: list | None = None, poll=None):
    """Applies function to each payload on the project's Dask engine, results in payload order.

    diagrams/engine.py: a LocalCluster of `workers` single-threaded processes,
    or the cluster at `scheduler`; each task builds its own diagram from its
    payload (diagrams do not pickle). A task that fails raises RuntimeError
    naming it (a stride map with a hole has no Jacobian). finished, if given,
    receives each value as its task ends (what an interrupted caller keeps).
    poll: the engine's stop check while it waits (Engine.map_unordered).
    """
    from diagrams.engine import Engine

    payloads = list(payloads)
    results = [None] * len(payloads)
    with Engine(workers=workers if scheduler is None else None, scheduler=scheduler) as engine:
        for result in engine.map_unordered(function, payloads, key_prefix="vls-stability", poll=poll):
            if result.error:
                raise RuntimeError(f"stability task {result.index} failed: {result.error}")
            results[result.index] = result.value
            if finished is not None:
                finished.append(result.value)
    return results


# ---------------------------------------------------------- the walker's map
SECTION_KINDS = ("delay", "event")


@dataclass(frozen=True)
class SectionDefinition:
    """Where the walker's stride map samples the walk (written to stability.json)."""

    # The support leg at the section: the stride closes when this side is the support again.
    support_side: str
    # Coordinate names of z, in order.
    coordinates: tuple
    # "delay": a fixed time after the closing exchange (t1, a gait-state update);
    # "event": the state crosses a hypersurface (event_function = event_value_m, upward).
    kind: str = "delay"
    # delay: time of the section after that exchange [s] (a whole number of gait periods).
    delay_s: float = 0.15
    # event: value of base x - support foot x [m] where the section lies (0: the base
    # above the support foot's origin, mid-stance).
    event_value_m: float = 0.0
    # event: the perturbed runs start this long before the walk's crossing [s] (whole
    # plant steps), where a plant state exists, and cross the section in that stride.
    restart_lead_s: float = 0.03
    # Exchanges per stride (2: a full gait cycle, no mirroring).
    steps_per_stride: int = 2

    @property
    def event_function(self) -> str:
        return (f"g(x) = base_x - {self.support_side}_foot_x - value [m] (world x of the "
                f"floating base's planar joint minus that of the {self.support_side}_foot "
                "body's origin), crossed upward")

    def describe(self) -> str:
        coordinates = ("z = the support foot's height and pitch, the 17 joint angles, the "
                       "support foot's forward, vertical and pitch velocities and the 17 joint "
                       "rates (the forward position left out; the base follows from the support "
                       "foot)")
        if self.kind == "event":
            return (f"event section: {self.event_function}, value {self.event_value_m:g} m, "
                    f"while the {self.support_side} leg is the support leg (once per stride "
                    f"of {self.steps_per_stride} steps), z interpolated linearly between the "
                    "1 ms plant samples at the crossing; " + coordinates + "; the runs start "
                    f"{self.restart_lead_s:g} s before the walk's crossing from the walk's own "
                    "Context (controller and gait-state memory), the perturbation written into "
                    "the plant state there; the multipliers are those of the map restricted to "
                    "the section's tangent space (least squares over the crossings in the "
                    "run's own stride and one stride later)")
        return (f"{self.delay_s:.3f} s after the gait-state update (t1) that exchanges the legs "
                f"with the {self.support_side} leg becoming the support leg, every "
                f"{self.steps_per_stride}nd exchange (one stride = {self.steps_per_stride} "
                "steps); " + coordinates + "; the controller's and gait-state system's memory "
                "at the section are the walk's own (set at the exchange), not perturbed")


def _scenario_for_stability(scenario):
    """The scenario as the map runs it: the DRM monitor off (it only observes)."""
    scenario = dataclasses.replace(scenario)
    scenario.drm_monitor = dataclasses.replace(scenario.drm_monitor, enabled=False)
    return scenario


class WalkerStrideMap:
    """The stride map of one scenario in this process: a built diagram and the section state."""

    def __init__(self, scenario, *, warmup_strides: int, section: str = "delay",
                 section_delay_s: float = 0.15, event_value_m: float = 0.0,
                 restart_lead_s: float = 0.03, max_stride_s: float = 3.0):
        from pydrake.systems.analysis import Simulator

        from diagrams.walking import build_walking_diagram

        self.scenario = _scenario_for_stability(scenario)
        self.diagram, self.handles = build_walking_diagram(self.scenario)
        self.plant = self.handles.plant
        humanoid = self.handles.humanoid
        self.instance = humanoid.model_instance
        self.simulator = Simulator(self.diagram)
        self.root = self.simulator.get_mutable_context()
        self.handles.set_initial_state(self.root)
        self.gait_context = self.handles.gait_state.GetMyContextFromRoot(self.root)
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.root)
        self.period = self.handles.gait_state.params.period
        self.offset = self.handles.gait_state.update_offset
        self.support_side = self.scenario.gait.initial_support_side
        if section not in SECTION_KINDS:
            raise ValueError(f"section must be one of {SECTION_KINDS}, got {section!r}")
        self.kind = section
        self.dt = self.plant.time_step()
        # The section's delay after the exchange: a whole number of gait periods (the event
        # section starts its search just after the exchange).
        self.delay_updates = (max(0, int(round(section_delay_s / self.period)))
                              if section == "delay" else 0)
        self.section_delay_s = self.delay_updates * self.period
        self.event_value_m = float(event_value_m)
        self.restart_lead_samples = max(1, int(round(restart_lead_s / self.dt)))
        self.max_stride_s = float(max_stride_s)
        self.steps_per_stride = 2
        self.slope = self.scenario.ground_slope_rad
        names = self.plant.GetPositionNames(self.instance, add_model_instance_prefix=False)
        v_names = self.plant.GetVelocityNames(self.instance, add_model_instance_prefix=False)
        if tuple(names[:3]) != ("base_x_x", "base_z_x", "base_pitch_q"):
            raise RuntimeError(f"expected the sagittal base first, got {names[:3]}")
        side = self.support_side
        self.foot = self.plant.GetBodyByName(f"{side}_foot", self.instance)
        positions = {name: i for i, name in enumerate(names)}
        # The support leg's joints between the pelvis and the foot (foot pitch = their sum + base).
        self._leg = [positions[f"{side}_{joint}_q"] for joint in ("hip", "knee", "ankle")]
        self.section = SectionDefinition(
            support_side=side,
            coordinates=tuple(["support_foot_z", "support_foot_pitch"] + names[3:]
                              + ["support_foot_vx", "support_foot_vz", "support_foot_wy"]
                              + v_names[3:]),
            kind=section, delay_s=self.section_delay_s if section == "delay" else 0.0,
            event_value_m=self.event_value_m,
            restart_lead_s=self.restart_lead_samples * self.dt if section == "event" else 0.0)
        # What the last run_from_section saw: times of its crossings and closing exchange.
        self.last_run = {}
        self.simulator.Initialize()
        # Warm-up: the steady walk up to the section that closes stride warmup_strides.
        if not self._advance_strides(warmup_strides):
            raise RuntimeError(f"the walk did not reach {warmup_strides} strides "
                               f"(fell or stopped at {self.root.get_time():.3f} s)")
        if section == "event":
            self._place_event_restart()
        else:
            self.section_time = self.root.get_time()
            self.restart_time = self.section_time
            self.snapshot = self.root.Clone()
            self.z_star = self.section_state()
            self.gradient = None

    @property
    def dimension(self) -> int:
        return len(self.section.coordinates)

    def _report(self):
        return self.handles.gait_state.GetOutputPort("gait_report").Eval(self.gait_context)

    def _advance_to_update(self, k: int) -> None:
        # Just after gait update k (a quarter plant step later: no event there).
        self.simulator.AdvanceTo(self.offset + k * self.period + 0.25 * self.plant.time_step())

    def _advance_strides(self, strides: int) -> bool:
        """Advances to the section closing `strides` more strides; False at a fall/timeout."""
        exchanges = self.steps_per_stride * strides
        start_count = self._report().exchange_count
        start_time = self.root.get_time()
        limit = start_time + self.max_stride_s * max(1, strides)
        k = math.floor((start_time - self.offset) / self.period + 1e-9) + 1
        # The gait-state updates at which a decision the controller uses changed (_decision).
        decision = self._decision(self._report())
        self.stride_decisions = []

        def note(report):
            nonlocal decision
            now = self._decision(report)
            if now != decision:
                self.stride_decisions.append(
                    (int(round((report.time - self.offset) / self.period)),) + now)
                decision = now

        while True:
            if self.offset + k * self.period > limit:
                return False
            self._advance_to_update(k)
            report = self._report()
            note(report)
            if report.state == "fallen":
                return False
            if report.exchange_count - start_count >= exchanges:
                if report.support_side != self.support_side:
                    return False
                break
            k += 1
        for j in range(1, self.delay_updates + 1):
            self._advance_to_update(k + j)
            report = self._report()
            note(report)
            if report.state == "fallen" or report.exchange_count - start_count != exchanges:
                return False  # an exchange inside the delay: not the section of a stride
        return True

    def _foot_pitch(self, q) -> float:
        return float(q[2] + sum(q[i] for i in self._leg))

    def _foot_pose_velocity(self):
        X = self.plant.EvalBodyPoseInWorld(self.plant_context, self.foot)
        V = self.plant.EvalBodySpatialVelocityInWorld(self.plant_context, self.foot)
        return np.array(X.translation()), np.array(V.translational()), float(V.rotational()[1])

    def section_state(self) -> np.ndarray:
        """z of the current context (see the module doc)."""
        from diagrams.walking import ground_height

        q = self.plant.GetPositions(self.plant_context, self.instance)
        v = self.plant.GetVelocities(self.plant_context, self.instance)
        p, v_foot, w_foot = self._foot_pose_velocity()
        z_foot = p[2] - (ground_height(p[0], self.slope) if self.slope != 0.0 else 0.0)
        return np.concatenate([[z_foot, self._foot_pitch(q)], q[3:],
                               [v_foot[0], v_foot[2], w_foot], v[3:]])

    def set_section_state(self, z: np.ndarray) -> None:
        """Writes z into the plant, the support foot kept at its forward position (module doc)."""
        from diagrams.walking import ground_height

        z = np.asarray(z, dtype=float)
        n = (len(z) - 5) // 2  # joints
        q = self.plant.GetPositions(self.plant_context, self.instance).copy()
        v = self.plant.GetVelocities(self.plant_context, self.instance).copy()
        p_before, _, _ = self._foot_pose_velocity()
        q[3:] = z[2:2 + n]
        q[2] = z[1] - sum(q[i] for i in self._leg)
        self.plant.SetPositions(self.plant_context, self.instance, q)
        p, _, _ = self._foot_pose_velocity()
        z_target = z[0] + (ground_height(p_before[0], self.slope) if self.slope != 0.0 else 0.0)
        q[0] += p_before[0] - p[0]
        q[1] += z_target - p[2]
        self.plant.SetPositions(self.plant_context, self.instance, q)
        v[3:] = z[5 + n:]
        v[2] = z[4 + n] - sum(v[i] for i in self._leg)  # velocities share the positions' order
        self.plant.SetVelocities(self.plant_context, self.instance, v)
        _, v_foot, _ = self._foot_pose_velocity()
        v[0] += z[2 + n] - v_foot[0]
        v[1] += z[3 + n] - v_foot[2]
        self.plant.SetVelocities(self.plant_context, self.instance, v)

    def run_from_section(self, delta: np.ndarray) -> np.ndarray:
        """P(z* + delta): one stride from the perturbed section state (NaN if it fails).

        The event section returns [z_s, z_e] (2 x 39 values): the crossing of
        the run's own stride and the next one (:meth:`_run_event`).
        """
        from pydrake.systems.analysis import InitializeParams

        if self.kind == "event":
            return self._run_event(delta)
        self.root.SetTimeStateAndParametersFrom(self.snapshot)
        delta = np.asarray(delta, dtype=float)
        if np.any(delta != 0.0):
            self.set_section_state(self.z_star + delta)
        self.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        if not self._advance_strides(1):
            self.last_run = {}
            return np.full(self.dimension, np.nan)
        self.last_run = {"t_end": self.root.get_time(), "t1_close": self._report().t1,
                         "decisions": tuple(self.stride_decisions)}
        return self.section_state()

    # ------------------------------------------------------- the event section
    def event_value(self) -> float:
        """g of the current context: base x - support foot x - event_value_m [m]."""
        q0 = self.plant.GetPositions(self.plant_context, self.instance)[0]
        p, _, _ = self._foot_pose_velocity()
        return float(q0 - p[0] - self.event_value_m)

    def _advance_sample(self) -> None:
        # To the next plant sample: a quarter plant step before the next plant update (the
        # gait-state updates are half a step after the plant's; nothing happens here).
        j = int(round(self.root.get_time() / self.dt - 0.75)) + 1
        self.simulator.AdvanceTo((j + 0.75) * self.dt)

    # Within this distance before the section [m] z is computed at every sample (it is needed
    # at the two samples around the crossing only; g alone elsewhere).
    _Z_WINDOW_M = 0.02

    def _decision(self, report) -> tuple:
        """What the controller switches on in the gait-state system's report (not its values).

        The exchanges, the support side and the toe pivot (the law's roles and
        schedule), and each foot's heel and toe contact flags (the swing-ankle
        level and the trailing foot's push-off switch on the swing foot's):
        a perturbed stride that flips one of them one 3 ms update earlier or
        later jumps (docs/stability.md measured both kinds).
        """
        evidence = report.evidence or {}
        contacts = tuple((bool(evidence[side].heel_contact), bool(evidence[side].toe_contact))
                         if side in evidence else None for side in ("left", "right"))
        return (report.exchange_count, report.support_side, bool(report.toe_pivot)) + contacts

    def _event_run(self, *, until_start: bool):
        """From the current context: the next upward crossing(s) of g; None if it fails.

        Returns (z_s, t_s) when until_start, else (z_s, t_s, z_e, t_e): z_s the
        first crossing, with no exchange before it, z_e the first crossing after
        the stride's two exchanges, with the support leg back on its side.
        ``last_run["decisions"]`` lists the gait-state updates (their index on the
        gait grid) at which a decision the controller uses changed (an exchange,
        the support side, the toe pivot), up to the closing crossing.
        """
        report = self._report()
        start_count = report.exchange_count
        decision = self._decision(report)
        decisions = []
        g_before, t_before = self.event_value(), self.root.get_time()
        if g_before >= 0.0:
            return None  # already past the section: the perturbation moved it past the start
        z_before = self.section_state()
        limit = t_before + self.max_stride_s + self.restart_lead_samples * self.dt
        start = None
        while self.root.get_time() < limit:
            self._advance_sample()
            report = self._report()
            if report.state == "fallen":
                return None
            now = self._decision(report)
            if now != decision:
                decisions.append((int(round((report.time - self.offset) / self.period)),) + now)
                decision = now
            g, t = self.event_value(), self.root.get_time()
            z = self.section_state() if g > -self._Z_WINDOW_M else None
            if g_before < 0.0 <= g:
                if z_before is None:
                    raise RuntimeError("the section was crossed faster than the z window allows")
                exchanges = report.exchange_count - start_count
                s, z_cross = interpolated_crossing(g_before, g, z_before, z)
                t_cross = t_before + s * (t - t_before)
                if start is None and exchanges == 0:
                    start = (z_cross, t_cross)
                    if until_start:
                        return start
                elif start is None:
                    return None  # an exchange before the section: not this stride's crossing
                elif exchanges >= self.steps_per_stride:
                    if exchanges != self.steps_per_stride or report.support_side != self.support_side:
                        return None
                    self.last_run = {"t_start": start[1], "t_end": t_cross, "t1_close": report.t1,
                                     "decisions": decisions}
                    return start + (z_cross, t_cross)
            g_before, z_before, t_before = g, z, t
        return None

    def _place_event_restart(self) -> None:
        """After the warm-up's closing exchange: the walk's crossing, the restart sample before it."""
        exchange = self.root.Clone()
        exchange_time = self.root.get_time()
        found = self._event_run(until_start=True)
        if found is None:
            raise RuntimeError(f"the walk did not cross the event section after the exchange at "
                               f"{exchange_time:.3f} s")
        crossing_time = found[1]
        # The sample just before the crossing, then restart_lead_samples earlier (not before the
        # exchange: the section's search starts there).
        j_before = math.floor(crossing_time / self.dt - 0.75)
        j_exchange = int(round(exchange_time / self.dt - 0.75))
        j_restart = max(j_exchange, j_before - self.restart_lead_samples + 1)
        from pydrake.systems.analysis import InitializeParams

        self.root.SetTimeStateAndParametersFrom(exchange)
        self.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        self.simulator.AdvanceTo((j_restart + 0.75) * self.dt)
        self.restart_time = self.root.get_time()
        self.snapshot = self.root.Clone()
        self.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        z_star, self.section_time = self._event_run(until_start=True)
        self.z_star = z_star
        self.gradient = self.event_gradient()

    def event_gradient(self, step: float = 1e-6) -> np.ndarray:
        """dg/dz at z* (kinematics only, central differences): the section's normal in z."""
        gradient = np.zeros(self.dimension)
        for i in range(self.dimension):
            values = []
            for sign in (+1.0, -1.0):
                self.root.SetTimeStateAndParametersFrom(self.snapshot)
                z = self.z_star.copy()
                z[i] += sign * step
                self.set_section_state(z)
                values.append(self.event_value())
            gradient[i] = (values[0] - values[1]) / (2 * step)
        self.root.SetTimeStateAndParametersFrom(self.snapshot)
        return gradient

    def _run_event(self, delta: np.ndarray) -> np.ndarray:
        """[z_s, z_e] from the restart sample with the perturbation delta (NaN if it fails)."""
        from pydrake.systems.analysis import InitializeParams

        self.root.SetTimeStateAndParametersFrom(self.snapshot)
        delta = np.asarray(delta, dtype=float)
        if np.any(delta != 0.0):
            # The perturbation in z's coordinates, applied to the plant state at the restart
            # sample (the support foot kept in place).
            self.set_section_state(self.section_state() + delta)
        self.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        self.last_run = {}
        found = self._event_run(until_start=False)
        if found is None:
            return np.full(2 * self.dimension, np.nan)
        return np.concatenate([found[0], found[2]])


@dataclass(frozen=True)
class ColumnTask:
    """One worker's share of a section's decision-clean columns (small and picklable)."""

    scenario_yaml: str
    warmup_strides: int
    max_stride_s: float
    # The section: "delay" (section_delay_s after the exchange) or "event" (event_value_m,
    # the runs restarting restart_lead_s before the crossing).
    section: str
    section_delay_s: float
    event_value_m: float
    restart_lead_s: float
    # Section coordinates (indices into z) whose columns this worker computes.
    columns: tuple
    # First step of each column, the smallest step, the division factor (decision_clean_column).
    size: float
    min_size: float
    shrink: float
    # Also the runs at half the step found.
    halving: bool


def run_column_task(task: ColumnTask) -> dict:
    """Worker: build the diagram, walk to the section, decision-clean columns."""
    from diagrams.cli import quiet_drake_notices
    from diagrams.scenario import load_scenario_from_string

    quiet_drake_notices()
    wall0 = time.perf_counter()
    stride_map = WalkerStrideMap(load_scenario_from_string(task.scenario_yaml),
                                 warmup_strides=task.warmup_strides, section=task.section,
                                 section_delay_s=task.section_delay_s,
                                 event_value_m=task.event_value_m,
                                 restart_lead_s=task.restart_lead_s,
                                 max_stride_s=task.max_stride_s)
    warmup_s = time.perf_counter() - wall0
    runs = 0

    def run(delta):
        nonlocal runs
        runs += 1
        result = stride_map.run_from_section(delta)
        return result, tuple(stride_map.last_run.get("decisions", ("failed",)))

    p_star, reference = run(np.zeros(stride_map.dimension))
    reference_times = dict(stride_map.last_run)
    records = [decision_clean_column(run, i, stride_map.dimension, size=task.size,
                                     min_size=task.min_size, reference=reference,
                                     shrink=task.shrink, halving=task.halving)
               for i in task.columns]
    n = stride_map.dimension
    p_star = np.asarray(p_star)
    event = task.section == "event"
    return {"z_star": stride_map.z_star.tolist(),
            # P(z*): the unperturbed stride's end (event: its closing crossing; its own
            # crossing is z*).
            "p_star": (p_star[n:] if event else p_star).tolist(),
            "z_start_unperturbed": p_star[:n].tolist() if event else None,
            "section_time_s": stride_map.section_time, "restart_time_s": stride_map.restart_time,
            "section_delay_s": stride_map.section_delay_s,
            "stride_end_s": reference_times.get("t_end"),
            "reference_decisions": [list(d) for d in reference],
            "gradient": stride_map.gradient.tolist() if event else None,
            "coordinates": list(stride_map.section.coordinates),
            "section": stride_map.section.describe(),
            "section_fields": dataclasses.asdict(stride_map.section),
            "records": records, "runs": runs,
            "warmup_wall_s": warmup_s, "wall_s": time.perf_counter() - wall0}


def walker_clean_columns(scenario, *, section: str, warmup_strides: int, max_stride_s: float,
                         size: float, min_size: float, shrink: float, halving: bool,
                         workers: int, section_delay_s: float = 0.15,
                         event_value_m: float = 0.0, restart_lead_s: float = 0.03,
                         mapper=None, finished: list | None = None, dimension: int = 39,
                         poll=None) -> dict:
    """A section's decision-clean columns over `workers` tasks; returns the merged output.

    mapper(function, payloads) -> outputs in order (default: map_engine);
    finished, if given, receives each task's output as the mapper returns it
    (what an interrupted caller can still write); poll: map_engine's stop check.
    """
    from diagrams.scenario import dump_scenario

    text = dump_scenario(_scenario_for_stability(scenario))
    chunks = [tuple(range(i, dimension, workers)) for i in range(workers)]
    tasks = [ColumnTask(text, warmup_strides, max_stride_s, section, section_delay_s,
                        event_value_m, restart_lead_s, c, size, min_size, shrink, halving)
             for c in chunks if c]
    if mapper is None:
        outputs = map_engine(run_column_task, tasks, workers=workers, finished=finished, poll=poll)
    else:
        outputs = mapper(run_column_task, tasks)
    return merge_column_outputs(outputs)


def merge_column_outputs(outputs) -> dict:
    """The workers' outputs as one (their fixed points compared: the walk is reproducible)."""
    outputs = [o for o in outputs if o is not None]
    first = outputs[0]
    for other in outputs[1:]:
        if other["z_star"] != first["z_star"] or other["p_star"] != first["p_star"]:
            raise RuntimeError("workers reached different section states: the walk is not "
                               "reproducible")
    merged = {k: v for k, v in first.items() if k not in ("records", "runs", "wall_s",
                                                          "warmup_wall_s")}
    merged["records"] = sorted((r for o in outputs for r in o["records"]),
                               key=lambda r: r["index"])
    merged["runs"] = sum(o["runs"] for o in outputs)
    merged["task_wall_s"] = [o["wall_s"] for o in outputs]
    merged["warmup_wall_s"] = [o["warmup_wall_s"] for o in outputs]
    return merged


def event_section_estimate(merged: dict, *, half: bool = False) -> dict:
    """Multipliers of the event section's map from merged column outputs (h_i, or h_i / 2)."""
    n = len(merged["coordinates"])
    J = jacobian_from_columns(merged["records"], n, half=half)
    section = section_map_jacobian(J[:n], J[n:], merged["gradient"])
    return {"jacobian_start": J[:n], "jacobian_end": J[n:], "jacobian": section["A"],
            "residual": section["residual"], "off_section": section["off_section"],
            "start_singular_values": section["start_singular_values"],
            "multipliers": multipliers_of(section["A"]),
            "clean": all((r["half"] if half else r)["clean"] for r in merged["records"])}


def delay_section_estimate(merged: dict, *, half: bool = False) -> dict:
    """Multipliers of the delay section's map from merged column outputs (h_i, or h_i / 2)."""
    J = jacobian_from_columns(merged["records"], len(merged["coordinates"]), half=half)
    return {"jacobian": J, "multipliers": multipliers_of(J),
            "clean": all((r["half"] if half else r)["clean"] for r in merged["records"])}


def walker_scales(coordinates) -> np.ndarray:
    """Perturbation scale per coordinate: 1 for positions [m, rad] and velocities [m/s, rad/s]."""
    return np.ones(len(coordinates))
