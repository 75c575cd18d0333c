"""Validation of the gait-state system against physics: every Table 2 state and every off-table
label is produced by a short Drake simulation (SAP, 1 ms) of the humanoid held by Drake's joint PD,
and recognised; the evidence is checked against independent physics (weight, Coulomb friction,
kinematics of the contact points).

Sliding is produced by a slippery floor under the left foot (friction 0.01 there, 0.7 under the
right foot): the landing (left) foot slides on it under the forces of the closed chain; on the
ordinary floor (0.7) the same landing sticks.
"""

import math

import numpy as np
import pytest

from models.humanoid import SIDES, standing_positions
from systems.gait_state import OFF_TABLE, ON_TABLE, TABLE_2_BY_STATE, GaitStateParams

from gait_scenes import GaitScenes, Posture, SwingFootTarget

MU = 0.7
ICE = 0.01
MU_ICE = 2 * MU * ICE / (MU + ICE)  # Drake's combination of the foot's 0.7 and the patch's 0.01
PARAMS = GaitStateParams(period=1e-3)
EPS = PARAMS.slip_speed_epsilon
ELBOWS = {"left_elbow": -0.15, "right_elbow": -0.15}
FLAT_SUPPORT = {"right_knee": 0.5, "right_hip": -0.25, "right_ankle": -0.25, **ELBOWS}
TOE_SUPPORT = {"right_knee": 0.9, "right_hip": -0.45, "right_ankle": -0.7, **ELBOWS}
LEFT_FLAT_SUPPORT = {"left_knee": 0.5, "left_hip": -0.25, "left_ankle": -0.25, **ELBOWS}
HEEL_SUPPORT = {"right_knee": 0.5, "right_hip": -0.25, "right_ankle": 0.0, **ELBOWS}


def _probe(scenes):
    def probe(plant_context):
        return dict(bottoms={s: scenes.sphere_bottoms(plant_context, s) for s in SIDES},
                    velocities={s: scenes.contact_point_velocity(plant_context, s) for s in SIDES},
                    p_WCm=scenes.plant.CalcCenterOfMassPositionInWorld(
                        plant_context, [scenes.humanoid.model_instance]))
    return probe


@pytest.fixture(scope="module")
def ground():
    return GaitScenes({
        "gait": PARAMS,
        # fall detected by body contact only (head criterion off)
        "gait_contact_fall": GaitStateParams(period=1e-3, fallen_head_height=-math.inf),
        # a contact threshold above the body weight: nothing ever counts as contact
        "gait_heavy": GaitStateParams(period=1e-3, min_normal_force=2000.0),
        # the defaults (3 ms, the paper's sampling time), as the walking diagram uses them
        "gait_default": GaitStateParams(),
    })


@pytest.fixture(scope="module")
def slippery():
    return GaitScenes({"gait": PARAMS, "gait_left": GaitStateParams(period=1e-3, initial_support_side="left")},
                      left_floor_friction=ICE)


def _landing(scenes, **kw):
    return scenes.landing(probe=_probe(scenes), **kw)


HEEL_LANDING = dict(support_pitch=0.0, swing_x=-0.09, swing_pitch=-0.2, com_x=-0.12, joints=FLAT_SUPPORT)
FLAT_LANDING = dict(support_pitch=0.0, swing_x=-0.09, swing_pitch=0.0, com_x=-0.12, joints=FLAT_SUPPORT)
TOE_HEEL_LANDING = dict(support_pitch=0.25, swing_x=-0.05, swing_pitch=-0.2, com_x=0.0, joints=TOE_SUPPORT,
                        settle=0.0, hover=0.003, descend=0.03, duration=0.12)
TOE_FLAT_LANDING = dict(support_pitch=0.25, swing_x=-0.05, swing_pitch=0.0, com_x=0.0, joints=TOE_SUPPORT,
                        settle=0.0, hover=0.003, descend=0.03, duration=0.12)


