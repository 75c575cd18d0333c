"""The exploratory bent_knee_centered scenario (docs/lift_walker.md, "Centring the paced walker").

bent_knee_paced (speed gain 0.04 s, swing path 0.70 s) falls when its path is
10 % longer (0.77 s: steps past 0.5 m, a fall at 5.7 s): the longer the
path, the farther the body travels before the foot lands, and almost nothing
in the landing point answers the speed. bent_knee_centered raises the
swing-leg planner's Raibert speed gain to 0.20 s and lengthens the path to
0.75 s, the middle of the range where that gain walks 30 s (0.666-0.85 s).
Measured for these tests (6 s walks): the scenario steps 0.41-0.46 m every
0.684-0.687 s with the support knee at 0.20 rad; with its path 10 % longer
(0.825 s) it steps 0.54-0.59 m and walks, and the same with
bent_knee_paced's speed gain (0.04 s) falls at 2.9 s (steps of 0.61 and
0.83 m, then the knee collapses).
"""

import numpy as np
import pytest

from diagrams.scenario import load_scenario, load_scenario_from_string
from diagrams.simulate import simulate_walk
from diagrams.sweep import support_knee_angle


def _exchange_periods(result, after_s: float) -> np.ndarray:
    t = np.asarray(result.data["t"])
    exchanges = np.round(np.asarray(result.data["gait_vector"])[:, 3]).astype(int)
    times = t[np.flatnonzero(np.diff(exchanges) > 0) + 1]
    return np.diff(times[times > after_s])


def test_only_the_swing_path_differs_from_bent_knee_paced():
    centered = load_scenario("bent_knee_centered").controller.swing_leg_planner
    paced = load_scenario("bent_knee_paced").controller.swing_leg_planner
    assert (centered.speed_gain_s, centered.duration_s) == (0.20, 0.75)
    assert (paced.speed_gain_s, paced.duration_s) == (0.04, 0.70)
    assert centered.landing_ahead_m == paced.landing_ahead_m
    assert centered.reference_speed_mps == paced.reference_speed_mps


@pytest.mark.slow
def test_walks_at_the_paper_step_with_the_knee_bent():
    result = simulate_walk(load_scenario("bent_knee_centered"), 6.0)
    assert not result.summary["fell"]
    periods = _exchange_periods(result, 2.0)
    assert len(periods) >= 4
    # The foot lands before the 0.75 s path ends (measured 0.684-0.687 s).
    assert np.all((periods > 0.62) & (periods < 0.75))
    # Steps near the paper's 0.43 m (0.41-0.46 m after the first), alike.
    lengths = np.asarray(result.summary["step_lengths_m"])[1:]
    assert np.all((lengths > 0.38) & (lengths < 0.48))
    assert np.ptp(lengths) < 0.06
    # The spring still bends the support knee (0.20 rad; straight without it: 0.03).
    t = np.asarray(result.data["t"])
    assert 0.15 < float(np.mean(support_knee_angle(result.data)[t > 2.0])) < 0.3


@pytest.mark.slow
def test_the_speed_gain_carries_a_ten_percent_longer_path():
    layer = "base: bent_knee_centered\ncontroller: {swing_leg_planner: {duration_s: 0.825%s}}\n"
    regulated = simulate_walk(load_scenario_from_string(layer % ""), 6.0)
    assert not regulated.summary["fell"]
    lengths = np.asarray(regulated.summary["step_lengths_m"])
    assert len(lengths) >= 6 and np.all((lengths > 0.45) & (lengths < 0.62))
    # bent_knee_paced's speed gain on the same path: the steps run away and it falls.
    unregulated = simulate_walk(load_scenario_from_string(layer % ", speed_gain_s: 0.04"), 6.0)
    assert unregulated.summary["fell"]
    assert unregulated.summary["fell_at_s"] < 4.0
    assert max(unregulated.summary["step_lengths_m"]) > 0.7


@pytest.mark.slow
def test_the_swing_knee_rules_under_the_planner_are_inert():
    # With the swing-leg planner on (no lift-off delay) and extend_when_loaded, the swing
    # knee's target is always written last by one of those two (the planner while the
    # swing foot is unloaded, extend_when_loaded while it is loaded): swing_extend,
    # extend_at_mid_swing and their values change nothing, bit for bit (docs/lift_walker.md,
    # "Parts and values of the centred walker": lw07, the same over 30 s).
    centered = simulate_walk(load_scenario("bent_knee_centered"), 2.5)
    changed = simulate_walk(load_scenario_from_string(
        "base: bent_knee_centered\n"
        "controller: {knee_pd: {swing_extend: false, extend_at_mid_swing: false,"
        " swing_flexion_rad: 0.3, swing_duration_s: 0.2, extend_ahead_m: 0.0}}\n"), 2.5)
    assert len(centered.summary["step_lengths_m"]) >= 2
    for name in ("t", "state", "net_actuation", "pd_desired_state", "gait_vector"):
        np.testing.assert_array_equal(np.asarray(centered.data[name]), np.asarray(changed.data[name]))
    # The rule that does write it: without extend_when_loaded the walk differs.
    loaded_rule_off = simulate_walk(load_scenario_from_string(
        "base: bent_knee_centered\ncontroller: {knee_pd: {extend_when_loaded: false}}\n"), 2.5)
    assert not np.array_equal(np.asarray(centered.data["state"]),
                              np.asarray(loaded_rule_off.data["state"]))
