"""vls-stability: the Floquet method on maps known in closed form, and the walker's stride map.

The method (central differences of a batch map, eigenvalues) is checked on a
linear map, a nonlinear map with a known fixed point (second-order
convergence of the central difference), and the stroboscopic map of a damped
oscillator simulated in Drake (multipliers exp(lambda T)). The walker's map is
checked for what the section relies on: the gait-state memory and the
controller's exchange memory are reset at the exchange (so they are not
coordinates), a restored section state replays the walk bit for bit, and
writing the section coordinates back gives the same plant state (on the
default walker, bent_knee_damped since 18 December 2026). The long check on
the walker that was the default before, compensated (the multipliers against
a halved perturbation), is a study: docs/stability.md.
"""

import cmath
import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from diagrams.stability import (
    floquet_multipliers, floquet_multipliers_at_sizes, map_engine, map_serial,
    multiplier_change, multipliers_of)


def _batch_of(function, z_star):
    return lambda deltas: map_serial(lambda d: function(z_star + d), deltas)


def test_linear_map_multipliers_are_its_eigenvalues():
    rng = np.random.default_rng(3)
    # A real matrix with multipliers 0.9 e^{+-0.7i}, -0.5, 0.2, 1.3 (one unstable).
    blocks = np.zeros((5, 5))
    r, phi = 0.9, 0.7
    blocks[:2, :2] = r * np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    blocks[2, 2], blocks[3, 3], blocks[4, 4] = -0.5, 0.2, 1.3
    S = rng.normal(size=(5, 5))
    A = S @ blocks @ np.linalg.inv(S)
    b = rng.normal(size=5)
    z_star = np.linalg.solve(np.eye(5) - A, b)  # fixed point of z -> A z + b
    result = floquet_multipliers(_batch_of(lambda z: A @ z + b, z_star), 5, h=0.1)
    expected = [1.3, r * cmath.exp(1j * phi), r * cmath.exp(-1j * phi), -0.5, 0.2]
    np.testing.assert_allclose(result["multipliers"], expected, atol=1e-9)
    np.testing.assert_allclose(result["p_star"], z_star, atol=1e-12)
    assert result["failed_runs"] == []
    # Both sizes in one batch: the same multipliers (the map is linear), 2 x 11 runs.
    calls = []

    def batch(deltas):
        calls.append(len(deltas))
        return [A @ (z_star + d) + b for d in deltas]

    at_sizes = floquet_multipliers_at_sizes(batch, 5, [0.1, 0.05])
    assert calls == [22]
    assert multiplier_change(at_sizes[0]["multipliers"], at_sizes[1]["multipliers"]) < 1e-9
    np.testing.assert_allclose(at_sizes[1]["multipliers"], expected, atol=1e-9)


def test_nonlinear_map_central_differences_converge_at_second_order():
    # z -> A z + (z^T z) c + z^3: fixed point 0, Jacobian A there.
    A = np.array([[0.5, 0.4], [-0.3, 0.6]])
    c = np.array([1.0, -2.0])

    def step(z):
        return A @ z + (z @ z) * c + z ** 3

    exact = multipliers_of(A)
    errors = []
    for h in (0.02, 0.01):
        result = floquet_multipliers(_batch_of(step, np.zeros(2)), 2, h=h)
        errors.append(np.abs(result["multipliers"] - exact).max())
    # The even terms cancel in central differences; the cubic leaves h^2.
    assert errors[0] > 1e-6
    assert errors[1] == pytest.approx(errors[0] / 4, rel=0.05)