@pytest.fixture(scope="module")
def runs(ground, slippery):
    """Every scene, simulated once."""
    out = {}
    g = ground
    probe = _probe(g)
    q_stand = standing_positions(g.plant, g.humanoid)
    out["standing"] = (g, g.run(q_stand, duration=0.2, probe=probe))
    q = g.positions(Posture("right", joints=FLAT_SUPPORT, com_x=-0.12,
                            swing=SwingFootTarget(x=-0.08, lowest_height=0.05, pitch=0.0)))
    out["single_support"] = (g, g.run(q, duration=0.15, probe=probe, support_side="right"))
    q = g.positions(Posture("right", support_pitch=0.25, joints=TOE_SUPPORT, com_x=0.0,
                            swing=SwingFootTarget(x=-0.05, lowest_height=0.05, pitch=0.0)))
    out["toe_pivot"] = (g, g.run(q, duration=0.1, probe=probe, support_side="right"))
    for name, kw in (("heel_landing", HEEL_LANDING), ("flat_landing", FLAT_LANDING),
                     ("toe_heel_landing", TOE_HEEL_LANDING), ("toe_flat_landing", TOE_FLAT_LANDING)):
        out[name + "_sticking"] = (g, _landing(g, **kw))
        out[name + "_sliding"] = (slippery, _landing(slippery, **kw))
    out["exchange"] = (g, _exchange(g, probe))
    # Off-table scenes.
    q = q_stand.copy()
    base_z = g.joint("base_z")
    q[base_z.position_start()] += 0.03
    out["drop"] = (g, g.run(q, duration=0.12, probe=probe))
    ice = slippery
    q = ice.positions(Posture("left", joints=LEFT_FLAT_SUPPORT, com_x=-0.12,
                              swing=SwingFootTarget(x=-0.08, lowest_height=0.05, pitch=0.0)))
    v = np.zeros(ice.plant.num_velocities())
    v[ice.joint("base_x").velocity_start()] = 0.3
    out["skid"] = (ice, ice.run(q, v, duration=0.1, probe=_probe(ice), support_side="left"))
    q = g.positions(Posture("right", support_pitch=-0.25, joints=HEEL_SUPPORT, com_x=0.0,
                            swing=SwingFootTarget(x=-0.05, lowest_height=0.05, pitch=0.0)))
    out["heel_stand"] = (g, g.run(q, duration=0.06, probe=probe, support_side="right"))
    q = q_stand.copy()
    q[g.joint("base_pitch").position_start()] = -math.pi / 2  # lying on its back, toes up, 2 cm up
    q[base_z.position_start()] = 0.14
    out["lying"] = (g, g.run(q, duration=0.15, probe=probe))
    return out


def _exchange(g, probe):
    """Toe-pivot support (right), the left foot lands flat ahead (VI'), then the left leg extends
    (its desired foot height sinks 2 cm below the floor) and shifts the weight onto it: the legs
    exchange (VII); then the right (trailing) leg flexes its knee and lifts the toe (I)."""
    def posture(height):
        return Posture("right", support_pitch=0.25, joints=TOE_SUPPORT, com_x=0.0,
                       swing=SwingFootTarget(x=-0.05, lowest_height=height, pitch=0.0))

    q0 = g.positions(posture(0.003))
    commands = [(k * 1e-3, g.joint_positions(g.positions(posture(0.003 - 0.004 * k / 30))), None)
                for k in range(1, 31)]
    commands += [(0.08 + k * 1e-3, g.joint_positions(g.positions(posture(-0.001 - 0.02 * k / 50))), None)
                 for k in range(1, 51)]
    names = [joint.name() for joint in g.actuator_joints]
    knee, hip = names.index("right_knee"), names.index("right_hip")
    q_extended = commands[-1][1]
    for k in range(1, 51):
        q = q_extended.copy()
        q[knee] += 0.6 * k / 50
        q[hip] -= 0.3 * k / 50
        commands.append((0.16 + k * 1e-3, q, None))
    return g.run(q0, duration=0.25, commands=commands, probe=probe, support_side="right")


