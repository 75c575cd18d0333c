"""Gait-state system: the paper's Table 2 walking states, read from Drake's contact.

The paper (section 3, Table 2) describes a walk as a sequence of hybrid
contact states. This module keeps Table 2 as data (``TABLE_2``), classifies
the contact that Drake's contact solver actually produced into one of its
rows (or into an explicit off-table label), and tracks which leg is the
support leg and when the legs last exchanged roles (the paper's ``t1``).
Nothing here switches equations of motion: Drake's contact solver does the
hybrid dynamics; this system only *names* what happened.

Evidence (per foot)
-------------------
For each foot the system sums the point-pair contacts between the foot's
contact spheres (``HumanoidModel.heel_geometries`` / ``toe_geometries``) and
any body that is not part of the humanoid (the ground):

- ``normal_force`` [N]: sum over the foot's contacts of the force component
  along the contact normal, ``f_n = -f_Bc_W . nhat_BA_W`` (positive when the
  ground pushes the foot);
- ``tangential_force`` [N]: magnitude of the sum of the remaining (tangential)
  components of the force on the foot;
- ``slip_speed`` [m/s]: normal-force-weighted mean of
  ``PointPairContactInfo.slip_speed()`` over the foot's contacts;
- ``heel_contact`` / ``toe_contact``: the heel (toe) spheres together carry at
  least ``min_normal_force``.

A foot is *in contact* if its heel or its toe is; *flat* if both are (the
sole lies on the ground); a *point* contact if only one is (heel or toe edge);
*sticking* if in contact and ``slip_speed < slip_speed_epsilon``, otherwise
*sliding*. A foot is *holding* if it is in contact and sticking.

What each contact implies (derived, independently of the table lookup)
----------------------------------------------------------------------
``implied_variables_and_constraints`` turns the evidence into the paper's
columns, one contact at a time:

- support foot flat -> q1 absent: ``"q2..q18"``; support foot on its toe only
  -> toe pivot, q1 present: ``"q1..q18"`` (``GaitReport.toe_pivot``);
- landing foot in contact (heel or toe) -> C1 and its normal force ``f_nz``;
- landing foot flat -> also C2 and the constraint torque ``tau_n``;
- landing foot sticking -> also C3 and the tangential force ``f_ny``.

The label itself comes from a separate map (support flat/toe x landing
none/point/flat x sticking x trailing); a test checks that the derived
(variables, constraints) equal ``TABLE_2``'s row for the label, column by
column.

States
------
Table 2 (support flat: I, III, III', V, V', VII; support on its toe: II, IV,
IV', VI, VI'; primes: the landing foot sticks):

====== ============== ===================================================
state  support foot   landing (swing) foot
====== ============== ===================================================
I      flat           in the air
II     toe pivot      in the air
III    flat           heel or toe edge, sliding                (C1)
III'   flat           heel or toe edge, sticking               (C1, C3)
IV     toe pivot      heel or toe edge, sliding                (C1)
IV'    toe pivot      heel or toe edge, sticking               (C1, C3)
V      flat           flat, sliding                            (C1, C2)
V'     flat           flat, sticking                           (C1, C2, C3)
VI     toe pivot      flat, sliding                            (C1, C2)
VI'    toe pivot      flat, sticking                           (C1, C2, C3)
VII    flat           the *trailing* edge contact, sticking    (C1, C3)
====== ============== ===================================================

Off-table labels (never forced into a row; ``on_table`` is False, the report's
``variables`` is empty, ``landing_constraints`` is still derived from the
landing foot), checked in this order of priority:

- ``"fallen"``: a humanoid body other than a foot touches the ground with at
  least ``min_normal_force`` (``fallen_on_body_contact``), or the head frame
  origin (the neck, paper link 18) is below ``fallen_head_height``;
- ``"airborne"``: neither foot is in contact;
- ``"support_heel_only"``: the support foot touches with its heel only (the
  table has no heel-pivot support);
- ``"support_sliding"``: the support foot slides (slip >= epsilon) while the
  landing foot is not holding (the table roots the robot at a support foot
  that does not slide; if the landing foot holds, the row of the landing foot
  is reported);
- ``"unknown"``: before the first update (Drake's contact results are
  sampled: they are empty until the plant has taken a step, so the first
  update is at ``t = period + time_step / 2``, not at 0).

Leg exchange (t1) and the state VII
-----------------------------------
The support leg is a memory (discrete state, ``MEMORY_NAMES``), starting at
``initial_support_side``. At each update, *before* labelling, with s the
current support foot and w the other one:

1. weight transfer: if s touches with its toe only and w is flat and
   sticking and carries at least ``exchange_load_share`` of the two feet's
   normal force, and w was also flat and sticking at the previous
   ``exchange_hold_updates`` updates (default 0: no such condition), the
   roles swap;
2. lost support: if s is off the ground and w touches (any contact), the
   roles swap (the only foot on the ground supports).

A swap sets ``t1`` to the update time and increments ``exchange_count``; the
new swing foot is marked *trailing* if it still touches the ground. While the
swing foot is trailing (it has not left the ground since it was the support
foot), its sticking point contact with a flat support foot is labelled VII
instead of III' (same variables and constraints, Table 2's rows III' and VII
are identical in their columns; they differ in history). Trailing ends as soon
as the swing foot leaves the ground; a later point contact of that foot is
III / III' (or IV / IV'). If the trailing contact slides, rolls flat, or the
new support foot lifts its heel, the row of that contact is reported (III,
V', IV', ...), so the table's columns always match the contact.

How this relates to the paper's "the transition from (V) or (VII) into
(VII)": the physical contacts of VI' (support toe + landing flat sticking) and
VII (new support flat + trailing toe sticking) are the same; what differs is
which foot carries the body. This project's rule makes the exchange happen at
the weight transfer of rule 1, so that the emerged cycle reads
I -> II -> IV -> VI -> VI' -> VII -> I: VI' while the toe still carries most
of the weight, VII from the update at which the flat front foot carries
``exchange_load_share`` of it. From V or V' (both feet flat) the exchange
happens at the update at which the support heel rises, if the front foot
then sticks and carries the share: V/V' -> VII directly, this project's
reading of the paper's "(V) into (VII)". "(VII) into (VII)" is read as: once
in VII the roles do not swap back (rule 1 needs the support foot on its toe,
and the support foot of VII is flat). If the old support foot has already
left the ground when the front foot holds (rule 2), the state after the
exchange is I directly, without VII.

``exchange_hold_updates``: with the default 0, an update that first sees the
front foot flat and sticking with the share already reached exchanges at
once, and the VI' it saw is reported as VII. That is what Drake's contact
does at most touchdowns: the landing foot stops sliding at the peak of the
impact, already carrying most of the two feet's normal force. The paper's
cycle passes through VI' *before* the exchange ("the transition ... into
(VII)" is a transition out of a state in which the landing foot holds); with
N >= 1 the front foot must have held (V' or VI') at the N updates before the
one that exchanges, so VI' lasts at least N updates and the exchange, t1,
comes N periods later. The memory counts the consecutive updates at which
the swing foot held (``GaitMemory.swing_hold_updates``; reset at an exchange
and whenever it does not hold).

Time t1 starts at 0.0 (the simulation start), exchange_count at 0.

Update timing
-------------
The classification is a periodic discrete update every ``period``
(default 3 ms, the paper's sampling time) at ``t = k * period + time_step / 2``
(k >= 1, time_step = the plant's): half a plant step away from the plant's
own periodic step, so that it never races it, and after the plant's first
step. The outputs hold the last classification (zero-order hold); they do not
depend on the inputs directly (no algebraic loop through a controller).

The whole state is numbers (three discrete groups: the gait vector, the
memory, the rest of the last report; ``MEMORY_NAMES``, ``REPORT_NAMES``) and
the update a *discrete* one: Drake lets only an unrestricted update change
abstract state, and an unrestricted update makes the Simulator copy the whole
diagram's state, invalidate every cache in it and ask every system for its
witness functions at each sample. The ``gait_report`` output rebuilds the
same ``GaitReport`` from the numbers (bit for bit, tests/test_gait_state.py).
A system that reads the gait state in a discrete update at the same instant
sees the state from before this update (Drake computes an instant's discrete
updates from one state): the pose estimator's exchange check runs an eighth
of a plant step later (diagrams/walking.py).

Thresholds (``GaitStateParams``, defaults): ``slip_speed_epsilon`` 0.01 m/s
(SAP's regularised friction leaves sticking contacts with slip speeds of the
order of its stiction tolerance, 1e-4 m/s, far below); ``min_normal_force``
5 N (under 1 % of the 626 N body weight, far above the contact solver's
noise); ``exchange_load_share`` 0.5; ``fallen_head_height`` 1.0 m, the walk's
fall height (diagrams.scenario.FallConfig; the neck of the standing robot
is at about 1.46 m).

Only point contact (point-pair results) is read; hydroelastic contact
between the humanoid and the ground is refused with an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import ValueProducer

from systems.leaf_system import ProjectLeafSystem

SIDES = ("left", "right")


class Table2Row(NamedTuple):
    """One row of the paper's Table 2."""

    state: str
    variables: tuple[str, ...]
    constraints: frozenset[str]