def _oscillator_stroboscopic(z):
    """One period T of x'' + 2 zeta w x' + w^2 x = 0 from (x, x') = z, simulated by Drake."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import LinearSystem

    w, zeta, T = 2 * math.pi, 0.1, 0.8
    A = np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])
    system = LinearSystem(A, np.zeros((2, 1)), np.eye(2), np.zeros((2, 1)))
    simulator = Simulator(system)
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    context = simulator.get_mutable_context()
    system.get_input_port().FixValue(context, [0.0])
    context.SetContinuousState(z)
    simulator.AdvanceTo(T)
    return context.get_continuous_state_vector().CopyToVector()


def test_damped_oscillator_stroboscopic_map_multipliers_are_exp_lambda_T():
    w, zeta, T = 2 * math.pi, 0.1, 0.8
    lam = -zeta * w + 1j * w * math.sqrt(1 - zeta * zeta)
    expected = sorted([cmath.exp(lam * T), cmath.exp(lam.conjugate() * T)], key=lambda v: -v.imag)
    result = floquet_multipliers(_batch_of(_oscillator_stroboscopic, np.zeros(2)), 2, h=1e-3)
    got = sorted(result["multipliers"], key=lambda v: -v.imag)
    np.testing.assert_allclose(got, expected, atol=1e-6)
    # |multiplier| = exp(-zeta w T) = 0.605: stable.
    assert abs(got[0]) == pytest.approx(math.exp(-zeta * w * T), abs=1e-6)


def test_failed_runs_give_no_multipliers():
    def batch(deltas):
        return [np.full(2, np.nan) if d[0] > 0 else np.zeros(2) for d in deltas]

    result = floquet_multipliers(batch, 2, h=0.1)
    assert result["multipliers"] is None and result["failed_runs"] == [1]


def test_multiplier_change_matches_sets_one_to_one():
    a = np.array([0.5 + 0.5j, 0.5 - 0.5j, -0.2])
    b = np.array([-0.21, 0.5 - 0.48j, 0.52 + 0.5j])
    assert multiplier_change(a, b) == pytest.approx(0.02)


def test_engine_mapper_keeps_the_order_and_refuses_holes():
    assert map_engine(math.sqrt, [4.0, 9.0, 16.0, 25.0], workers=2) == [2.0, 3.0, 4.0, 5.0]
    with pytest.raises(RuntimeError, match="stability task 1 failed: ValueError"):
        map_engine(math.sqrt, [4.0, -1.0], workers=1)


def test_gait_state_memory_is_reset_at_the_exchange():
    # Two memories that differ in everything but the support side and the
    # exchange count give the same memory after an exchange.
    from systems.gait_state import FootEvidence, GaitMemory, GaitStateParams, classify

    params = GaitStateParams(exchange_hold_updates=1)
    toe_only = FootEvidence(toe_contact=True, normal_force=200.0, toe_normal_force=200.0)
    flat_sticking = FootEvidence(heel_contact=True, toe_contact=True, normal_force=400.0,
                                 slip_speed=1e-4, heel_normal_force=200.0, toe_normal_force=200.0)
    evidence = {"right": toe_only, "left": flat_sticking}
    memories = [GaitMemory(support_side="right", t1=1.234, exchange_count=4, trailing=True,
                           swing_hold_updates=7),
                GaitMemory(support_side="right", t1=0.5, exchange_count=4, trailing=False,
                           swing_hold_updates=1)]
    outcomes = [classify(evidence, m, params, time=2.0015) for m in memories]
    (report_a, memory_a), (report_b, memory_b) = outcomes
    assert report_a.exchanged and report_b.exchanged
    assert memory_a == memory_b
    assert (memory_a.support_side, memory_a.t1, memory_a.exchange_count,
            memory_a.swing_hold_updates) == ("left", 2.0015, 5, 0)


@pytest.fixture(scope="module")
def walker_map():
    """The default walker's map, sectioned right at the closing exchange of stride 1."""
    from diagrams.scenario import load_scenario
    from diagrams.stability import WalkerStrideMap

    return WalkerStrideMap(load_scenario("default"), warmup_strides=1, section_delay_s=0.0)


def _controller_state(walker_map):
    controller = walker_map.handles.controller
    context = controller.GetMyContextFromRoot(walker_map.root)
    return [np.array(context.get_discrete_state(i).get_value())
            for i in range(context.num_discrete_state_groups())]


def test_walker_section_coordinates_round_trip_and_replay(walker_map):
    m = walker_map
    assert m.dimension == 39 and m.section.coordinates[0] == "support_foot_z"
    assert "base_x_x" not in m.section.coordinates
    m.root.SetTimeStateAndParametersFrom(m.snapshot)
    x0 = m.plant.GetPositionsAndVelocities(m.plant_context).copy()
    m.set_section_state(m.z_star)
    np.testing.assert_allclose(m.plant.GetPositionsAndVelocities(m.plant_context), x0,
                               atol=1e-12)
    # A perturbed coordinate is the one that changes, the support foot kept in place.
    delta = np.zeros(m.dimension)
    delta[m.section.coordinates.index("left_knee_q")] = 0.01
    delta[m.section.coordinates.index("support_foot_vx")] = 0.02
    m.root.SetTimeStateAndParametersFrom(m.snapshot)
    p_foot = m.plant.EvalBodyPoseInWorld(m.plant_context, m.foot).translation().copy()
    m.set_section_state(m.z_star + delta)
    np.testing.assert_allclose(m.section_state(), m.z_star + delta, atol=1e-12)
    np.testing.assert_allclose(
        m.plant.EvalBodyPoseInWorld(m.plant_context, m.foot).translation(), p_foot, atol=1e-12)
    # The unperturbed stride replays bit for bit, and it is a stride (the state moved on).
    first = m.run_from_section(np.zeros(m.dimension))
    t_first = m.root.get_time()
    decisions = m.last_run["decisions"]
    again = m.run_from_section(np.zeros(m.dimension))
    np.testing.assert_array_equal(first, again)
    assert m.last_run["decisions"] == decisions
    assert m.root.get_time() == t_first > m.section_time + 0.8
    assert m._report().support_side == m.support_side
    # The stride's decisions: the gait update, the exchange count, the support side, the toe
    # pivot and each foot's (heel, toe) contact flags, at every change; the stride's two
    # exchanges are among them, and the feet's contact flags change within it.
    count = m._report().exchange_count
    assert all(len(d) == 6 and d[0] == int(d[0]) for d in decisions)
    assert {count - 1, count} <= {d[1] for d in decisions}
    assert decisions[-1][1:4] == (count, m.support_side, False) or decisions[-1][3]
    assert len({d[4:] for d in decisions}) >= 3


