"""The walking diagram: wiring, a short closed-loop walk, and the vls-walk outputs."""

import json
import subprocess
import sys

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator

from diagrams.scenario import load_scenario
from diagrams.analysis import (
    PAPER_CYCLE_STEP, contains_in_order, cycle_fraction, cycle_subsequence_fraction, run_length,
    step_metrics, step_sequences)
from diagrams.walking import build_walking_diagram


def _simulate(name, duration):
    scenario = load_scenario(name)
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    logs = {key: logger.FindLog(root) for key, logger in handles.loggers.items()}
    return scenario, diagram, handles, root, logs


@pytest.fixture(scope="module")
def short_walk():
    """The default scenario simulated for 1.2 s (its first step)."""
    return _simulate("default", 1.2)


@pytest.fixture(scope="module")
def short_steps_walk():
    """The previous default (no swing-foot path) for 1.2 s."""
    return _simulate("short_steps", 1.2)


def test_diagram_is_named_and_wired(short_walk):
    _, diagram, handles, _, _ = short_walk
    assert diagram.get_name() == "vls_walking"
    names = {system.get_name() for system in diagram.GetSystems()}
    assert {"plant", "scene_graph", "pose_sensor", "gait_state", "vls_controller",
            "state_logger", "gait_vector_logger", "actuation_logger",
            "head_error_logger"} <= names
    controller = handles.controller
    assert [controller.get_input_port(i).get_name()
            for i in range(controller.num_input_ports())] == ["X_HR", "gait_report", "state"]
    connections = {
        (out_sys.get_name(), out_sys.get_output_port(out_index).get_name(),
         in_sys.get_name(), in_sys.get_input_port(in_index).get_name())
        for (in_sys, in_index), (out_sys, out_index) in diagram.connection_map().items()}
    assert ("pose_sensor", "X_HR", "vls_controller", "X_HR") in connections
    assert ("gait_state", "gait_report", "vls_controller", "gait_report") in connections
    assert ("vls_controller", "actuation", "plant", "actuation") in connections


def test_python_systems_declare_no_witness_functions(short_walk):
    """The project's Python systems in the walk are ProjectLeafSystems (the
    public DoGetWitnessFunctions override, tests/test_leaf_system.py), and
    the diagram has no witness function: Drake's default."""
    from systems.leaf_system import ProjectLeafSystem
    _, diagram, handles, root, _ = short_walk
    systems = [handles.pose_sensor, handles.gait_state, handles.controller,
               handles.extras["drm_monitor"]]
    assert {s.get_name() for s in diagram.GetSystems() if isinstance(s, ProjectLeafSystem)} == {
        s.get_name() for s in systems} | ({"drm_meshcat"} if "drm_meshcat" in handles.extras else set())
    for system in systems:
        assert type(system).DoGetWitnessFunctions is ProjectLeafSystem.DoGetWitnessFunctions
        assert system.GetWitnessFunctions(system.GetMyContextFromRoot(root)) == []
    assert diagram.GetWitnessFunctions(root) == []


def test_the_monitor_has_its_own_support_rooted_chain(short_walk):
    _, _, handles, _, _ = short_walk
    monitor = handles.extras["drm_monitor"]
    assert monitor.evaluator.support_rooted is not handles.support_rooted


def test_one_fall_height_for_the_gait_state_and_the_fall_monitor(short_walk):
    scenario, _, handles, _, _ = short_walk
    assert handles.gait_state.params.fallen_head_height == scenario.fall.min_head_height_m == 1.0


def test_sensor_in_the_loop_sees_the_plant_head(short_walk):
    _, _, handles, root, _ = short_walk
    plant = handles.plant
    plant_context = plant.GetMyContextFromRoot(root)
    X_WH = plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName("head"))
    X_WR = plant.EvalBodyPoseInWorld(plant_context, handles.target_body)
    X_HR = handles.pose_sensor.GetOutputPort("X_HR").Eval(
        handles.pose_sensor.GetMyContextFromRoot(root))
    np.testing.assert_allclose(X_HR.GetAsMatrix4(),
                               X_WH.inverse().multiply(X_WR).GetAsMatrix4(), atol=1e-12)