def reports(samples, system="gait"):
    return [s["reports"][system] for s in samples]


def run_lengths(labels):
    out = []
    for label in labels:
        if not out or out[-1] != label:
            out.append(label)
    return out


def with_state(samples, state, system="gait"):
    return [s for s in samples if s["reports"][system].state == state]


DT = 1e-3


def probe_at(samples, time):
    return min(samples, key=lambda s: abs(s["time"] - time))["probe"]


def step_end(report):
    """The sample whose plant state holds the velocities of the contact results the report read.

    The update at k * period + dt / 2 falls inside a plant step; Drake's discrete update at the
    step's start already holds the step's result x_{n+1} in the context, and the sampled contact
    results are those of that step (solved velocities = v_{n+1}, geometry = q_n, the state one
    sample earlier)."""
    return report.time + 0.5 * DT


def weight(scenes):
    return scenes.plant.CalcTotalMass(scenes.plant.CreateDefaultContext()) * 9.81


def assert_columns_match_table(report):
    row = TABLE_2_BY_STATE[report.state]
    assert report.variables == row.variables
    assert report.landing_constraints == row.constraints


def test_heel_and_toe_geometries_are_where_the_model_says(ground):
    """The heel (toe) spheres the classifier reads lie on the heel (toe) line of the sole."""
    humanoid = ground.humanoid
    inspector = ground.scene_graph.model_inspector()
    for side in SIDES:
        for ids, line in ((humanoid.heel_geometries[side], humanoid.p_FootHeel),
                          (humanoid.toe_geometries[side], humanoid.p_FootToe)):
            for geometry_id in ids:
                p_FS = inspector.GetPoseInFrame(geometry_id).translation()
                radius = inspector.GetShape(geometry_id).radius()
                assert p_FS[0] == pytest.approx(line[0], abs=radius + 1e-9)
                assert p_FS[2] - radius == pytest.approx(line[2], abs=1e-9)


def test_foot_geometry_outside_the_heel_and_toe_lists_is_placed_by_position():
    """A fifth sphere on the left heel line, unknown to HumanoidModel's lists: its contact is
    counted as heel (nearest line), so the feet still carry the whole weight."""
    scenes = GaitScenes({"gait": PARAMS}, extra_heel_sphere=True)

    def extra_sphere_force(plant_context):
        results = scenes.plant.get_contact_results_output_port().Eval(plant_context)
        force = 0.0
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            if scenes.extra_heel_sphere in (info.point_pair().id_A, info.point_pair().id_B):
                force += abs(info.contact_force()[2])
        return force

    samples = scenes.run(standing_positions(scenes.plant, scenes.humanoid), duration=0.1, probe=extra_sphere_force)
    report = samples[-1]["reports"]["gait"]
    assert report.state == "V'"
    assert samples[-1]["probe"] > 20.0  # the extra sphere does carry load
    total = sum(report.evidence[s].normal_force for s in SIDES)
    assert total == pytest.approx(weight(scenes), rel=0.02)


# --- feet flat ---------------------------------------------------------------------------------------

def test_standing_on_both_flat_feet_is_v_prime(runs):
    scenes, samples = runs["standing"]
    late = [r for r in reports(samples) if r.time >= 0.02]
    assert {r.state for r in late} == {"V'"}
    last = late[-1]
    assert last.support_side == "right" and not last.toe_pivot
    total = sum(last.evidence[s].normal_force for s in SIDES)
    assert total == pytest.approx(weight(scenes), rel=0.02)  # the ground carries the weight
    assert all(last.evidence[s].slip_speed < EPS for s in SIDES)
    assert_columns_match_table(last)


def test_single_flat_support_is_i(runs):
    scenes, samples = runs["single_support"]
    late = [s for s in samples if s["time"] >= 0.01]
    assert {s["reports"]["gait"].state for s in late} == {"I"}
    last = late[-1]
    assert last["reports"]["gait"].evidence["right"].normal_force == pytest.approx(weight(scenes), rel=0.05)
    assert last["probe"]["bottoms"]["left"][:, 2].min() > 0.03  # the swing foot is in the air
    assert_columns_match_table(last["reports"]["gait"])


