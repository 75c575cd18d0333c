"""Unit tests of the gait-state classifier (FootEvidence in, labels out) and of the LeafSystem alone."""

import dataclasses
import itertools
import math

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, ContactResults, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from models.humanoid import add_ground, add_humanoid, standing_positions
from systems.gait_state import (
    GAIT_VECTOR_NAMES, NO_CONTACT, OFF_TABLE, ON_TABLE, STATE_BY_CODE, STATE_CODES, TABLE_2,
    MEMORY_NAMES, REPORT_NAMES, TABLE_2_BY_STATE, FootEvidence, GaitMemory, GaitReport,
    GaitStateParams, GaitStateSystem, classify, gait_vector, implied_variables_and_constraints,
    landing_constraints, memory_from_vector, memory_vector, report_from_vectors, report_vector)

PARAMS = GaitStateParams()
EPS = PARAMS.slip_speed_epsilon


def foot(kind, *, slip=0.0, normal=300.0, tangential=10.0):
    """FootEvidence of a foot touching with kind in none/heel/toe/flat."""
    if kind == "none":
        return NO_CONTACT
    return FootEvidence(heel_contact=kind in ("heel", "flat"), toe_contact=kind in ("toe", "flat"),
                        normal_force=normal, tangential_force=tangential, slip_speed=slip)


def run(support, landing, memory=None, support_side="right", time=1.0, fallen_reason=""):
    memory = memory or GaitMemory(support_side=support_side)
    swing_side = "left" if memory.support_side == "right" else "right"
    evidence = {memory.support_side: support, swing_side: landing}
    return classify(evidence, memory, PARAMS, time=time, fallen_reason=fallen_reason)


# --- Table 2 as data ------------------------------------------------------------------------------

def test_table_2_rows_are_the_papers_eleven_states():
    assert tuple(row.state for row in TABLE_2) == ON_TABLE
    assert ON_TABLE == ("I", "II", "III", "III'", "IV", "IV'", "V", "V'", "VI", "VI'", "VII")
    assert not set(ON_TABLE) & set(OFF_TABLE)
    # Column facts of the paper's text: q1 present exactly in II, IV, IV', VI, VI'.
    toe_pivot_rows = {row.state for row in TABLE_2 if row.variables[0] == "q1..q18"}
    assert toe_pivot_rows == {"II", "IV", "IV'", "VI", "VI'"}
    # Primed rows are the unprimed contact plus C3 and its multiplier f_ny.
    for state in ("III", "IV", "V", "VI"):
        plain, primed = TABLE_2_BY_STATE[state], TABLE_2_BY_STATE[state + "'"]
        assert primed.constraints == plain.constraints | {"C3"}
        assert primed.variables == plain.variables + ("f_ny",)
    # Every constraint has exactly its multiplier among the variables.
    multiplier = {"C1": "f_nz", "C2": "tau_n", "C3": "f_ny"}
    for row in TABLE_2:
        assert set(row.variables[1:]) == {multiplier[c] for c in row.constraints}, row.state


def test_state_codes_are_unique_and_documented():
    assert len(set(STATE_CODES.values())) == len(STATE_CODES)
    assert set(STATE_CODES) == set(ON_TABLE) | set(OFF_TABLE)
    assert [STATE_CODES[s] for s in ON_TABLE] == list(range(1, 12))
    assert all(STATE_CODES[s] <= 0 for s in OFF_TABLE)
    assert all(STATE_BY_CODE[code] == state for state, code in STATE_CODES.items())


# --- classification from evidence ---------------------------------------------------------------

CONTACT_CASES = {
    # (support kind, landing kind, landing slip) -> expected state
    ("flat", "none", 0.0): "I",
    ("toe", "none", 0.0): "II",
    ("flat", "heel", 0.2): "III",
    ("flat", "toe", 0.2): "III",
    ("flat", "heel", 0.0): "III'",
    ("toe", "heel", 0.2): "IV",
    ("toe", "heel", 0.0): "IV'",
    ("flat", "flat", 0.2): "V",
    ("flat", "flat", 0.0): "V'",
    ("toe", "flat", 0.2): "VI",
}


@pytest.mark.parametrize("case", sorted(CONTACT_CASES))
def test_contact_classifies_into_its_row(case):
    support_kind, landing_kind, slip = case
    # Landing load kept small so that no exchange happens.
    report, memory = run(foot(support_kind, normal=500.0), foot(landing_kind, slip=slip, normal=50.0))
    assert report.state == CONTACT_CASES[case]
    assert report.on_table and not report.exchanged and memory.support_side == "right"
    assert report.toe_pivot == (support_kind == "toe")