def test_first_step_is_taken(short_walk):
    """The closed loop lifts the rear foot, swings it and lands it ahead: one leg exchange."""
    scenario, _, handles, root, logs = short_walk
    plant = handles.plant
    t = logs["gait_vector"].sample_times()
    gait = logs["gait_vector"].data().T
    state = logs["state"].data().T
    assert gait[-1, 3] >= 1, "no leg exchange in 1.2 s"
    k = int(np.flatnonzero(np.diff(gait[:, 3]) > 0)[0]) + 1
    scratch = plant.CreateDefaultContext()
    instance = handles.humanoid.model_instance

    def foot_x(k_sample, side):
        plant.SetPositionsAndVelocities(scratch, instance, state[k_sample])
        return plant.EvalBodyPoseInWorld(scratch, plant.GetBodyByName(f"{side}_foot")).translation()

    new_support = "left" if gait[k, 1] > 0.5 else "right"
    old_support = "right" if new_support == "left" else "left"
    assert new_support != scenario.gait.initial_support_side
    # It started 0.3 m behind the support foot (scenario stance) and lands ahead of it.
    stride = foot_x(k, new_support)[0] - foot_x(0, new_support)[0]
    assert stride > 0.25, f"the swing foot moved only {stride:.3f} m"
    assert foot_x(k, new_support)[0] > foot_x(k, old_support)[0]
    # The swing foot was in the air during the swing (ankle above its standing 0.07 m).
    heights = [foot_x(i, new_support)[2] for i in range(0, k, 10)]
    assert max(heights) > 0.085
    # The head stayed up.
    plant.SetPositionsAndVelocities(scratch, instance, state[-1])
    assert plant.EvalBodyPoseInWorld(scratch, plant.GetBodyByName("head")).translation()[2] > 1.2


def test_swing_sole_is_held_toward_its_pitch_in_the_air(short_steps_walk):
    """swing_ankle_level in the loop: during the first swing, once the foot is clearly in
    the air, the sole's world pitch is near -swing_ankle_level.toe_up_rad (the ankle damping alone
    would keep it at its lift-off angle, pitched with the knee). Checked on short_steps,
    whose slow swing stays within the term's torque limit; in high_gain's faster swing
    the term saturates and the sole pitches up to ~0.14 rad toe-up (docs/studies.md)."""
    scenario, _, handles, _, logs = short_steps_walk
    c = scenario.controller
    assert c.uses("swing_ankle_level") and c.swing_ankle_level.toe_up_rad > 0
    plant = handles.plant
    instance = handles.humanoid.model_instance
    scratch = plant.CreateDefaultContext()
    gait = logs["gait_vector"].data().T
    state = logs["state"].data().T
    swing = "left" if scenario.gait.initial_support_side == "right" else "right"
    first_exchange = int(np.flatnonzero(np.diff(gait[:, 3]) > 0)[0]) + 1
    pitches, knees = [], []
    for k in range(0, first_exchange, 5):
        plant.SetPositionsAndVelocities(scratch, instance, state[k])
        X_WF = plant.EvalBodyPoseInWorld(scratch, plant.GetBodyByName(f"{swing}_foot"))
        if X_WF.translation()[2] > 0.09:  # ankle 2 cm above its standing height
            R = X_WF.rotation().matrix()
            pitches.append(float(np.arctan2(R[0, 2], R[0, 0])))
            knees.append(plant.GetJointByName(f"{swing}_knee").get_angle(scratch))
    assert len(pitches) >= 10, "the swing foot was never clearly in the air"
    # The knee flexes by several tenths of a radian, the sole stays near its target.
    assert max(knees) > 0.3
    np.testing.assert_allclose(pitches, -c.swing_ankle_level.toe_up_rad, atol=0.05)