@pytest.mark.parametrize("scene", ["standing", "single_support"])
def test_heel_and_toe_forces_put_the_centre_of_pressure_under_the_centre_of_mass(runs, scene):
    """The evidence's heel and toe normal forces add up to the foot's, and at rest the centre of
    pressure they give (each at its spheres' mean x) is under the centre of mass (statics)."""
    _, samples = runs[scene]
    last = samples[-1]
    report, probe = last["reports"]["gait"], last["probe"]
    moment, total = 0.0, 0.0
    for side in SIDES:
        evidence = report.evidence[side]
        assert evidence.heel_normal_force + evidence.toe_normal_force == pytest.approx(
            evidence.normal_force, abs=1e-9)
        bottoms = probe["bottoms"][side]  # heel spheres first, then toe spheres
        moment += (evidence.heel_normal_force * bottoms[:2, 0].mean()
                   + evidence.toe_normal_force * bottoms[2:, 0].mean())
        total += evidence.normal_force
    assert report.evidence["right"].heel_normal_force > 20.0
    assert report.evidence["right"].toe_normal_force > 20.0
    assert moment / total == pytest.approx(probe["p_WCm"][0], abs=3e-3)


# --- support heel raised ------------------------------------------------------------------------------

def test_toe_pivot_support_is_ii(runs):
    _, samples = runs["toe_pivot"]
    window = [s for s in samples if 0.01 <= s["time"] <= 0.08]
    assert {s["reports"]["gait"].state for s in window} == {"II"}
    for s in window:
        report, bottoms = s["reports"]["gait"], s["probe"]["bottoms"]["right"]
        assert report.toe_pivot and report.variables[0] == "q1..q18"
        support = report.evidence["right"]
        assert support.heel_normal_force == 0.0 and support.toe_normal_force == support.normal_force
        # independent kinematics: heel spheres well above the floor, toe spheres on it
        assert bottoms[:2, 2].min() > 0.03
        assert abs(bottoms[2:, 2]).max() < 2e-3
        assert_columns_match_table(report)


# --- landing foot at heel or toe, sliding and sticking -------------------------------------------

def _check_sticking(samples, state, side="left", minimum=20):
    hits = with_state(samples, state)
    assert len(hits) >= minimum, run_lengths(r.state for r in reports(samples))
    for s in hits:
        report = s["reports"]["gait"]
        evidence = report.evidence[report.swing_side]
        assert report.swing_side == side
        assert evidence.slip_speed < EPS
        assert evidence.tangential_force <= MU * evidence.normal_force + 1.0  # inside the friction cone
        assert_columns_match_table(report)
    # independent: the landing foot's contact points barely move at the end of the window
    last = hits[-1]
    touching = last["probe"]["bottoms"][side][:, 2] < 1e-3
    assert touching.any()
    assert np.linalg.norm(last["probe"]["velocities"][side][touching][:, :2], axis=1).max() < EPS
    return hits


def _check_sliding(samples, state, side="left", minimum=10):
    hits = with_state(samples, state)
    assert len(hits) >= minimum, run_lengths(r.state for r in reports(samples))
    for s in hits:
        report = s["reports"]["gait"]
        evidence = report.evidence[report.swing_side]
        assert report.swing_side == side
        assert evidence.slip_speed >= EPS
        assert_columns_match_table(report)
    # Coulomb: a sliding contact carries mu * normal force tangentially (fast slides only, away
    # from SAP's regularisation near zero slip); slip speed equals the contact points' speed.
    fast = [s for s in hits if s["reports"]["gait"].evidence[side].slip_speed > 2 * EPS]
    assert fast
    for s in fast:
        report = s["reports"]["gait"]
        evidence = report.evidence[side]
        assert evidence.tangential_force == pytest.approx(MU_ICE * evidence.normal_force, rel=0.05)
        # the plant state at the report's time (the report is from the update at report.time)
        probe = probe_at(samples, step_end(report))
        touching = probe["bottoms"][side][:, 2] < 0.0
        speeds = np.linalg.norm(probe["velocities"][side][touching][:, [0, 1]], axis=1)
        # the force-weighted mean slip lies within the touching points' speeds
        assert speeds.min() * 0.995 - 1e-4 <= evidence.slip_speed <= speeds.max() * 1.005 + 1e-4
    return hits