def test_vi_prime_while_the_toe_carries_most_of_the_weight():
    report, _ = run(foot("toe", normal=500.0), foot("flat", normal=100.0))
    assert report.state == "VI'" and report.support_side == "right" and report.exchange_count == 0


@pytest.mark.parametrize("support_kind,landing_kind,slip", list(itertools.product(
    ("flat", "toe"), ("none", "heel", "toe", "flat"), (0.0, 0.5))))
def test_derived_columns_equal_table_row(support_kind, landing_kind, slip):
    """The variables and constraints derived from the contact, one contact at a time, equal the
    columns of the Table 2 row that the label points to."""
    support, landing = foot(support_kind, normal=500.0), foot(landing_kind, slip=slip, normal=50.0)
    report, _ = run(support, landing)
    row = TABLE_2_BY_STATE[report.state]
    variables, constraints = implied_variables_and_constraints(support, landing, EPS)
    assert variables == row.variables == report.variables
    assert constraints == row.constraints == report.landing_constraints


def test_landing_constraints_per_contact():
    assert landing_constraints(NO_CONTACT, EPS) == frozenset()
    assert landing_constraints(foot("heel", slip=1.0), EPS) == {"C1"}
    assert landing_constraints(foot("toe", slip=0.0), EPS) == {"C1", "C3"}
    assert landing_constraints(foot("flat", slip=1.0), EPS) == {"C1", "C2"}
    assert landing_constraints(foot("flat", slip=0.0), EPS) == {"C1", "C2", "C3"}


def test_slip_threshold_is_strict():
    below = foot("flat", slip=EPS * 0.999, normal=50.0)
    at = foot("flat", slip=EPS, normal=50.0)
    assert run(foot("flat"), below)[0].state == "V'"
    assert run(foot("flat"), at)[0].state == "V"


# --- off-table labels -------------------------------------------------------------------------------

def test_airborne_keeps_the_support_leg():
    report, memory = run(NO_CONTACT, NO_CONTACT)
    assert report.state == "airborne" and not report.on_table and report.variables == ()
    assert memory.support_side == "right" and report.exchange_count == 0


def test_support_heel_only_is_off_table():
    report, _ = run(foot("heel"), NO_CONTACT)
    assert report.state == "support_heel_only" and not report.on_table
    report, _ = run(foot("heel"), foot("flat", normal=50.0))
    assert report.state == "support_heel_only"
    assert report.landing_constraints == {"C1", "C2", "C3"}  # still derived for the landing foot


def test_support_sliding_unless_the_landing_foot_holds():
    sliding_support = foot("flat", slip=0.3)
    assert run(sliding_support, NO_CONTACT)[0].state == "support_sliding"
    assert run(sliding_support, foot("flat", slip=0.3, normal=50.0))[0].state == "support_sliding"
    # the landing foot holds: its row is reported
    assert run(sliding_support, foot("flat", slip=0.0, normal=50.0))[0].state == "V'"


def test_fallen_has_priority_and_keeps_memory():
    memory = GaitMemory(support_side="left", t1=0.4, exchange_count=3)
    report, new_memory = run(foot("toe"), foot("flat", normal=1000.0), memory=memory,
                             fallen_reason="body contact: upper_body")
    assert report.state == "fallen" and report.fallen_reason == "body contact: upper_body"
    assert new_memory == memory


# --- leg exchange --------------------------------------------------------------------------------------

def test_weight_transfer_exchanges_into_vii():
    memory = GaitMemory(support_side="right", t1=0.0, exchange_count=0)
    report, memory = run(foot("toe", normal=200.0), foot("flat", normal=400.0), memory=memory, time=2.5)
    assert report.exchanged and report.state == "VII"
    assert (report.support_side, report.swing_side) == ("left", "right")
    assert report.t1 == 2.5 and report.exchange_count == 1 and memory.trailing
    assert report.variables == TABLE_2_BY_STATE["VII"].variables
    # Next update, the same contact: still VII, no second exchange (no swap back).
    evidence = {"left": foot("flat", normal=450.0), "right": foot("toe", normal=150.0)}
    report, memory = classify(evidence, memory, PARAMS, time=2.6)
    assert report.state == "VII" and not report.exchanged and report.t1 == 2.5
    # The trailing foot leaves the ground: I, and trailing ends.
    evidence = {"left": foot("flat", normal=600.0), "right": NO_CONTACT}
    report, memory = classify(evidence, memory, PARAMS, time=2.7)
    assert report.state == "I" and not memory.trailing
    # A later sticking edge contact of the same foot is III', not VII.
    evidence = {"left": foot("flat", normal=500.0), "right": foot("heel", normal=50.0)}
    report, memory = classify(evidence, memory, PARAMS, time=3.0)
    assert report.state == "III'" and report.exchange_count == 1