# The paper's Table 2, as data: state, variables, constraints on the landing foot.
TABLE_2: tuple[Table2Row, ...] = (
    Table2Row("I", ("q2..q18",), frozenset()),
    Table2Row("II", ("q1..q18",), frozenset()),
    Table2Row("III", ("q2..q18", "f_nz"), frozenset({"C1"})),
    Table2Row("III'", ("q2..q18", "f_nz", "f_ny"), frozenset({"C1", "C3"})),
    Table2Row("IV", ("q1..q18", "f_nz"), frozenset({"C1"})),
    Table2Row("IV'", ("q1..q18", "f_nz", "f_ny"), frozenset({"C1", "C3"})),
    Table2Row("V", ("q2..q18", "f_nz", "tau_n"), frozenset({"C1", "C2"})),
    Table2Row("V'", ("q2..q18", "f_nz", "tau_n", "f_ny"), frozenset({"C1", "C2", "C3"})),
    Table2Row("VI", ("q1..q18", "f_nz", "tau_n"), frozenset({"C1", "C2"})),
    Table2Row("VI'", ("q1..q18", "f_nz", "tau_n", "f_ny"), frozenset({"C1", "C2", "C3"})),
    Table2Row("VII", ("q2..q18", "f_nz", "f_ny"), frozenset({"C1", "C3"})),
)

TABLE_2_BY_STATE: Mapping[str, Table2Row] = {row.state: row for row in TABLE_2}

ON_TABLE: tuple[str, ...] = tuple(row.state for row in TABLE_2)

OFF_TABLE: tuple[str, ...] = (
    "airborne",
    "support_sliding",
    "support_heel_only",
    "fallen",
    "unknown",
)

# Codes of the "gait_vector" output: 1..11 = Table 2 rows in order, 0 = no
# classification yet, negative = off-table.
STATE_CODES: Mapping[str, int] = {
    **{state: index + 1 for index, state in enumerate(ON_TABLE)},
    "unknown": 0,
    "airborne": -1,
    "support_sliding": -2,
    "support_heel_only": -3,
    "fallen": -4,
}

STATE_BY_CODE: Mapping[int, str] = {code: state for state, code in STATE_CODES.items()}

# Label from the classified contact, written from the paper's text (support
# flat or on its toe; landing foot none / edge / flat; sticking adds the
# prime), independently of TABLE_2's columns:
# (support toe pivot, landing contact kind, landing sticking) -> label.
_LABEL_BY_CONTACT: Mapping[tuple[bool, str, bool], str] = {
    (False, "none", False): "I",
    (True, "none", False): "II",
    (False, "point", False): "III",
    (False, "point", True): "III'",
    (True, "point", False): "IV",
    (True, "point", True): "IV'",
    (False, "flat", False): "V",
    (False, "flat", True): "V'",
    (True, "flat", False): "VI",
    (True, "flat", True): "VI'",
}

