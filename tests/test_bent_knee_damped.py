"""The exploratory bent_knee_damped scenario (docs/lift_walker.md, "Ordering the waist
by Kz on the centred walker", "The damped walker in the paper's band", "The lean damped
walker" and "The leaner damped walker").

bent_knee_centered with the head speed damper (controller.head_speed_damping,
b = 200 N s/m about 0.35 m/s), the swing path lengthened from 0.75 s to
0.80 s, the head target raised from 1.67 m to 1.75 m, a bent-knee start
(0.3 rad), the two swing-knee rules the planner overrides switched off, the
values inherited from high_gain rounded, the push-off off and the pelvis
upright: over Kz = 700-1500 the waist rises with Kz, and at the paper's
gains the walk is in the paper's band (0.43 m, 2.15 km/h within 15 %)
without a limp.
Measured for these tests (6 s walks, means after the first 5 exchanges; the
same to the digit on Drake 1.51.1 and 1.58.0):
Kz = 700: waist 0.805 m, support knee 0.574 rad, steps 0.39-0.54 m (it limps);
Kz = 950: waist 0.812 m, knee 0.497 rad, mean step 0.448 m, 2.23 km/h,
steps 0.443-0.452 m;
Kz = 1100: waist 0.817 m, knee 0.440 rad, mean step 0.449 m, 2.21 km/h,
steps 0.436-0.459 m;
Kz = 1500: waist 0.823 m, knee 0.357 rad, steps 0.424-0.449 m;
bent_knee_centered at 700: two backward steps at the start (-0.10, -0.15 m),
then steps of 0.20-0.80 m.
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


def test_the_walker_differs_from_bent_knee_centered_by_its_damper_path_head_target_start_roundings_and_two_parts_less():
    damped = scenario_as_dict(load_scenario("bent_knee_damped"))
    centered = scenario_as_dict(load_scenario("bent_knee_centered"))
    changed = {line.split(":")[0] for line in differences(damped, centered)}
    assert changed == {
        "name", "description",
        # The damper, the path, the head target and the start.
        "controller.head_speed_damping.enabled",
        "controller.head_speed_damping.damping_ns_per_m",
        "controller.head_speed_damping.reference_speed_mps",
        "controller.swing_leg_planner.duration_s",
        "controller.desired_head_height_m",
        "initial.knee_flexion_rad",
        # The two swing-knee rules the planner overrides (inert, switched off).
        "controller.knee_pd.swing_extend", "controller.knee_pd.extend_at_mid_swing",
        # high_gain's values, rounded.
        "controller.desired_head_lead_m",
        "controller.swing_leg_planner.landing_ahead_m",
        "controller.swing_leg_planner.clearance_m",
        "controller.swing_leg_planner.reference_speed_mps",
        "controller.swing_ankle_level.toe_up_rad",
        "controller.swing_ankle_level.max_nm", "joint_pd.gains.knees.kp",
        "initial.forward_speed_mps",
        # Two parts' values gone: no push-off, the pelvis held upright.
        "controller.push_off.enabled", "controller.trunk_upright.pitch_rad"}
    controller = load_scenario("bent_knee_damped").controller
    damper = controller.head_speed_damping
    assert (damper.damping_ns_per_m, damper.reference_speed_mps) == (200.0, 0.35)
    assert controller.swing_leg_planner.duration_s == 0.80
    assert controller.desired_head_height_m == 1.75
    assert not controller.push_off.enabled and controller.trunk_upright.pitch_rad == 0.0
    # push_off's stand-in stays (without both the walker falls at Kz 900 / 950).
    assert controller.knee_pd.extend_when_loaded


def _significant_figures(value: float) -> int:
    """How many significant decimal figures a value needs (0 for 0)."""
    if value == 0.0:
        return 0
    for figures in range(1, 16):
        if float(f"{value:.{figures}g}") == value:
            return figures
    return 16


def _rounded(value: float) -> bool:
    """Two significant figures, or three of which the last is a 5 (1.75, 0.035)."""
    figures = _significant_figures(value)
    return figures <= 2 or (figures == 3 and f"{abs(value):.2e}"[3] == "5")


def test_every_free_value_of_the_walker_is_rounded():
    """The walk resolves none of them finer (docs/lift_walker.md, the +-10 % region)."""
    scenario = load_scenario("bent_knee_damped")
    c = scenario.controller
    gains = scenario.joint_pd.gains
    free = {
        "desired_head_lead_m": c.desired_head_lead_m,
        "desired_head_speed_mps": c.desired_head_speed_mps,
        "desired_head_height_m": c.desired_head_height_m,
        "sole_clip.fraction": c.sole_clip.fraction,
        "knee_pd.unload_fraction": c.knee_pd.unload_fraction,
        "swing_leg_planner.duration_s": c.swing_leg_planner.duration_s,
        "swing_leg_planner.landing_ahead_m": c.swing_leg_planner.landing_ahead_m,
        "swing_leg_planner.speed_gain_s": c.swing_leg_planner.speed_gain_s,
        "swing_leg_planner.clearance_m": c.swing_leg_planner.clearance_m,
        "swing_leg_planner.reference_speed_mps": c.swing_leg_planner.reference_speed_mps,
        "swing_ankle_level.kp": c.swing_ankle_level.kp,
        "swing_ankle_level.max_nm": c.swing_ankle_level.max_nm,
        "support_knee_spring.stiffness_nm_per_rad": c.support_knee_spring.stiffness_nm_per_rad,
        "support_knee_spring.flexion_rad": c.support_knee_spring.flexion_rad,
        "head_speed_damping.damping_ns_per_m": c.head_speed_damping.damping_ns_per_m,
        "head_speed_damping.reference_speed_mps": c.head_speed_damping.reference_speed_mps,
        "head_speed_damping.speed_filter_time_constant_s":
            c.head_speed_damping.speed_filter_time_constant_s,
        "initial.stance_half_angle_rad": scenario.initial.stance_half_angle_rad,
        "initial.forward_speed_mps": scenario.initial.forward_speed_mps,
        "initial.knee_flexion_rad": scenario.initial.knee_flexion_rad,
    }
    for group in ("posture", "hips", "knees"):
        free[f"joint_pd.gains.{group}.kp"] = gains[group].kp
        free[f"joint_pd.gains.{group}.kd"] = gains[group].kd
    assert len(free) == 26  # the region's values (docs/lift_walker.md, l_region)
    assert {key: value for key, value in free.items() if not _rounded(value)} == {}
    assert _rounded(1.75) and _rounded(0.035) and _rounded(300.0) and _rounded(0.0)
    # high_gain's own values are not all rounded: the check can fail.
    high_gain = load_scenario("high_gain")
    assert not _rounded(high_gain.joint_pd.gains["knees"].kp)  # 308.817
    assert not _rounded(high_gain.controller.swing_ankle_level.max_nm)  # 90.777
    assert not _rounded(1.76) and not _rounded(0.597)


@pytest.mark.slow
def test_the_waist_rises_with_kz_and_the_paper_gains_walk_in_the_paper_band():
    walks = {kz: _walk("bent_knee_damped", kz) for kz in (700.0, 950.0, 1100.0, 1500.0)}
    assert not any(result.summary["fell"] for result, _ in walks.values())
    rows = {kz: row for kz, (_, row) in walks.items()}
    # The lift sets the support knee's bend: straighter and higher at every gain.
    waists = [rows[kz]["mean_waist_height_m"] for kz in sorted(rows)]
    knees = [rows[kz]["mean_knee_flexion_rad"] for kz in sorted(rows)]
    assert np.all(np.diff(waists) > 0) and np.all(np.diff(knees) < 0)
    assert rows[1500.0]["mean_waist_height_m"] - rows[700.0]["mean_waist_height_m"] > 0.01
    assert rows[700.0]["mean_knee_flexion_rad"] - rows[1100.0]["mean_knee_flexion_rad"] > 0.08
    assert rows[1100.0]["mean_knee_flexion_rad"] - rows[1500.0]["mean_knee_flexion_rad"] > 0.05
    # At the paper's gains (950 and 1100) and above, the paper's step and speed, no limp.
    for kz in (950.0, 1100.0, 1500.0):
        assert PAPER_STEP_BAND_M[0] < rows[kz]["mean_step_length_m"] < PAPER_STEP_BAND_M[1]
        assert PAPER_SPEED_BAND_KMH[0] < rows[kz]["mean_speed_kmh"] < PAPER_SPEED_BAND_KMH[1]
        lengths = np.asarray(walks[kz][0].summary["step_lengths_m"])
        assert len(lengths) >= 6 and np.all((lengths > 0.4) & (lengths < 0.5))
        assert np.ptp(lengths[1:]) < 0.05
    # Without the damper, the path, the head target and the bent start (bent_knee_centered),
    # the lowest gain steps backward and limps.
    undamped, _ = _walk("bent_knee_centered", 700.0)
    lengths = np.asarray(undamped.summary["step_lengths_m"])
    assert lengths.min() < 0.0 and np.ptp(lengths) > 0.5