def test_controller_exchange_memory_is_reset_before_use(walker_map):
    # At the section (just after the exchange update) the controller still holds the previous
    # step's exchange memory; whatever it holds, its first update re-places it.
    m = walker_map
    controller = m.handles.controller
    runs = []
    for garbage in (0.0, 0.137):
        m.root.SetTimeStateAndParametersFrom(m.snapshot)
        context = controller.GetMyMutableContextFromRoot(m.root)
        # The exchange memory: the desired head's x reference, the desired head
        # (x, z, pitch) and the swing foot's start x, all re-placed at an exchange.
        for group in (controller._head_x_reference_state, controller._desired_head_state,
                      controller._swing_start_x_state):
            memory = np.array(context.get_discrete_state(group).get_value()) + garbage
            context.get_mutable_discrete_state(group).SetFromVector(memory)
        from pydrake.systems.analysis import InitializeParams
        m.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        # Past the controller's first update after the exchange (2.5 ms later), before the next.
        m.simulator.AdvanceTo(m.section_time + 0.004)
        runs.append(_controller_state(m))
    for clean, dirty in zip(*runs):
        np.testing.assert_array_equal(clean, dirty)


def test_cli_refuses_bad_input_naming_it(tmp_path):
    def run(*args):
        return subprocess.run([sys.executable, "-m", "diagrams.stability_cli", *args],
                              capture_output=True, text=True)

    result = run("--scenario", "nope", "--out", str(tmp_path / "a"))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[0].startswith("error: unknown scenario 'nope'")
    result = run("--out", str(tmp_path / "a"), "--perturbation", "0")
    assert result.returncode == 2 and "--perturbation" in result.stderr
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    result = run("--out", str(foreign), "--force")
    assert result.returncode == 2 and "was not written by vls-drm" in result.stderr
    assert (foreign / "notes.txt").read_text() == "mine"
    assert not (tmp_path / "a").exists()


def test_stability_json_and_figure_from_a_known_map(tmp_path, monkeypatch):
    # The CLI's delay-section output on a stand-in stride map with known multipliers (the
    # walker's runs are the study's, docs/stability.md): keys, pairs, max modulus, halving.
    import diagrams.stability as stability
    import diagrams.stability_cli as cli

    A = np.diag(np.linspace(-0.5, 0.9, 39))
    A[0, 1], A[1, 0] = 0.3, -0.3  # a complex pair
    calls = {}

    def fake_clean_columns(scenario, *, section, size, min_size, halving, finished=None,
                           **kwargs):
        calls.update(section=section, size=size, min_size=min_size)
        records = [stability.decision_clean_column(lambda d: (A @ d, ()), i, 39, size=size,
                                                   min_size=min_size, reference=(),
                                                   halving=halving) for i in range(39)]
        return {"z_star": [0.0] * 39, "p_star": [0.0] * 39, "section_time_s": 12.3,
                "stride_end_s": 13.6, "section_delay_s": 0.15, "reference_decisions": [],
                "coordinates": [f"c{i}" for i in range(39)], "section": "stand-in",
                "records": records, "runs": 4 * 39}

    monkeypatch.setattr(stability, "walker_clean_columns", fake_clean_columns)
    out = tmp_path / "stab"
    args = cli._parse(["--out", str(out), "--section", "delay", "--halving",
                       "--perturbation", "0.02"])
    assert cli.run(args) == 0
    assert calls == {"section": "delay", "size": 0.02, "min_size": 1e-6}
    data = json.loads((out / "stability.json").read_text())
    multipliers = np.array([complex(re, im) for re, im in data["floquet_multipliers"]])
    np.testing.assert_allclose(np.sort_complex(multipliers), np.sort_complex(np.linalg.eigvals(A)),
                               atol=1e-9)
    assert data["floquet_max_abs"] == pytest.approx(0.9)
    assert data["stable"] is True and data["all_columns_clean"] is True
    assert data["perturbation_size"] == 0.02
    assert [c["h"] for c in data["columns"]] == [0.02] * 39
    assert all(c["half_h"] == 0.01 and c["change_at_half"] < 1e-12 for c in data["columns"])
    assert data["multiplier_change_at_half_perturbation"] < 1e-9
    assert data["section"]["definition"] == "stand-in"
    assert all(len(pair) == 2 for pair in data["floquet_multipliers"])
    assert (out / "multipliers.png").stat().st_size > 1000
    # --force replaces a folder it wrote.
    args = cli._parse(["--out", str(out), "--section", "delay", "--force"])
    assert cli.run(args) == 0
    assert "half_perturbation" not in json.loads((out / "stability.json").read_text())