def test_feedforward_restarts_at_the_exchange(short_walk):
    """tau_t5 = A5 cos(2 pi (t - t1)/T) with t1 the logged exchange time (eq. 32)."""
    scenario, _, _, _, logs = short_walk
    c = scenario.controller
    t = logs["torque_terms"].sample_times()
    terms = logs["torque_terms"].data().T
    gait_t = logs["gait_vector"].sample_times()
    gait = logs["gait_vector"].data().T
    exchange = float(gait[np.flatnonzero(np.diff(gait[:, 3]) > 0)[0] + 1, 2])
    assert 0.3 < exchange < 1.2
    period = c.control_period_s
    after = (t > exchange + 2 * period) & (t < 1.2)
    before = (t > 0.05) & (t < exchange - 2 * period)
    for mask, t1 in ((before, 0.0), (after, exchange)):
        # ZOH: the torque at log time t was computed at the last 3 ms tick.
        tick = np.floor(t[mask] / period + 1e-9) * period
        expected = c.hip_feedforward_amplitude_nm * np.cos(2 * np.pi * (tick - t1) / c.feedforward_period_s)
        np.testing.assert_allclose(terms[mask, 1], expected, atol=0.25)
    # Right after the exchange the swing hip torque is back at its maximum.
    assert terms[after, 1][0] > 19.5
    assert gait_t[0] >= 0.0


def test_analysis_helpers():
    labels = ["VII", "VII", "I", "II", "IV", "VI", "VI'", "VII", "I", "II", "VI", "VI'", "VII", "I"]
    count = [0, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 3, 3]
    times = np.arange(len(labels)) * 0.1
    assert run_length(labels[:3], times[:3]) == [["VII", 0.0, 0.1], ["I", 0.2, 0.2]]
    sequences = step_sequences(labels, count)
    assert sequences == [PAPER_CYCLE_STEP, ("VII", "I", "II", "VI", "VI'")]
    assert cycle_fraction(sequences) == 0.5
    assert cycle_fraction(sequences, skip=1) == 0.0
    assert cycle_fraction(sequences, skip=5) is None
    # The looser measure: the cycle's states in order, other labels between them.
    rocking = ("VII", "I", "support_heel_only", "I", "II", "IV", "VI", "VI'")
    assert contains_in_order(rocking, PAPER_CYCLE_STEP)
    assert not contains_in_order(("VII", "I", "II", "VI", "IV", "VI'"), PAPER_CYCLE_STEP)
    assert not contains_in_order(("VII", "I", "II", "IV", "VI"), PAPER_CYCLE_STEP)
    assert cycle_subsequence_fraction(sequences + [rocking]) == pytest.approx(2 / 3)
    assert cycle_subsequence_fraction([rocking], skip=1) is None
    foot = {"left": np.linspace(0, 1.3, len(labels)), "right": np.zeros(len(labels))}
    support_left = np.array([1.0 if c % 2 else 0.0 for c in count])
    steps, lengths, speed, idx = step_metrics(times, count, support_left, foot,
                                              np.linspace(0, 1.3, len(labels)))
    assert steps == 3 and list(idx) == [1, 7, 12]
    np.testing.assert_allclose(lengths, [0.0 - foot["left"][1], foot["left"][12] - 0.0])
    assert speed == pytest.approx(0.1 / 0.1)


@pytest.mark.slow
def test_cli_writes_every_output(tmp_path):
    out = tmp_path / "walk"
    result = subprocess.run(
        [sys.executable, "-m", "diagrams.walk_cli", "--scenario", "paper_exact",
         "--duration", "0.3", "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in ("fell", "fell_at_s", "duration_s", "steps", "mean_step_length_m", "mean_speed_kmh",
                "state_sequence", "cycle_fraction", "wall_s", "realtime_factor"):
        assert key in summary
    assert summary["duration_s"] == pytest.approx(0.3)
    assert summary["scenario"] == "paper_exact" and not summary["failed"]
    for name in ("walk.npz", "neck_3d.png", "neck_views.png", "gait_timeline.png",
                 "head_error_torques.png", "walk.html"):
        assert (out / name).stat().st_size > 0, name
    data = np.load(out / "walk.npz")
    assert data["state"].shape[1] == 40 and data["actuation"].shape[1] == 17
    assert data["net_actuation"].shape == data["actuation"].shape
    assert "<html" in (out / "walk.html").read_text()[:2000].lower()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".walk.")]


def test_same_scenario_same_numbers():
    """Deterministic: two builds of the noisy-sensor variant give the same trajectory."""
    from diagrams.scenario import load_scenario_from_string

    text = ("pose_sensor: {sample_period_s: 0.003, latency_s: 0.006, position_noise_std_m: 0.002,"
            " angle_noise_std_rad: 0.002, drop_probability: 0.1, seed: 5}\n")
    finals = []
    for _ in range(2):
        diagram, handles = build_walking_diagram(load_scenario_from_string(text))
        simulator = Simulator(diagram)
        root = simulator.get_mutable_context()
        handles.set_initial_state(root)
        simulator.AdvanceTo(0.3)
        finals.append(handles.plant.GetPositionsAndVelocities(
            handles.plant.GetMyContextFromRoot(root)).copy())
    np.testing.assert_array_equal(finals[0], finals[1])
    assert np.abs(finals[0] - handles.initial_state).max() > 1e-3  # it moved


