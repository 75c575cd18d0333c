"""The exploratory bent_knee_damped scenario (docs/lift_walker.md, "Ordering the waist
by Kz on the centred walker" and "The damped walker in the paper's band").

bent_knee_centered with the head speed damper (controller.head_speed_damping,
b = 200 N s/m about 0.35 m/s) and the swing path lengthened from 0.75 s to
0.80 s: over Kz = 700-1500 the waist rises with Kz, and at the paper's gain
the walk is in the paper's band (0.43 m, 2.15 km/h within 15 %).
Measured for these tests (6 s walks, means after the first 5 exchanges):
Kz = 700: waist 0.793 m, support knee 0.657 rad, steps 0.28-0.67 m (it limps
at the start: alternation 183 mm);
Kz = 1100: waist 0.813 m, knee 0.493 rad, mean step 0.441 m, 2.17 km/h,
steps 0.40-0.50 m;
Kz = 1500: waist 0.824 m, knee 0.382 rad, steps 0.429-0.443 m;
bent_knee_centered at 700: two backward steps at the start (-0.10, -0.15 m),
then steps of 0.20-0.80 m (it falls at 6.05 s).
"""

import numpy as np
import pytest

from diagrams.scenario import load_scenario, load_scenario_from_string, scenario_as_dict
from diagrams.simulate import simulate_walk
from diagrams.sweep import row_from_walk
from golden_scenarios import differences

# The paper's walk (0.43 m steps at 2.15 km/h), each within 15 %.
PAPER_STEP_BAND_M = (0.85 * 0.43, 1.15 * 0.43)
PAPER_SPEED_BAND_KMH = (0.85 * 2.15, 1.15 * 2.15)


def _walk(base: str, kz: float):
    scenario = load_scenario_from_string(
        f"base: {base}\ncontroller: {{kp: [20.0, 290.0, {kz}]}}\n")
    result = simulate_walk(scenario, 6.0)
    return result, row_from_walk(result.data, result.summary, drm=False)


def test_only_the_damper_and_the_swing_path_differ_from_bent_knee_centered():
    damped = scenario_as_dict(load_scenario("bent_knee_damped"))
    centered = scenario_as_dict(load_scenario("bent_knee_centered"))
    changed = {line.split(":")[0] for line in differences(damped, centered)}
    assert changed == {"name", "description", "controller.head_speed_damping.enabled",
                       "controller.head_speed_damping.damping_ns_per_m",
                       "controller.head_speed_damping.reference_speed_mps",
                       "controller.swing_leg_planner.duration_s"}
    controller = load_scenario("bent_knee_damped").controller
    damper = controller.head_speed_damping
    assert (damper.damping_ns_per_m, damper.reference_speed_mps) == (200.0, 0.35)
    assert controller.swing_leg_planner.duration_s == 0.80


@pytest.mark.slow
def test_the_waist_rises_with_kz_and_the_paper_gain_walks_in_the_paper_band():
    low, low_row = _walk("bent_knee_damped", 700.0)
    paper, paper_row = _walk("bent_knee_damped", 1100.0)
    high, high_row = _walk("bent_knee_damped", 1500.0)
    assert not (low.summary["fell"] or paper.summary["fell"] or high.summary["fell"])
    # The lift sets the support knee's bend: 0.27 rad straighter, 3.1 cm higher.
    assert low_row["mean_knee_flexion_rad"] - paper_row["mean_knee_flexion_rad"] > 0.1
    assert paper_row["mean_knee_flexion_rad"] - high_row["mean_knee_flexion_rad"] > 0.05
    assert high_row["mean_waist_height_m"] - low_row["mean_waist_height_m"] > 0.02
    # At the paper's gain (and above it) the step and the speed are the paper's.
    for row in (paper_row, high_row):
        assert PAPER_STEP_BAND_M[0] < row["mean_step_length_m"] < PAPER_STEP_BAND_M[1]
        assert PAPER_SPEED_BAND_KMH[0] < row["mean_speed_kmh"] < PAPER_SPEED_BAND_KMH[1]
    for result in (paper, high):
        lengths = np.asarray(result.summary["step_lengths_m"])
        assert len(lengths) >= 6 and np.all((lengths > 0.35) & (lengths < 0.55))
        assert np.ptp(lengths[1:]) < 0.1
    # Without the damper (and at the 0.75 s path) the lowest gain steps backward and limps.
    undamped, _ = _walk("bent_knee_centered", 700.0)
    lengths = np.asarray(undamped.summary["step_lengths_m"])
    assert lengths.min() < 0.0 and np.ptp(lengths) > 0.5