# ------------------------------------------------ a section defined by the state
_HOPF = dict(mu=0.25, omega=2 * math.pi, b=1.0, lam=3.0, k=1.0)


def _hopf_system():
    """Hopf normal form (x, y) with a shear b r^2, and w' = -lam w + k x driven by it."""
    from pydrake.symbolic import Variable
    from pydrake.systems.primitives import SymbolicVectorSystem

    x, y, w = Variable("x"), Variable("y"), Variable("w")
    mu, omega, b, lam, k = (_HOPF[n] for n in ("mu", "omega", "b", "lam", "k"))
    r2 = x * x + y * y
    return SymbolicVectorSystem(
        state=[x, y, w],
        dynamics=[x * (mu - r2) - y * (omega + b * r2), y * (mu - r2) + x * (omega + b * r2),
                  -lam * w + k * x])


def _hopf_sampled_crossings(system, state, dt=1e-3):
    """From `state`, samples every dt (Drake's integrator in between): [z_s, z_e].

    The section is y = 0 crossed upward (g = y); z_s is its first crossing,
    interpolated between samples, z_e the next one (half a period later at
    least).
    """
    from pydrake.systems.analysis import Simulator

    from diagrams.stability import interpolated_crossing

    simulator = Simulator(system)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    context = simulator.get_mutable_context()
    context.SetContinuousState(state)
    crossings, before, j, t_start = [], np.array(state, dtype=float), 0, None
    while len(crossings) < 2 and j * dt < 4.0:
        j += 1
        simulator.AdvanceTo(j * dt)
        after = context.get_continuous_state_vector().CopyToVector()
        if before[1] < 0.0 <= after[1] and (t_start is None or j * dt > t_start + 0.5):
            crossings.append(interpolated_crossing(before[1], after[1], before, after)[1])
            t_start = j * dt
        before = after
    return np.concatenate(crossings)


@pytest.mark.parametrize("lead_samples", [1, 37])
def test_hopf_oscillator_section_multipliers_are_known(lead_samples):
    # The limit cycle r = sqrt(mu) has the radial multiplier exp(-2 mu T) and the
    # driven w the multiplier exp(-lam T), T = 2 pi / (omega + b mu); the section
    # y = 0 is crossed between samples 1 ms apart, the runs start `lead_samples`
    # samples before the crossing (off the section) in all three coordinates.
    from diagrams.stability import floquet_multipliers_on_section

    mu, omega, b, lam = (_HOPF[n] for n in ("mu", "omega", "b", "lam"))
    T = 2 * math.pi / (omega + b * mu)
    system = _hopf_system()
    # A state on the cycle, with w on its periodic orbit, lead_samples * 1 ms before y = 0.
    r0, theta = math.sqrt(mu), -(omega + b * mu) * (lead_samples - 0.4) * 1e-3
    k = _HOPF["k"]
    w0 = k * r0 * (lam * math.cos(theta) + (omega + b * mu) * math.sin(theta)) / (
        lam ** 2 + (omega + b * mu) ** 2)
    start = np.array([r0 * math.cos(theta), r0 * math.sin(theta), w0])
    batch = _batch_of(lambda s: _hopf_sampled_crossings(system, s), start)
    estimates = [floquet_multipliers_on_section(batch, 3, h, gradient=[0.0, 1.0, 0.0])
                 for h in (1e-3, 5e-4)]
    expected = [math.exp(-2 * mu * T), math.exp(-lam * T)]
    for estimate in estimates:
        assert estimate["multipliers"].shape == (2,)
        # Linear interpolation between 1 ms samples: 4e-4 here (2e-5 at 0.25 ms).
        np.testing.assert_allclose(estimate["multipliers"].real, expected, atol=1e-3)
        np.testing.assert_allclose(estimate["multipliers"].imag, 0.0, atol=1e-9)
        # The fixed point is a fixed point (on the cycle), and P depends on z_s alone.
        np.testing.assert_allclose(estimate["p_star"], estimate["z_start"], atol=1e-5)
        assert estimate["residual"] < 5e-3
    # The halving check of the issue: 5e-7 here.
    assert multiplier_change(estimates[0]["multipliers"], estimates[1]["multipliers"]) < 1e-5