def test_heel_touchdown_sticking_is_iii_prime(runs):
    hits = _check_sticking(runs["heel_landing_sticking"][1], "III'")
    evidence = hits[-1]["reports"]["gait"].evidence["left"]
    assert evidence.heel_contact and not evidence.toe_contact


def test_heel_touchdown_sliding_is_iii(runs):
    hits = _check_sliding(runs["heel_landing_sliding"][1], "III")
    assert all(not s["reports"]["gait"].toe_pivot for s in hits)


def test_heel_touchdown_on_toe_pivot_sticking_is_iv_prime(runs):
    hits = _check_sticking(runs["toe_heel_landing_sticking"][1], "IV'", minimum=5)
    assert all(s["reports"]["gait"].toe_pivot for s in hits)


def test_heel_touchdown_on_toe_pivot_sliding_is_iv(runs):
    hits = _check_sliding(runs["toe_heel_landing_sliding"][1], "IV", minimum=3)
    assert all(s["reports"]["gait"].toe_pivot for s in hits)


# --- landing foot flat, sliding and sticking --------------------------------------------------------

def test_flat_landing_sticking_is_v_prime(runs):
    samples = runs["flat_landing_sticking"][1]
    hits = _check_sticking(samples, "V'")
    assert [r.state for r in reports(samples)][-1] == "V'"


def test_flat_landing_sliding_is_v(runs):
    _check_sliding(runs["flat_landing_sliding"][1], "V")


def test_flat_landing_on_toe_pivot_sticking_is_vi_prime(runs):
    hits = _check_sticking(runs["toe_flat_landing_sticking"][1], "VI'")
    for s in hits:
        evidence = s["reports"]["gait"].evidence
        # no exchange while the support toe carries most of the weight
        assert evidence["left"].normal_force < evidence["right"].normal_force


def test_flat_landing_on_toe_pivot_sliding_is_vi(runs):
    _check_sliding(runs["toe_flat_landing_sliding"][1], "VI", minimum=3)


# --- the leg exchange --------------------------------------------------------------------------------

def test_leg_exchange_vi_prime_to_vii_to_i(runs):
    _, samples = runs["exchange"]
    sequence = run_lengths(r.state for r in reports(samples))
    assert sequence[sequence.index("VI'"):][:3] == ["VI'", "VII", "I"], sequence
    all_reports = reports(samples)
    k = next(i for i, r in enumerate(all_reports) if r.state == "VII")
    before, at = all_reports[k - 1], all_reports[k]
    assert before.state == "VI'" and before.support_side == "right" and before.exchange_count == 0
    assert at.exchanged and at.support_side == "left" and at.swing_side == "right"
    assert at.t1 == pytest.approx(at.time) and at.exchange_count == 1
    # physics: at the exchange the flat (left) foot carries at least half of the feet's load and
    # the old support foot still touches at its toe only
    left, right = at.evidence["left"], at.evidence["right"]
    assert left.normal_force >= right.normal_force
    assert right.toe_contact and not right.heel_contact
    assert_columns_match_table(at)
    # after the exchange: t1 stays, VII while the right toe trails, then I with the right foot up
    after = all_reports[k:]
    assert all(r.t1 == at.t1 and r.exchange_count == 1 and r.support_side == "left" for r in after)
    i_samples = [s for s in samples[k:] if s["reports"]["gait"].state == "I"]
    assert i_samples and i_samples[-1]["probe"]["bottoms"]["right"][:, 2].min() > 0.005