GAIT_VECTOR_NAMES = ("state_code", "support_is_left", "t1", "exchange_count", "toe_pivot")


def other_side(side: str) -> str:
    """The other leg: "left" <-> "right"."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return "right" if side == "left" else "left"


# other_side as a lookup, for sides already known to be valid.
_OTHER_SIDE: Mapping[str, str] = {"left": "right", "right": "left"}


def _frozen(cls, **fields):
    """cls(**fields) for a frozen dataclass cls without __post_init__, given all its fields.

    The same instance (fields, equality, hash, repr, immutability) as cls's generated __init__
    makes, at a fraction of its cost (it sets each field through object.__setattr__); for the
    objects made at each update (FootEvidence, GaitReport, GaitMemory).
    """
    instance = object.__new__(cls)
    instance.__dict__.update(fields)
    return instance


# The neck height below which the humanoid has fallen [m]: the one fall
# height, shared by the gait-state system's "fallen" label and the walk's
# fall monitor (diagrams.scenario.FallConfig.min_head_height_m).
DEFAULT_FALLEN_HEAD_HEIGHT_M = 1.0


@dataclass(frozen=True)
class GaitStateParams:
    """Thresholds and timing of the gait-state classifier.

    slip_speed_epsilon: a contact with slip speed below this sticks [m/s].
    min_normal_force: heel or toe spheres together carrying at least this
        normal force are "in contact" [N]; also the threshold for a non-foot
        body touching the ground (fall).
    initial_support_side: the support leg before the first exchange.
    period: update period of the classifier [s], best a multiple of the plant's
        time step; updates at t = k * period + time_step / 2, k >= 1 (contact
        results are empty before the plant's first step).
    exchange_load_share: the landing foot's share of the two feet's normal
        force at or above which the legs exchange (rule 1, see module doc).
    exchange_hold_updates: number of updates just before the exchange at
        which the landing foot must already have been flat and sticking
        (rule 1; 0: none, the exchange may come at the first such update).
    fallen_head_height: the robot has fallen when the head frame origin (the
        neck) is below this height [m]; -inf disables the criterion. The
        walk passes its scenario's ``fall.min_head_height_m``, the height at
        which the fall monitor stops the run (one fall definition).
    fallen_on_body_contact: the robot has fallen when any humanoid body
        other than a foot touches the ground.
    """

    slip_speed_epsilon: float = 0.01
    min_normal_force: float = 5.0
    initial_support_side: str = "right"
    period: float = 3e-3
    exchange_load_share: float = 0.5
    exchange_hold_updates: int = 0
    fallen_head_height: float = DEFAULT_FALLEN_HEAD_HEIGHT_M
    fallen_on_body_contact: bool = True

    def __post_init__(self):
        if not (self.slip_speed_epsilon > 0.0 and math.isfinite(self.slip_speed_epsilon)):
            raise ValueError(
                f"GaitStateParams.slip_speed_epsilon must be positive and finite, got {self.slip_speed_epsilon!r}")
        if not (self.min_normal_force > 0.0 and math.isfinite(self.min_normal_force)):
            raise ValueError(
                f"GaitStateParams.min_normal_force must be positive and finite, got {self.min_normal_force!r}")
        if self.initial_support_side not in SIDES:
            raise ValueError(
                f"GaitStateParams.initial_support_side must be one of {SIDES}, got {self.initial_support_side!r}")
        if not (self.period > 0.0 and math.isfinite(self.period)):
            raise ValueError(f"GaitStateParams.period must be positive and finite, got {self.period!r}")
        if not (0.0 < self.exchange_load_share <= 1.0):
            raise ValueError(
                f"GaitStateParams.exchange_load_share must be in (0, 1], got {self.exchange_load_share!r}")
        if (isinstance(self.exchange_hold_updates, bool)
                or not isinstance(self.exchange_hold_updates, int)
                or self.exchange_hold_updates < 0):
            raise ValueError(
                "GaitStateParams.exchange_hold_updates must be an integer >= 0, "
                f"got {self.exchange_hold_updates!r}")
        if math.isnan(self.fallen_head_height):
            raise ValueError("GaitStateParams.fallen_head_height must not be NaN")


@dataclass(frozen=True)
class FootEvidence:
    """What the contact solver says about one foot (see module doc).

    heel_contact, toe_contact: heel (toe) spheres carry >= min_normal_force.
    normal_force: total normal force on the foot [N].
    tangential_force: magnitude of the total tangential force on the foot [N].
    slip_speed: normal-force-weighted mean slip speed of its contacts [m/s].
    heel_normal_force, toe_normal_force: the normal force on the heel (toe)
        spheres [N]; they add up to normal_force.
    """

    heel_contact: bool = False
    toe_contact: bool = False
    normal_force: float = 0.0
    tangential_force: float = 0.0
    slip_speed: float = 0.0
    heel_normal_force: float = 0.0
    toe_normal_force: float = 0.0

    @property
    def in_contact(self) -> bool:
        return self.heel_contact or self.toe_contact

    @property
    def flat(self) -> bool:
        return self.heel_contact and self.toe_contact

    @property
    def contact_kind(self) -> str:
        """"none", "heel" (heel only), "toe" (toe only) or "flat"."""
        if self.flat:
            return "flat"
        if self.heel_contact:
            return "heel"
        if self.toe_contact:
            return "toe"
        return "none"

    def sticking(self, slip_speed_epsilon: float) -> bool:
        """In contact and slipping slower than epsilon."""
        return self.in_contact and self.slip_speed < slip_speed_epsilon


NO_CONTACT = FootEvidence()


@dataclass(frozen=True)
class GaitMemory:
    """What the classifier remembers between updates.

    support_side: the current support leg.
    t1: time of the last leg exchange [s] (0.0 before the first).
    exchange_count: number of exchanges so far.
    trailing: the swing foot has touched the ground continuously since it
        stopped being the support foot (its sticking edge contact is VII).
    swing_hold_updates: number of consecutive updates, up to this one, at
        which the swing foot was flat and sticking (0 after an exchange).
    """

    support_side: str = "right"
    t1: float = 0.0
    exchange_count: int = 0
    trailing: bool = False
    swing_hold_updates: int = 0


@dataclass(frozen=True)
class GaitReport:
    """One classification (output "gait_report").

    state: a label of ON_TABLE or OFF_TABLE.
    on_table: state is a Table 2 row.
    support_side, swing_side: "left" or "right" (after any exchange of this update).
    t1: time of the last leg exchange [s]; exchange_count: number of exchanges.
    toe_pivot: support heel off, support toe on (paper's q1 present).
    variables: Table 2 variables implied by the contact (empty off-table).
    landing_constraints: C1/C2/C3 of the landing (swing) foot, from its contact.
    evidence: side -> FootEvidence.
    time: time of the update that produced this report [s].
    exchanged: this update exchanged the legs.
    fallen_reason: why "fallen" (empty otherwise).
    """

    state: str
    on_table: bool
    support_side: str
    swing_side: str
    t1: float
    exchange_count: int
    toe_pivot: bool
    variables: tuple[str, ...]
    landing_constraints: frozenset[str]
    evidence: Mapping[str, FootEvidence]
    time: float = 0.0
    exchanged: bool = False
    fallen_reason: str = ""


def landing_constraints(landing: FootEvidence, slip_speed_epsilon: float) -> frozenset[str]:
    """C1 (height fixed) if in contact, C2 (angle fixed) if flat, C3 (no slide) if sticking."""
    constraints = set()
    if landing.in_contact:
        constraints.add("C1")
    if landing.flat:
        constraints.add("C2")
    if landing.sticking(slip_speed_epsilon):
        constraints.add("C3")
    return frozenset(constraints)


def implied_variables_and_constraints(
    support: FootEvidence, landing: FootEvidence, slip_speed_epsilon: float
) -> tuple[tuple[str, ...], frozenset[str]]:
    """Table 2's two columns implied by the contacts, derived contact by contact.

    The support foot on its toe only adds the toe pivot q1 ("q1..q18", else
    "q2..q18"); each landing-foot constraint adds its multiplier: C1 -> f_nz,
    C2 -> tau_n, C3 -> f_ny.
    """
    toe_pivot = support.contact_kind == "toe"
    # The result depends on these four flags only: computed once per key, then
    # shared (a tuple and a frozenset, immutable).
    key = (toe_pivot, landing.in_contact, landing.flat, landing.sticking(slip_speed_epsilon))
    result = _IMPLIED_BY_FLAGS.get(key)
    if result is not None:
        return result
    constraints = landing_constraints(landing, slip_speed_epsilon)
    variables = ["q1..q18" if toe_pivot else "q2..q18"]
    for constraint, multiplier in (("C1", "f_nz"), ("C2", "tau_n"), ("C3", "f_ny")):
        if constraint in constraints:
            variables.append(multiplier)
    result = _IMPLIED_BY_FLAGS[key] = (tuple(variables), constraints)
    return result


# (support toe pivot, landing in contact, flat, sticking) -> implied_variables_and_constraints.
_IMPLIED_BY_FLAGS: dict = {}


def classify(
    evidence: Mapping[str, FootEvidence],
    memory: GaitMemory,
    params: GaitStateParams,
    *,
    time: float,
    fallen_reason: str = "",
) -> tuple[GaitReport, GaitMemory]:
    """Contact evidence + memory -> (report, new memory). Pure; see the module doc.

    evidence: FootEvidence for "left" and "right" (a missing side = no contact).
    fallen_reason: non-empty if the caller detected a fall (body contact or head height).
    The new memory is ``memory`` itself if this update changed nothing in it.
    """
    for side in evidence:
        if side not in SIDES:
            raise ValueError(f"evidence side must be one of {SIDES}, got {side!r}")
    feet = {"left": evidence.get("left", NO_CONTACT), "right": evidence.get("right", NO_CONTACT)}
    eps = params.slip_speed_epsilon
    support_side = memory.support_side
    t1 = memory.t1
    exchange_count = memory.exchange_count
    trailing = memory.trailing
    swing_hold_updates = 0
    exchanged = False

    # FootEvidence's in_contact, flat, contact_kind and sticking(eps) are spelled out below on
    # heel_contact, toe_contact and slip_speed (the same expressions, without a call each).
    if not fallen_reason:
        support = feet[support_side]
        swing = feet[_OTHER_SIDE[support_side]]
        support_heel, support_toe = support.heel_contact, support.toe_contact
        swing_in_contact = swing.heel_contact or swing.toe_contact
        total_normal = support.normal_force + swing.normal_force
        swing_share = swing.normal_force / total_normal if total_normal > 0.0 else 0.0
        swing_holds = (swing.heel_contact and swing.toe_contact  # swing flat ...
                       and swing.slip_speed < eps)  # ... and sticking
        weight_transfer = (
            not support_heel and support_toe  # support on its toe only
            and swing_holds
            and swing_share >= params.exchange_load_share
            and memory.swing_hold_updates >= params.exchange_hold_updates
        )
        lost_support = not support_heel and not support_toe and swing_in_contact
        if weight_transfer or lost_support:
            support_side = _OTHER_SIDE[support_side]
            t1 = float(time)
            exchange_count += 1
            exchanged = True
            trailing = support_heel or support_toe  # the new swing foot still touches
        else:
            trailing = trailing and swing_in_contact
            if swing_holds:
                swing_hold_updates = memory.swing_hold_updates + 1

    # Without a fall, support_side has been looked up (a valid side); other_side names a bad one.
    swing_side = other_side(support_side) if fallen_reason else _OTHER_SIDE[support_side]
    support = feet[support_side]
    landing = feet[swing_side]
    support_heel, support_toe = support.heel_contact, support.toe_contact
    support_in_contact = support_heel or support_toe
    toe_pivot = bool(support_toe and not support_heel)  # support contact kind "toe"
    landing_in_contact = landing.heel_contact or landing.toe_contact
    landing_flat = landing.heel_contact and landing.toe_contact
    landing_sticking = landing_in_contact and landing.slip_speed < eps
    implied = _IMPLIED_BY_FLAGS.get((toe_pivot, landing_in_contact, landing_flat, landing_sticking))
    if implied is None:
        implied = implied_variables_and_constraints(support, landing, eps)
    variables, constraints = implied

    if fallen_reason:
        state = "fallen"
    elif not support_in_contact and not landing_in_contact:
        state = "airborne"
    elif support_heel and not support_toe:
        state = "support_heel_only"
    elif support_in_contact and not support.slip_speed < eps and not landing_sticking:
        state = "support_sliding"
    else:
        landing_kind = "flat" if landing_flat else "point" if landing_in_contact else "none"
        state = _LABEL_BY_CONTACT[(toe_pivot, landing_kind, landing_sticking)]
        if state == "III'" and trailing:
            state = "VII"
    on_table = state in TABLE_2_BY_STATE
    report = _frozen(
        GaitReport,
        state=state,
        on_table=on_table,
        support_side=support_side,
        swing_side=swing_side,
        t1=t1,
        exchange_count=exchange_count,
        toe_pivot=toe_pivot,
        variables=variables if on_table else (),
        landing_constraints=constraints,
        evidence=feet,
        time=float(time),
        exchanged=exchanged,
        fallen_reason=fallen_reason,
    )
    if (not exchanged and trailing is memory.trailing
            and swing_hold_updates == memory.swing_hold_updates and type(memory) is GaitMemory):
        new_memory = memory  # the same fields, the same objects
    else:
        new_memory = _frozen(
            GaitMemory, support_side=support_side, t1=t1, exchange_count=exchange_count,
            trailing=trailing, swing_hold_updates=swing_hold_updates)
    return report, new_memory


def gait_vector(report: GaitReport) -> np.ndarray:
    """[state_code, support_is_left, t1, exchange_count, toe_pivot] of a report."""
    return np.array([
        float(STATE_CODES[report.state]),
        1.0 if report.support_side == "left" else 0.0,
        report.t1,
        float(report.exchange_count),
        1.0 if report.toe_pivot else 0.0,
    ])


def initial_report(params: GaitStateParams) -> GaitReport:
    """The report before the first update ("unknown")."""
    return GaitReport(
        state="unknown",
        on_table=False,
        support_side=params.initial_support_side,
        swing_side=other_side(params.initial_support_side),
        t1=0.0,
        exchange_count=0,
        toe_pivot=False,
        variables=(),
        landing_constraints=frozenset(),
        evidence={side: NO_CONTACT for side in SIDES},
        time=0.0,
    )


# The system's state as numbers (GaitStateSystem): three discrete groups, each
# a float64 vector with named entries; bools are 0.0 / 1.0, counts and codes
# whole floats (exact), times and forces the float64s the update computed.
#
# "gait_vector" (GAIT_VECTOR_NAMES): the last report's state code, support
#   side, t1, exchange count and toe pivot (the gait_vector output port).
# "memory" (MEMORY_NAMES): the GaitMemory the next update starts from.
# "report" (REPORT_NAMES): the rest of the last report: its time, whether it
#   exchanged, what the fall rule measured (the humanoid's non-foot bodies
#   touching the ground as a bit mask, the head height; NaN before the first
#   update) and each foot's evidence. Its variables and landing constraints
#   are functions of the evidence (implied_variables_and_constraints, as
#   classify computes them), its fall reason of the measured fall evidence
#   (GaitStateSystem.fallen_reason): both are rebuilt, not stored.
MEMORY_NAMES = ("support_is_left", "t1", "exchange_count", "trailing", "swing_hold_updates")

FOOT_EVIDENCE_NAMES = ("heel_contact", "toe_contact", "normal_force", "tangential_force",
                       "slip_speed", "heel_normal_force", "toe_normal_force")

REPORT_NAMES = (("time", "exchanged", "body_contact_mask", "head_height")
                + tuple(f"{side}.{name}" for side in SIDES for name in FOOT_EVIDENCE_NAMES))

# Where each foot's evidence starts in the "report" group.
_EVIDENCE_START = {side: 4 + i * len(FOOT_EVIDENCE_NAMES) for i, side in enumerate(SIDES)}


def memory_vector(memory: GaitMemory) -> np.ndarray:
    """The "memory" group (MEMORY_NAMES) of a GaitMemory."""
    return np.array([
        1.0 if memory.support_side == "left" else 0.0,
        memory.t1,
        float(memory.exchange_count),
        1.0 if memory.trailing else 0.0,
        float(memory.swing_hold_updates),
    ])


def memory_from_vector(values) -> GaitMemory:
    """The GaitMemory of a "memory" group (MEMORY_NAMES), the inverse of memory_vector."""
    support_is_left, t1, exchange_count, trailing, swing_hold_updates = values.tolist()
    return _frozen(
        GaitMemory, support_side="left" if support_is_left > 0.5 else "right", t1=t1,
        exchange_count=int(exchange_count), trailing=trailing > 0.5,
        swing_hold_updates=int(swing_hold_updates))


def _evidence_values(evidence: FootEvidence) -> list:
    return [1.0 if evidence.heel_contact else 0.0, 1.0 if evidence.toe_contact else 0.0,
            evidence.normal_force, evidence.tangential_force, evidence.slip_speed,
            evidence.heel_normal_force, evidence.toe_normal_force]


def _evidence_from_values(values: list) -> FootEvidence:
    heel, toe, normal, tangential, slip, heel_normal, toe_normal = values
    return _frozen(
        FootEvidence, heel_contact=heel > 0.5, toe_contact=toe > 0.5, normal_force=normal,
        tangential_force=tangential, slip_speed=slip, heel_normal_force=heel_normal,
        toe_normal_force=toe_normal)


def report_vector(report: GaitReport, body_contact_mask: int, head_height: float) -> np.ndarray:
    """The "report" group (REPORT_NAMES) of a report and the fall evidence it was made from."""
    values = [report.time, 1.0 if report.exchanged else 0.0, float(body_contact_mask), head_height]
    for side in SIDES:
        values += _evidence_values(report.evidence.get(side, NO_CONTACT))
    return np.array(values)


def report_from_vectors(gait: np.ndarray, report: np.ndarray, fallen_reason: str,
                        slip_speed_epsilon: float) -> GaitReport:
    """The GaitReport of a "gait_vector" and a "report" group (the inverse of the two vectors).

    fallen_reason: the fall reason of the group's fall evidence (GaitStateSystem.fallen_reason);
    the variables and landing constraints are implied by the evidence as classify implies them.
    """
    state_code, support_is_left, t1, exchange_count, toe_pivot = gait.tolist()
    values = report.tolist()
    feet = {side: _evidence_from_values(values[start:start + len(FOOT_EVIDENCE_NAMES)])
            for side, start in _EVIDENCE_START.items()}
    support_side = "left" if support_is_left > 0.5 else "right"
    swing_side = _OTHER_SIDE[support_side]
    state = STATE_BY_CODE[int(state_code)]
    on_table = state in TABLE_2_BY_STATE
    variables, constraints = implied_variables_and_constraints(
        feet[support_side], feet[swing_side], slip_speed_epsilon)
    return _frozen(
        GaitReport,
        state=state,
        on_table=on_table,
        support_side=support_side,
        swing_side=swing_side,
        t1=t1,
        exchange_count=int(exchange_count),
        toe_pivot=toe_pivot > 0.5,
        variables=variables if on_table else (),
        landing_constraints=constraints,
        evidence=feet,
        time=values[0],
        exchanged=values[1] > 0.5,
        fallen_reason=fallen_reason,
    )


class _GeometryRole(NamedTuple):
    """What a geometry's contacts count for (GaitStateSystem.evidence_from_contact)."""

    humanoid: bool  # the geometry is on a humanoid body
    side: str | None  # "left" / "right" if on that foot, None otherwise
    part: str | None  # "heel" / "toe" for a listed foot sphere, None otherwise (placed by position)


class _FootAccumulator:
    """Running sums over one foot's contacts (plain floats: cheap to add to)."""

    __slots__ = ("heel_normal", "toe_normal", "tangential_x", "tangential_y", "tangential_z",
                 "weighted_slip")

    def __init__(self):
        self.heel_normal = 0.0
        self.toe_normal = 0.0
        self.tangential_x = 0.0
        self.tangential_y = 0.0
        self.tangential_z = 0.0
        self.weighted_slip = 0.0

    def evidence(self, min_normal_force: float) -> FootEvidence:
        normal = self.heel_normal + self.toe_normal
        tangential = np.array([self.tangential_x, self.tangential_y, self.tangential_z])
        return _frozen(
            FootEvidence,
            heel_contact=self.heel_normal >= min_normal_force,
            toe_contact=self.toe_normal >= min_normal_force,
            normal_force=normal,
            # |tangential|, computed as np.linalg.norm does for a 1-D float array.
            tangential_force=math.sqrt(tangential.dot(tangential)),
            slip_speed=self.weighted_slip / normal if normal > 0.0 else 0.0,
            heel_normal_force=self.heel_normal,
            toe_normal_force=self.toe_normal,
        )


class GaitStateSystem(ProjectLeafSystem):
    """Classifies the humanoid's contact into the paper's Table 2 states.

    Input ports:
      contact_results: abstract ContactResults (plant.get_contact_results_output_port()).
      state: the plant's state vector [q; v] (plant.get_state_output_port()),
        size plant.num_multibody_states(); used for the head height (fall) and
        to place contacts of foot geometries that are neither heel nor toe.
    Output ports (functions of the internal state only, no direct feedthrough):
      gait_report: abstract GaitReport (label, support and swing side, t1 [s],
        exchange count, toe pivot, variables, landing constraints, per-foot
        evidence in N and m/s).
      gait_vector: [state_code (STATE_CODES), support_is_left (0/1), t1 [s],
        exchange_count, toe_pivot (0/1)].
    State: three numeric discrete groups, no abstract state: ``gait_vector``
    (GAIT_VECTOR_NAMES; the last report's gait vector, the gait_vector
    output), ``memory`` (MEMORY_NAMES; the GaitMemory the next update starts
    from) and ``report`` (REPORT_NAMES; the last report's time, exchanged
    flag, fall evidence and per-foot evidence), from which the gait_report
    output rebuilds the GaitReport (its cache entry depends on the gait_vector
    and report groups only). Updated by a periodic discrete update every
    ``params.period`` seconds at ``t = k * period + time_step / 2`` (k >= 1;
    time_step = the plant's), and by forced discrete updates. With a period
    that is a multiple of the plant's time step, each update reads the
    contact results of the plant step that ended half a time step earlier.
    ``report_from_context`` and ``memory_from_context`` read the state.
    """


    def __init__(self, plant, humanoid, params: GaitStateParams | None = None):
        super().__init__()
        self._params = params if params is not None else GaitStateParams()
        self._plant = plant
        self._humanoid = humanoid
        instance = humanoid.model_instance
        self._humanoid_bodies = {int(index) for index in plant.GetBodyIndices(instance)}
        self._foot_body_side = {}
        self._foot_bodies = {}
        for side in SIDES:
            body = plant.GetBodyByName(f"{side}_foot", instance)
            self._foot_body_side[int(body.index())] = side
            self._foot_bodies[side] = body
        self._geometry_part = {}
        for side in SIDES:
            for geometry_id in humanoid.heel_geometries[side]:
                self._geometry_part[geometry_id] = (side, "heel")
            for geometry_id in humanoid.toe_geometries[side]:
                self._geometry_part[geometry_id] = (side, "toe")
        # Heel / toe of each foot sphere, by GeometryId.get_value().
        self._part_by_id_value = {
            geometry_id.get_value(): part for geometry_id, (_, part) in self._geometry_part.items()}
        # _GeometryRole of each of the plant's collision geometries, by GeometryId.get_value()
        # (a contact of another geometry gets its role from the contact's body index).
        self._role_by_id_value = {
            geometry_id.get_value(): self._geometry_role(geometry_id.get_value(), body.index())
            for body in (plant.get_body(BodyIndex(index)) for index in range(plant.num_bodies()))
            for geometry_id in plant.GetCollisionGeometriesForBody(body)}
        # The humanoid's bodies other than the feet, in index order: bit i of the report's
        # body_contact_mask is the i-th of them (a float64 holds 53 bits exactly).
        self._contact_bodies = tuple(
            plant.get_body(BodyIndex(index)) for index in sorted(self._humanoid_bodies)
            if index not in self._foot_body_side)
        if len(self._contact_bodies) > 53:
            raise ValueError(f"GaitStateSystem keeps at most 53 non-foot humanoid bodies in its "
                             f"state, the humanoid has {len(self._contact_bodies)}")
        self._body_bit = {int(body.index()): 1 << bit for bit, body in enumerate(self._contact_bodies)}
        self._head_body = plant.GetBodyByName("head", instance)
        self._p_FootHeel = np.asarray(humanoid.p_FootHeel, dtype=float)
        self._p_FootToe = np.asarray(humanoid.p_FootToe, dtype=float)
        self._contact_results_input = self.DeclareAbstractInputPort(
            name="contact_results", model_value=AbstractValue.Make(ContactResults()))
        self._state_input = self.DeclareVectorInputPort(
            name="state", size=plant.num_multibody_states())
        # The plant context of this system's kinematics (head height, unknown
        # foot geometries): a cache entry of its own Context, filled from the
        # state input once per new state (as Drake's InverseDynamics does).
        plant_context_model = Value(plant.CreateDefaultContext())

        def set_plant_context(context, value):
            plant.SetPositionsAndVelocities(value.get_mutable_value(), self._state_input.Eval(context))

        self._plant_context_cache = self.DeclareCacheEntry(
            description="plant_context",
            value_producer=ValueProducer(allocate=plant_context_model.Clone, calc=set_plant_context),
            prerequisites_of_calc={self.input_port_ticket(self._state_input.get_index())})

        # The state: three numeric discrete groups (see MEMORY_NAMES above), all written by each
        # update. The gait_vector group is the gait_vector output (a state output port, served by
        # Drake without a Python call); the gait_report output rebuilds the GaitReport from the
        # gait_vector and report groups, once per update (the output's cache entry).
        initial = initial_report(self._params)
        self._vector_index = self.DeclareDiscreteState(gait_vector(initial))
        self._memory_index = self.DeclareDiscreteState(
            memory_vector(GaitMemory(support_side=self._params.initial_support_side)))
        self._report_index = self.DeclareDiscreteState(report_vector(initial, 0, math.nan))
        self._gait_report_output = self.DeclareAbstractOutputPort(
            name="gait_report",
            alloc=lambda: AbstractValue.Make(initial_report(self._params)),
            calc=self._calc_gait_report,
            prerequisites_of_calc={self.discrete_state_ticket(self._vector_index),
                                   self.discrete_state_ticket(self._report_index)})
        self._gait_vector_output = self.DeclareStateOutputPort("gait_vector", self._vector_index)
        # Half a plant step after the plant's own periodic step, so that the update never shares its
        # time with a plant step (equal-time events would make it see either the old or the new
        # contact results, depending on rounding), and after the first step (the sampled contact
        # results are empty before it).
        self._update_offset = self._params.period + 0.5 * plant.time_step()
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._params.period, offset_sec=self._update_offset, update=self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)

    @property
    def params(self) -> GaitStateParams:
        return self._params

    @property
    def update_offset(self) -> float:
        """Time of the first periodic update [s] (period + time_step / 2)."""
        return self._update_offset

    def get_contact_results_input_port(self):
        return self._contact_results_input

    def get_state_input_port(self):
        return self._state_input

    def get_gait_report_output_port(self):
        return self._gait_report_output

    def get_gait_vector_output_port(self):
        return self._gait_vector_output

    def evidence_from_contact(self, contact_results, plant_context) -> tuple[dict[str, FootEvidence], str]:
        """Per-foot evidence and a fall reason ("" if none) from contact results and a plant context."""
        evidence, body_contact_mask, head_height = self._measure(contact_results, plant_context)
        return evidence, self.fallen_reason(body_contact_mask, head_height)

    def fallen_reason(self, body_contact_mask: int, head_height: float) -> str:
        """Why the robot has fallen ("" if it has not), from what the fall rule measured.

        body_contact_mask: bit i set if the i-th of the humanoid's non-foot bodies (in body
        index order) touches the ground with at least min_normal_force; head_height: the
        neck's height [m] (NaN: not measured, no fall).
        """
        reasons = []
        if self._params.fallen_on_body_contact and body_contact_mask:
            names = [body.name() for bit, body in enumerate(self._contact_bodies)
                     if body_contact_mask >> bit & 1]
            reasons.append("body contact: " + ", ".join(sorted(set(names))))
        if head_height < self._params.fallen_head_height:
            reasons.append(f"head at {head_height:.3f} m < {self._params.fallen_head_height} m")
        return "; ".join(reasons)

    def _measure(self, contact_results, plant_context) -> tuple[dict[str, FootEvidence], int, float]:
        """Per-foot evidence, the body-contact mask and the head height (see fallen_reason)."""
        if contact_results.num_hydroelastic_contacts() > 0:
            for i in range(contact_results.num_hydroelastic_contacts()):
                info = contact_results.hydroelastic_contact_info(i)
                surface = info.contact_surface()
                for geometry_id in (surface.id_M(), surface.id_N()):
                    if geometry_id in self._geometry_part:
                        raise ValueError(
                            "GaitStateSystem reads point contact only, but a humanoid foot sphere is in "
                            "hydroelastic contact; use contact_model='point' or no hydroelastic properties "
                            "on the foot spheres")
        # An accumulator per foot that has contacts (made at its first one); a
        # foot without any is NO_CONTACT, the evidence of an empty accumulator.
        feet = {}
        body_contact_mask = 0
        min_force = self._params.min_normal_force
        roles = self._role_by_id_value
        contact_info = contact_results.point_pair_contact_info
        for i in range(contact_results.num_point_pair_contacts()):
            info = contact_info(i)
            pair = info.point_pair()
            id_A, id_B = pair.id_A.get_value(), pair.id_B.get_value()
            role_A = roles.get(id_A) or self._geometry_role(id_A, info.bodyA_index())
            role_B = roles.get(id_B) or self._geometry_role(id_B, info.bodyB_index())
            A_is_humanoid = role_A.humanoid
            if A_is_humanoid == role_B.humanoid:
                continue  # self-contact, or no humanoid body involved
            nhat_BA_W = pair.nhat_BA_W
            f_Bc_W = info.contact_force()
            # f_Bc_W . nhat_BA_W: the force on B along the normal; the foot's
            # force is -f_Bc_W if the foot is A (negation is exact, so the
            # foot's normal component is +-f_n bit for bit). numpy's dot (the
            # BLAS one, as the @ operator), not a Python sum: BLAS may fuse.
            f_Bc_n = float(f_Bc_W.dot(nhat_BA_W))
            normal_force = -f_Bc_n
            f_x, f_y, f_z = f_Bc_W.tolist()
            if A_is_humanoid:
                role = role_A
                f_x, f_y, f_z = -f_x, -f_y, -f_z  # exact, as numpy's negation
                f_foot_n = normal_force
            else:
                role = role_B
                f_foot_n = f_Bc_n
            side = role.side
            if side is None:
                if normal_force >= min_force:
                    body_contact_mask |= self._body_bit[int(info.bodyA_index() if A_is_humanoid
                                                            else info.bodyB_index())]
                continue
            part = role.part
            if part is None:
                part = self._nearest_part(plant_context, side,
                                          np.asarray(info.contact_point(), dtype=float))
            accumulator = feet.get(side)
            if accumulator is None:
                accumulator = feet[side] = _FootAccumulator()
            if part == "heel":
                accumulator.heel_normal += normal_force
            else:
                accumulator.toe_normal += normal_force
            # The tangential part f_foot - (f_foot . n) n, component by component.
            n_x, n_y, n_z = nhat_BA_W.tolist()
            accumulator.tangential_x += f_x - f_foot_n * n_x
            accumulator.tangential_y += f_y - f_foot_n * n_y
            accumulator.tangential_z += f_z - f_foot_n * n_z
            # max(normal_force, 0.0), as Python's max picks it (also for -0.0 and NaN).
            accumulator.weighted_slip += (0.0 if normal_force < 0.0 else normal_force) * info.slip_speed()
        left, right = feet.get("left"), feet.get("right")
        evidence = {"left": left.evidence(min_force) if left is not None else NO_CONTACT,
                    "right": right.evidence(min_force) if right is not None else NO_CONTACT}
        head_height = float(self._plant.EvalBodyPoseInWorld(
            plant_context, self._head_body).translation()[2])
        return evidence, body_contact_mask, head_height

    def _geometry_role(self, id_value: int, body_index) -> _GeometryRole:
        """The role of geometry id_value (of body body_index)."""
        index = int(body_index)
        if index in self._humanoid_bodies:
            side = self._foot_body_side.get(index)
            return _GeometryRole(
                True, side, self._part_by_id_value.get(id_value) if side is not None else None)
        return _GeometryRole(False, None, None)

    def _nearest_part(self, plant_context, side: str, p_WC: np.ndarray) -> str:
        X_WF = self._plant.EvalBodyPoseInWorld(plant_context, self._foot_bodies[side])
        p_FC = X_WF.inverse() @ p_WC
        heel_distance = np.linalg.norm(p_FC - self._p_FootHeel)
        toe_distance = np.linalg.norm(p_FC - self._p_FootToe)
        return "heel" if heel_distance <= toe_distance else "toe"

    def _update(self, context, discrete_state):
        memory = memory_from_vector(context.get_discrete_state(self._memory_index).value())
        contact_results = self._contact_results_input.Eval(context)
        evidence, body_contact_mask, head_height = self._measure(
            contact_results, self._plant_context_cache.Eval(context))
        report, memory = classify(
            evidence, memory, self._params, time=context.get_time(),
            fallen_reason=self.fallen_reason(body_contact_mask, head_height))
        discrete_state.set_value(self._vector_index, gait_vector(report))
        discrete_state.set_value(self._memory_index, memory_vector(memory))
        discrete_state.set_value(self._report_index,
                                 report_vector(report, body_contact_mask, head_height))

    def report_from_context(self, context) -> GaitReport:
        """The GaitReport held in this system's context (the gait_report output, rebuilt)."""
        report = context.get_discrete_state(self._report_index).value()
        return report_from_vectors(
            context.get_discrete_state(self._vector_index).value(), report,
            self.fallen_reason(int(report[2]), float(report[3])), self._params.slip_speed_epsilon)

    def memory_from_context(self, context) -> GaitMemory:
        """The GaitMemory held in this system's context (what the next update starts from)."""
        return memory_from_vector(context.get_discrete_state(self._memory_index).value())

    def _calc_gait_report(self, context, output):
        output.set_value(self.report_from_context(context))