def test_decision_clean_columns_step_inside_the_smooth_piece():
    # A map with a jump of 0.2 where a decision changes, 3e-4 from z* along
    # coordinate 0: central differences at 0.01 measure the jump / 2h; the
    # decision-clean column shrinks the step until no decision changes, and
    # gives the smooth piece's Jacobian (and the multipliers), at h and at h/2.
    from diagrams.stability import decision_clean_column, jacobian_from_columns

    A = np.array([[0.5, 0.4, 0.0], [-0.3, 0.6, 0.1], [0.0, 0.2, -0.4]])

    def run(delta):
        z = np.asarray(delta)
        decision = bool(z[0] > 3e-4)
        return A @ z + (z @ z) * np.array([1.0, -2.0, 0.5]) + 0.2 * decision, (decision,)

    reference = run(np.zeros(3))[1]
    records = [decision_clean_column(run, i, 3, size=0.01, min_size=1e-6, reference=reference,
                                     halving=True) for i in range(3)]
    assert [r["h"] for r in records] == [0.01 / 64, 0.01, 0.01]
    assert records[0]["tried"][0] == {"h": 0.01, "clean": False}
    assert all(r["clean"] and r["half"]["clean"] for r in records)
    for half in (False, True):
        J = jacobian_from_columns(records, 3, half=half)
        np.testing.assert_allclose(J, A, atol=1e-12)  # the even terms cancel exactly
    plain = floquet_multipliers(_batch_of(lambda z: run(z)[0], np.zeros(3)), 3, h=0.01)
    assert plain["jacobian"][0, 0] == pytest.approx(0.5 + 0.2 / 0.02)
    # No clean step above min_size: the column is kept and marked.
    stuck = decision_clean_column(run, 0, 3, size=0.01, min_size=1e-3, reference=reference)
    assert not stuck["clean"] and stuck["h"] == 0.01 / 4 and len(stuck["tried"]) == 2


def test_walker_event_section_lies_on_the_crossing_and_replays():
    # The event section of the default walker after one stride: z* is where base x -
    # right foot x crosses 0 upward (interpolated between the 1 ms samples), the runs
    # restart 30 ms before it from the walk's Context, and the unperturbed run
    # crosses at z* again, bit for bit, then closes the stride on the right leg.
    from diagrams.scenario import load_scenario
    from diagrams.stability import WalkerStrideMap

    m = WalkerStrideMap(load_scenario("default"), warmup_strides=1, section="event")
    assert m.section.kind == "event" and m.section.restart_lead_s == pytest.approx(0.03)
    assert m.section_time - 0.031 < m.restart_time < m.section_time - 0.029
    # g is linear in nothing, but its value at the interpolated point is second order.
    m.root.SetTimeStateAndParametersFrom(m.snapshot)
    m.set_section_state(m.z_star)
    assert abs(m.event_value()) < 1e-5
    # The gradient: g changes with the support foot's pitch and the support leg's angles only.
    names = m.section.coordinates
    moving = {names[i] for i in np.flatnonzero(np.abs(m.gradient) > 1e-9)}
    assert moving <= {"support_foot_pitch", "right_hip_q", "right_knee_q", "right_ankle_q"}
    assert "support_foot_pitch" in moving
    result = m.run_from_section(np.zeros(m.dimension))
    np.testing.assert_array_equal(result[:m.dimension], m.z_star)
    assert m.last_run["t_start"] == m.section_time
    assert m.last_run["t_end"] > m.section_time + 0.8
    assert [d[1:4] for d in m.last_run["decisions"]][-1] == (m._report().exchange_count, "right",
                                                            False)
    assert m._report().support_side == "right"