def _walk(name, duration_s):
    """summary.json of `vls-walk --scenario name --duration duration_s`."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "walk"
        result = subprocess.run(
            [sys.executable, "-m", "diagrams.walk_cli", "--scenario", name, "--duration",
             str(duration_s), "--out", str(out), "--quiet", "--no-html"],
            capture_output=True, text=True, timeout=300)
        summary = json.loads((out / "summary.json").read_text())
    return result.returncode, summary


@pytest.mark.slow
def test_paper_law_alone_falls_and_the_augmented_law_walks():
    """Two headline facts (README, docs/walking.md), as physics: eq. 30-33 alone falls
    within 2 s (the pelvis sinks below its threshold); high_gain (compensated, the
    default until 18 December 2026, without the monitor) walks 6 s without
    falling, forward, with steps within 15 % of the paper's 0.43 m (measured:
    0.32-0.42 m, mean 0.399 m, 2.25 km/h); short_steps, the default before it,
    without the swing-foot path, takes its 0.15 m steps."""
    code, paper = _walk("paper_exact", 3.0)
    assert code == 0 and paper["fell"] and paper["fell_at_s"] < 2.0, paper["fall_reason"]
    code, default = _walk("high_gain", 6.0)
    assert code == 0 and not default["fell"]
    assert default["steps"] >= 8
    steps = default["step_lengths_m"]
    assert min(steps) > 0.25 and abs(np.mean(steps) / 0.43 - 1.0) < 0.15
    assert abs(default["mean_speed_kmh"] / 2.15 - 1.0) < 0.15
    code, short = _walk("short_steps", 6.0)
    assert code == 0 and not short["fell"] and short["steps"] >= 10
    assert 0.10 < np.mean(short["step_lengths_m"][3:]) < 0.20


@pytest.mark.slow
@pytest.mark.parametrize("mode", [[], ["--sequential"]], ids=["interleaved", "sequential"])
def test_replayed_plant_inputs_reproduce_the_walk(mode):
    """bench_walk's "same walk" reference: the walking plant (add_walking_plant) fed
    the logged actuation and PD desired state from C++ sources ends exactly where the
    closed-loop walk ends, so the benchmark compares the diagram with the plant doing
    the same contact work; this also checks that a logger publishing at t logs what
    the plant's step at t reads. Interleaved (0.25 s turns: 0.25, 0.5, 0.6 s), each
    simulator covers the whole duration in its turns, and one per-turn ratio is
    printed per turn."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    result = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "bench_walk.py"), "--duration", "0.6", *mode],
        capture_output=True, text=True, timeout=300, cwd=root)
    assert result.returncode == 0, result.stderr
    for name in ("whole walking diagram", "plant alone standing", "plant alone, same walk"):
        assert re.search(name + r"\s*:\s*0\.600 s simulated", result.stdout), result.stdout
    match = re.search(r"plant alone, same walk\s*:\s*([\d.]+) s simulated.*final state off by (\S+)\)",
                      result.stdout)
    assert match, result.stdout
    assert float(match.group(2)) == 0.0
    assert "ratio plant same walk / whole diagram" in result.stdout
    turns = re.findall(r"per turn: median\s+[\d.]+, [\d.]+ \.\. [\d.]+ \((\d+) turns\)", result.stdout)
    assert turns == ([] if mode else ["3", "3"])