def test_no_exchange_when_the_landing_foot_slides_or_is_not_flat():
    for landing in (foot("flat", slip=0.5, normal=500.0), foot("heel", normal=500.0)):
        report, memory = run(foot("toe", normal=100.0), landing)
        assert not report.exchanged and memory.support_side == "right"


def test_exchange_load_share_parameter():
    support, landing = foot("toe", normal=300.0), foot("flat", normal=300.0)
    assert classify({"right": support, "left": landing}, GaitMemory(), PARAMS, time=0.1)[0].exchanged
    strict = GaitStateParams(exchange_load_share=0.8)
    report, _ = classify({"right": support, "left": landing}, GaitMemory(), strict, time=0.1)
    assert report.state == "VI'" and not report.exchanged


def test_exchange_hold_updates_shows_vi_prime_before_the_exchange():
    """With exchange_hold_updates = N the landing foot must have held (flat, sticking) at the
    N updates before the exchanging one: VI' for N updates, then VII at the (N+1)-th; a
    slide in between starts the count again; N = 0 is the rule without the condition."""
    support, holding = foot("toe", normal=100.0), foot("flat", normal=500.0)
    sliding = foot("flat", normal=500.0, slip=0.2)
    evidence = {"right": support, "left": holding}
    report, memory = classify(evidence, GaitMemory(), PARAMS, time=0.1)
    assert report.exchanged and report.state == "VII" and memory.swing_hold_updates == 0
    for n in (1, 2):
        params = GaitStateParams(exchange_hold_updates=n)
        memory, states = GaitMemory(), []
        for k in range(n + 1):
            report, memory = classify(evidence, memory, params, time=0.1 + 0.003 * k)
            states.append(report.state)
        assert states == ["VI'"] * n + ["VII"]
        assert report.exchanged and report.t1 == pytest.approx(0.1 + 0.003 * n)
        assert memory.support_side == "left" and memory.swing_hold_updates == 0
    params = GaitStateParams(exchange_hold_updates=1)
    _, memory = classify(evidence, GaitMemory(), params, time=0.1)
    report, memory = classify({"right": support, "left": sliding}, memory, params, time=0.103)
    assert report.state == "VI" and memory.swing_hold_updates == 0
    report, memory = classify(evidence, memory, params, time=0.106)
    assert report.state == "VI'" and not report.exchanged and memory.swing_hold_updates == 1
    assert classify(evidence, memory, params, time=0.109)[0].exchanged
    for bad in (-1, 0.5, True):
        with pytest.raises(ValueError, match="exchange_hold_updates"):
            GaitStateParams(exchange_hold_updates=bad)


def test_lost_support_exchanges():
    report, memory = run(NO_CONTACT, foot("heel", normal=300.0), time=0.7)
    assert report.exchanged and report.support_side == "left" and report.t1 == 0.7
    assert report.state == "support_heel_only" and not memory.trailing


def test_exchange_with_the_trailing_foot_already_off_is_i():
    report, memory = run(NO_CONTACT, foot("flat", normal=600.0), time=0.9)
    assert report.exchanged and report.state == "I" and not memory.trailing


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="slip_speed_epsilon"):
        GaitStateParams(slip_speed_epsilon=0.0)
    with pytest.raises(ValueError, match="min_normal_force"):
        GaitStateParams(min_normal_force=-1.0)
    with pytest.raises(ValueError, match="initial_support_side"):
        GaitStateParams(initial_support_side="middle")
    with pytest.raises(ValueError, match="period"):
        GaitStateParams(period=0.0)
    with pytest.raises(ValueError, match="exchange_load_share"):
        GaitStateParams(exchange_load_share=1.5)
    with pytest.raises(ValueError, match="side"):
        classify({"middle": NO_CONTACT}, GaitMemory(), PARAMS, time=0.0)