def test_default_period_sees_the_same_exchange(runs):
    """The default 3 ms classifier, in the same simulation, reports the same exchange within
    one of its periods."""
    _, samples = runs["exchange"]
    fine, coarse = reports(samples, "gait"), reports(samples, "gait_default")
    assert coarse[-1].exchange_count == fine[-1].exchange_count == 1
    assert coarse[-1].support_side == "left"
    assert abs(coarse[-1].t1 - fine[-1].t1) <= GaitStateParams().period + 1e-9
    assert {"VI'", "VII", "I"} <= {r.state for r in coarse}
    assert all(round((r.time - 0.5e-3) / 3e-3, 6).is_integer() for r in coarse[3:])  # k * 3 ms + dt / 2


# --- off-table labels -----------------------------------------------------------------------------------

def test_dropped_robot_is_airborne_then_lands(runs):
    _, samples = runs["drop"]
    sequence = run_lengths(r.state for r in reports(samples))
    assert sequence[:2] == ["unknown", "airborne"] and sequence[-1] == "V'", sequence
    airborne = with_state(samples, "airborne")
    assert len(airborne) >= 50  # a 3 cm drop lasts sqrt(2 * 0.03 / 9.81) = 78 ms
    for s in airborne:
        report = s["reports"]["gait"]
        # the contact geometry of the step the report read is the state at its start
        bottoms = probe_at(samples, step_end(report) - DT)["bottoms"]
        assert bottoms["left"][:, 2].min() > 0 and bottoms["right"][:, 2].min() > 0
        assert not report.on_table and report.variables == ()


def test_skidding_support_foot_is_support_sliding(runs):
    """Single support on the left foot, on the slippery patch, the body moving forward at 0.3 m/s:
    the support foot slides (a gait system whose initial support side is left)."""
    _, samples = runs["skid"]
    hits = with_state(samples, "support_sliding", system="gait_left")
    assert len(hits) >= 80
    for s in hits:
        report = s["reports"]["gait_left"]
        support = report.evidence["left"]
        assert report.support_side == "left" and not report.on_table
        assert support.slip_speed >= EPS and not report.evidence["right"].in_contact
        assert support.tangential_force == pytest.approx(MU_ICE * support.normal_force, rel=0.05)
        probe = probe_at(samples, step_end(report))
        touching = probe["bottoms"]["left"][:, 2] < 0.0
        speed = np.linalg.norm(probe["velocities"]["left"][touching][:, :2], axis=1).mean()
        assert speed == pytest.approx(support.slip_speed, rel=0.005, abs=1e-4)


def test_support_on_heel_only_is_off_table(runs):
    _, samples = runs["heel_stand"]
    hits = with_state(samples, "support_heel_only")
    assert len(hits) >= 20
    for s in hits:
        bottoms = s["probe"]["bottoms"]["right"]
        assert bottoms[2:, 2].min() > 0.03 and abs(bottoms[:2, 2]).max() < 2e-3  # toe up, heel down
        assert not s["reports"]["gait"].on_table


def test_lying_robot_is_fallen(runs):
    _, samples = runs["lying"]
    head_and_contact = reports(samples, "gait")
    assert all(r.state == "fallen" for r in head_and_contact[1:])  # the neck is low from the start
    contact_only = reports(samples, "gait_contact_fall")
    sequence = run_lengths(r.state for r in contact_only)
    assert "airborne" in sequence and sequence[-1] == "fallen", sequence  # falls, then touches
    assert "body contact" in contact_only[-1].fallen_reason


def test_contact_threshold_above_the_weight_sees_no_contact(runs):
    _, samples = runs["standing"]
    assert {r.state for r in reports(samples, "gait_heavy")[1:]} == {"airborne"}


def test_every_state_and_off_table_label_is_produced(runs):
    seen = {r.state for _, samples in runs.values() for system in ("gait",) for r in reports(samples, system)}
    assert set(ON_TABLE) <= seen, set(ON_TABLE) - seen
    assert set(OFF_TABLE) <= seen, set(OFF_TABLE) - seen
