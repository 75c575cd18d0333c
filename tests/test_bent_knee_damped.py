"""The exploratory bent_knee_damped scenario (docs/lift_walker.md, "Ordering the waist
by Kz on the centred walker").

bent_knee_centered with the head speed damper (controller.head_speed_damping,
b = 200 N s/m about 0.597 m/s): over Kz = 700-1500 all 7 gains of the scan
walk 30 s and the waist rises with Kz (0.781 -> 0.817 m), where
bent_knee_centered falls at 700 and 833 and its waist falls again above 1100.
Measured for these tests (6 s walks, means after the first 5 exchanges):
Kz = 700: waist 0.784 m, support knee 0.674 rad, steps 0.49-0.60 m;
Kz = 1500: waist 0.818 m, knee 0.402 rad, steps 0.47-0.53 m;
bent_knee_centered at 700: two backward steps at the start (-0.10, -0.15 m),
then steps of 0.20-0.80 m (it falls at 6.05 s).
"""

import numpy as np
import pytest

from diagrams.scenario import load_scenario, load_scenario_from_string, scenario_as_dict
from diagrams.simulate import simulate_walk
from diagrams.sweep import row_from_walk
from golden_scenarios import differences


def _walk(base: str, kz: float):
    scenario = load_scenario_from_string(
        f"base: {base}\ncontroller: {{kp: [20.0, 290.0, {kz}]}}\n")
    result = simulate_walk(scenario, 6.0)
    return result, row_from_walk(result.data, result.summary, drm=False)


def test_only_the_damper_differs_from_bent_knee_centered():
    damped = scenario_as_dict(load_scenario("bent_knee_damped"))
    centered = scenario_as_dict(load_scenario("bent_knee_centered"))
    changed = {line.split(":")[0] for line in differences(damped, centered)}
    assert changed == {"name", "description", "controller.head_speed_damping.enabled",
                       "controller.head_speed_damping.damping_ns_per_m"}
    damper = load_scenario("bent_knee_damped").controller.head_speed_damping
    assert (damper.damping_ns_per_m, damper.reference_speed_mps) == (200.0, 0.597)


@pytest.mark.slow
def test_the_waist_rises_with_kz_and_the_lowest_gain_walks_evenly():
    low, low_row = _walk("bent_knee_damped", 700.0)
    high, high_row = _walk("bent_knee_damped", 1500.0)
    assert not low.summary["fell"] and not high.summary["fell"]
    # The lift sets the support knee's bend: 0.27 rad straighter, 3.4 cm higher.
    assert low_row["mean_knee_flexion_rad"] - high_row["mean_knee_flexion_rad"] > 0.2
    assert high_row["mean_waist_height_m"] - low_row["mean_waist_height_m"] > 0.02
    for result in (low, high):
        lengths = np.asarray(result.summary["step_lengths_m"])
        assert len(lengths) >= 6 and np.all((lengths > 0.4) & (lengths < 0.65))
        assert np.ptp(lengths) < 0.15
    # Without the damper the lowest gain steps backward and limps.
    undamped, _ = _walk("bent_knee_centered", 700.0)
    lengths = np.asarray(undamped.summary["step_lengths_m"])
    assert lengths.min() < 0.0 and np.ptp(lengths) > 0.5