def test_classify_makes_ordinary_frozen_instances():
    """classify's report and memory (and the system's evidence) are what the constructors make:
    every field set, equal, the same repr, immutable; an unchanged memory may be the old one."""
    from systems.gait_state import _FootAccumulator

    accumulator = _FootAccumulator()
    accumulator.heel_normal, accumulator.tangential_x, accumulator.weighted_slip = 300.0, 4.0, 0.6
    made = [accumulator.evidence(PARAMS.min_normal_force)]
    for support, landing in ((NO_CONTACT, NO_CONTACT), (foot("toe", normal=200.0), foot("flat", normal=400.0)),
                             (foot("flat"), foot("heel", slip=0.5))):
        report, memory = run(support, landing)
        made += [report, memory]
    for instance in made:
        cls = type(instance)
        fields = {field.name: getattr(instance, field.name) for field in dataclasses.fields(cls)}
        assert vars(instance) == fields
        assert instance == cls(**fields) and repr(instance) == repr(cls(**fields))
        with pytest.raises(dataclasses.FrozenInstanceError):
            instance.time = 2.0
    assert made[0] == FootEvidence(heel_contact=True, toe_contact=False, normal_force=300.0,
                                   tangential_force=4.0, slip_speed=0.002,
                                   heel_normal_force=300.0, toe_normal_force=0.0)
    memory = GaitMemory(support_side="left", t1=0.5, exchange_count=2)
    assert run(foot("flat"), NO_CONTACT, memory=memory)[1] == memory


def test_gait_vector_of_a_report():
    report, _ = run(foot("toe", normal=200.0), foot("flat", normal=400.0), time=1.25)
    np.testing.assert_array_equal(gait_vector(report), [STATE_CODES["VII"], 1.0, 1.25, 1.0, 0.0])
    assert len(GAIT_VECTOR_NAMES) == 5


# --- the LeafSystem alone ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def lone_system():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap"),
                                 builder)
    humanoid = add_humanoid(plant)
    add_ground(plant)
    plant.Finalize()
    system = GaitStateSystem(plant, humanoid, GaitStateParams(initial_support_side="left"))
    q = standing_positions(plant, humanoid)
    return plant, humanoid, system, q


def test_ports(lone_system):
    plant, _, system, _ = lone_system
    assert [system.get_input_port(i).get_name() for i in range(system.num_input_ports())] == [
        "contact_results", "state"]
    assert [system.get_output_port(i).get_name() for i in range(system.num_output_ports())] == [
        "gait_report", "gait_vector"]
    assert system.get_state_input_port().size() == plant.num_multibody_states()
    assert system.get_gait_vector_output_port().size() == 5
    # Outputs depend on the internal state only: no algebraic loop through a controller.
    assert not system.HasAnyDirectFeedthrough()


def _fixed_context(plant, system, q, contact_results):
    context = system.CreateDefaultContext()
    system.get_contact_results_input_port().FixValue(context, contact_results)
    system.get_state_input_port().FixValue(context, np.concatenate([q, np.zeros(plant.num_velocities())]))
    return context


def _forced_update(system, context):
    """Runs the system's forced (discrete) update on context, as the Simulator applies one."""
    discrete_state = system.AllocateDiscreteVariables()
    system.CalcForcedDiscreteVariableUpdate(context, discrete_state)
    context.SetDiscreteState(discrete_state)


def test_state_is_numeric_discrete_updated_by_a_periodic_discrete_update(lone_system):
    plant, _, system, _ = lone_system
    # No abstract state, hence no unrestricted update: the Simulator does not copy the whole
    # diagram's state, invalidate its caches and ask for witness functions at each update.
    assert system.num_abstract_states() == 0
    context = system.CreateDefaultContext()
    assert [context.get_discrete_state(i).size() for i in range(context.num_discrete_state_groups())] \
        == [len(GAIT_VECTOR_NAMES), len(MEMORY_NAMES), len(REPORT_NAMES)]
    attribute = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attribute.period_sec() == system.params.period
    assert attribute.offset_sec() == system.update_offset == system.params.period + 0.5 * plant.time_step()
    assert system.memory_from_context(context) == GaitMemory(support_side="left")
    assert np.isnan(context.get_discrete_state(2).value()[REPORT_NAMES.index("head_height")])