@pytest.mark.slow
def test_bench_walk_stages_replay_the_same_walk():
    """bench_walk --stages: each stage (the controller's update replayed with and without
    its inputs evaluated, then the gait-state update replayed too) walks the recorded walk
    bit for bit, the plant alone too, so that the differences of their times are what the
    replaced computations cost; the four costs add up to the whole diagram's ratio minus 1."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    result = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "bench_walk.py"), "--duration", "0.6", "--stages"],
        capture_output=True, text=True, timeout=300, cwd=root)
    assert result.returncode == 0, result.stderr
    stages = re.findall(r"^(.+?)\s*:\s+0\.600 s simulated in\s+[\d.]+ s wall,\s+([\d.]+) x the plant's time "
                        r"\(final state off by (\S+)\)$", result.stdout, flags=re.MULTILINE)
    assert [label for label, _, _ in stages] == [
        "walk (vls-walk's diagram)", "controller's update replayed, inputs evaluated",
        "controller's update replayed", "controller's and gait state's updates replayed",
        "plant alone, same walk"], result.stdout
    assert all(float(error) == 0.0 for _, _, error in stages), result.stdout
    assert float(stages[-1][1]) == 1.0
    costs = [float(c) for c in re.findall(r"^  the .+?\s+(-?[\d.]+)$", result.stdout, flags=re.MULTILINE)]
    assert len(costs) == 4, result.stdout
    assert sum(costs) == pytest.approx(float(stages[0][1]) - 1.0, abs=0.03)


def test_gait_parameters_reach_the_gait_state_system():
    from diagrams.scenario import load_scenario_from_string

    scenario = load_scenario_from_string(
        "gait: {exchange_load_share: 0.7, slip_speed_epsilon_mps: 0.02, min_normal_force_n: 7.0,\n"
        "       exchange_hold_updates: 2}\n")
    _, handles = build_walking_diagram(scenario)
    params = handles.gait_state.params
    assert (params.exchange_load_share, params.slip_speed_epsilon, params.min_normal_force,
            params.exchange_hold_updates) == (0.7, 0.02, 7.0, 2)


def test_lagged_contact_lets_the_landing_foot_slide():
    """The first touchdown (t ~ 0.68 s): with Drake's lagged approximation the
    friction of the impact step is bounded by the normal force before it (zero),
    so the landing foot slides flat on the ground (VI, as after the paper's
    normal-only impact); with SAP, friction acts during the impact and the foot
    sticks as it turns flat (no VI). Same walker, same first 0.8 s otherwise."""
    from systems.gait_state import STATE_CODES

    codes = {}
    for name in ("lagged_contact", "high_gain"):
        _, _, _, _, logs = _simulate(name, 0.8)
        codes[name] = set(np.round(logs["gait_vector"].data()[0]).astype(int))
    assert STATE_CODES["VI"] in codes["lagged_contact"]
    assert STATE_CODES["VI"] not in codes["high_gain"]
    # Both land on an edge first while the support pivots on its toe (IV).
    assert STATE_CODES["IV"] in codes["lagged_contact"]
    assert STATE_CODES["IV"] in codes["high_gain"]


def test_paper_contact_holds_vi_prime_before_the_exchange():
    """The first touchdown again: with lagged contact the landing foot stops sliding at
    the peak of the impact, already past the exchange share, so the default rule goes
    VI -> VII in one update; paper_contact (the same walker, exchange_hold_updates 1)
    reports VI' for at least one update first, so the step reads IV -> VI -> VI' -> VII
    as in the paper's cycle, and its first exchange comes one gait period later."""
    from systems.gait_state import STATE_BY_CODE

    sequence, t1 = {}, {}
    for name in ("paper_contact", "lagged_contact"):
        scenario, _, _, _, logs = _simulate(name, 0.8)
        gait = logs["gait_vector"].data().T
        labels = []
        for code, count in zip(np.round(gait[:, 0]).astype(int), np.round(gait[:, 3]).astype(int)):
            label = (STATE_BY_CODE[code], int(count))
            if not labels or labels[-1] != label:
                labels.append(label)
        sequence[name] = labels
        t1[name] = gait[np.flatnonzero(gait[:, 3] > 0.5)[0], 2]
    def around_first_exchange(labels):
        k = next(i for i, (_, count) in enumerate(labels) if count == 1)
        return [state for state, _ in labels[k - 3:k + 1]]
    assert around_first_exchange(sequence["paper_contact"]) == ["IV", "VI", "VI'", "VII"]
    assert around_first_exchange(sequence["lagged_contact"]) == ["III", "IV", "VI", "VII"]
    assert t1["paper_contact"] - t1["lagged_contact"] == pytest.approx(
        load_scenario("paper_contact").gait.period_s, abs=1e-9)
