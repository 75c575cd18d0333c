"""The exploratory bent_knee_lean scenario (docs/lift_walker.md, "Parts and values of the centred walker").

bent_knee_centered with the push-off part off, the swing knee's two rules that
never have the last word switched off, and its values inherited from
high_gain rounded (sweeps lw00-lw13, lp01-...). Measured for these tests (6 s
walks): after a start whose second step is long (0.65 m), the scenario steps
0.40-0.42 m every 0.672-0.678 s with the support knee at 0.23 rad.
"""

import numpy as np
import pytest

from diagrams.scenario import load_scenario, load_scenario_from_string, scenario_as_dict
from diagrams.simulate import simulate_walk
from diagrams.sweep import support_knee_angle
from golden_scenarios import differences


def test_differs_from_bent_knee_centered_only_by_the_dropped_parts_and_rounded_values():
    lean = scenario_as_dict(load_scenario("bent_knee_lean"))
    centered = scenario_as_dict(load_scenario("bent_knee_centered"))
    changed = {line.split(":", 1)[0] for line in differences(lean, centered)}
    assert changed == {
        "name", "description", "controller.desired_head_lead_m",
        "controller.trunk_upright.pitch_rad", "controller.knee_pd.swing_extend",
        "controller.knee_pd.extend_at_mid_swing", "controller.swing_leg_planner.clearance_m",
        "controller.swing_leg_planner.landing_ahead_m", "controller.push_off.enabled",
        "controller.swing_ankle_level.toe_up_rad", "controller.swing_ankle_level.max_nm",
        "joint_pd.gains.knees.kp", "initial.forward_speed_mps"}
    scenario = load_scenario("bent_knee_lean")
    assert not scenario.controller.push_off.enabled
    assert scenario.controller.knee_pd.extend_when_loaded
    assert scenario.joint_pd.gains["knees"].kp == 300.0


@pytest.mark.slow
def test_walks_at_the_paper_step_with_the_knee_bent():
    result = simulate_walk(load_scenario("bent_knee_lean"), 6.0)
    assert not result.summary["fell"]
    t = np.asarray(result.data["t"])
    exchanges = np.round(np.asarray(result.data["gait_vector"])[:, 3]).astype(int)
    times = t[np.flatnonzero(np.diff(exchanges) > 0) + 1]
    periods = np.diff(times[times > 2.0])
    assert len(periods) >= 4
    # The foot lands before the 0.75 s path ends (measured 0.672-0.678 s).
    assert np.all((periods > 0.62) & (periods < 0.75))
    # After the start (its second step 0.65 m), steps near the paper's 0.43 m, alike.
    lengths = np.asarray(result.summary["step_lengths_m"])[3:]
    assert len(lengths) >= 4
    assert np.all((lengths > 0.38) & (lengths < 0.46))
    assert np.ptp(lengths) < 0.05
    # The spring still bends the support knee (0.23 rad).
    assert 0.15 < float(np.mean(support_knee_angle(result.data)[t > 2.0])) < 0.3


@pytest.mark.slow
def test_the_dropped_swing_knee_rules_are_inert():
    # With the swing-leg planner on and extend_when_loaded, the swing knee's target is
    # always written last by one of those two: swing_extend, extend_at_mid_swing and
    # their values change nothing, bit for bit (lw07: the same over 30 s).
    lean = simulate_walk(load_scenario("bent_knee_lean"), 2.5)
    restored = simulate_walk(load_scenario_from_string(
        "base: bent_knee_lean\n"
        "controller: {knee_pd: {swing_extend: true, extend_at_mid_swing: true,"
        " swing_flexion_rad: 0.3, swing_duration_s: 0.2, extend_ahead_m: 0.0}}\n"), 2.5)
    assert len(lean.summary["step_lengths_m"]) >= 2
    for name in ("t", "state", "net_actuation", "pd_desired_state", "gait_vector"):
        np.testing.assert_array_equal(np.asarray(lean.data[name]), np.asarray(restored.data[name]))