def test_state_vectors_round_trip_reports_and_memories_exactly(lone_system):
    """Every report and memory classify makes comes back from the state's numbers bit for bit."""
    _, _, system, _ = lone_system
    odd = FootEvidence(heel_contact=True, toe_contact=False, normal_force=-0.0,
                       tangential_force=1.0 / 3.0, slip_speed=5e-324, heel_normal_force=-0.0,
                       toe_normal_force=0.1 + 0.2)
    kinds = ("none", "heel", "toe", "flat")
    cases = [(foot(a, slip=slip, normal=math.pi * 100), foot(b, slip=slip, normal=math.e * 100))
             for a in kinds for b in kinds for slip in (0.0, 0.5)] + [(odd, foot("flat")), (foot("toe"), odd)]
    memories = [GaitMemory(support_side="right", t1=0.1 + 0.2, exchange_count=7, trailing=True,
                           swing_hold_updates=3), GaitMemory(support_side="left")]
    falls = [(0, math.nan), (0, 1.2345678901234567), (0, 0.123456789), (0b101, 1.5), (0b11, -0.25)]
    checked = 0
    for (support, landing), memory, (mask, head) in itertools.product(cases, memories, falls):
        reason = system.fallen_reason(mask, head)
        report, new_memory = run(support, landing, memory=memory, time=1.0 + 2.0 ** -40,
                                 fallen_reason=reason)
        rebuilt = report_from_vectors(gait_vector(report), report_vector(report, mask, head), reason, EPS)
        assert rebuilt == report and repr(rebuilt) == repr(report)
        for field in dataclasses.fields(GaitReport):
            assert type(getattr(rebuilt, field.name)) is type(getattr(report, field.name)), field.name
        for side in ("left", "right"):
            for field in dataclasses.fields(FootEvidence):
                a, b = getattr(rebuilt.evidence[side], field.name), getattr(report.evidence[side], field.name)
                assert type(a) is type(b) and (a == b and math.copysign(1, a) == math.copysign(1, b)
                                               if isinstance(a, float) else a is b), field.name
        assert memory_from_vector(memory_vector(new_memory)) == new_memory
        assert repr(memory_from_vector(memory_vector(new_memory))) == repr(new_memory)
        checked += 1
    assert checked == len(cases) * len(memories) * len(falls)
    assert system.fallen_reason(0, math.nan) == "" and system.fallen_reason(0, 2.0) == ""
    assert system.fallen_reason(0, 0.5) == "head at 0.500 m < 1.0 m"
    first, second = system._contact_bodies[0].name(), system._contact_bodies[1].name()
    assert system.fallen_reason(0b11, 0.5) == (
        f"body contact: {', '.join(sorted([first, second]))}; head at 0.500 m < 1.0 m")


def test_before_first_update_is_unknown(lone_system):
    plant, _, system, q = lone_system
    context = _fixed_context(plant, system, q, ContactResults())
    report = system.get_gait_report_output_port().Eval(context)
    assert report.state == "unknown" and report.support_side == "left" and report.t1 == 0.0
    np.testing.assert_array_equal(system.get_gait_vector_output_port().Eval(context), [0, 1, 0, 0, 0])


def test_forced_update_without_contact_is_airborne(lone_system):
    plant, _, system, q = lone_system
    context = _fixed_context(plant, system, q, ContactResults())
    context.SetTime(0.5)
    _forced_update(system, context)
    report = system.get_gait_report_output_port().Eval(context)
    assert report.state == "airborne" and report.time == 0.5 and report.fallen_reason == ""
    assert report.evidence["left"] == NO_CONTACT == report.evidence["right"]
    assert system.get_gait_vector_output_port().Eval(context)[0] == STATE_CODES["airborne"]


def test_low_head_is_fallen(lone_system):
    plant, humanoid, system, q = lone_system
    # Lower the whole robot so that the neck is below fallen_head_height (independent: the
    # neck height of the standing pose, computed from the plant, minus the drop).
    context_plant = plant.CreateDefaultContext()
    plant.SetPositions(context_plant, q)
    neck = plant.EvalBodyPoseInWorld(context_plant, plant.GetBodyByName("head")).translation()[2]
    drop = neck - system.params.fallen_head_height + 0.05
    base_z = plant.GetJointByName("base_z", humanoid.model_instance)
    base_z.set_translation(context_plant, base_z.get_translation(context_plant) - drop)
    context = _fixed_context(plant, system, plant.GetPositions(context_plant), ContactResults())
    _forced_update(system, context)
    report = system.get_gait_report_output_port().Eval(context)
    assert report.state == "fallen" and "head" in report.fallen_reason
    assert math.isclose(float(report.fallen_reason.split(" ")[2]), neck - drop, abs_tol=1e-3)
