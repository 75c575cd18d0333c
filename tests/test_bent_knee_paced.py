"""The exploratory bent_knee_paced scenario (docs/lift_walker.md, "Pacing the spring walker").

bent_knee_spring steps every ~0.45 s: its swing foot lands when the
swing-foot path (0.456 s) ends, and it walks 48 % faster than the paper.
bent_knee_paced lengthens that path to 0.70 s and slows the head target: the
cadence follows the path (a step every ~0.68 s, the paper's 0.72 s), with the
support knee still bent by the spring and steps near the paper's 0.43 m.
One 6 s walk; the exchanges after the first 2 s.
"""

import numpy as np
import pytest

from diagrams.scenario import load_scenario
from diagrams.simulate import simulate_walk
from diagrams.sweep import support_knee_angle


@pytest.mark.slow
def test_the_cadence_follows_the_slower_swing_path_with_the_knee_bent():
    paced = load_scenario("bent_knee_paced")
    spring = load_scenario("bent_knee_spring")
    path_s = paced.controller.swing_leg_planner.duration_s
    assert path_s > 1.4 * spring.controller.swing_leg_planner.duration_s

    result = simulate_walk(paced, 6.0)
    assert not result.summary["fell"]
    t = np.asarray(result.data["t"])
    exchanges = np.round(np.asarray(result.data["gait_vector"])[:, 3]).astype(int)
    times = t[np.flatnonzero(np.diff(exchanges) > 0) + 1]
    periods = np.diff(times[times > 2.0])
    assert len(periods) >= 4
    # A step per swing path: within 10 % of its duration (0.45 s in bent_knee_spring).
    assert abs(np.median(periods) - path_s) < 0.1 * path_s
    # The spring's bend holds at this pace (0.30 rad rest angle).
    knee = support_knee_angle(result.data)
    assert 0.2 < float(np.mean(knee[t > 2.0])) < 0.45
    # Steps near the paper's 0.43 m, alike (no long-short limp).
    lengths = np.asarray(result.summary["step_lengths_m"])[-len(periods):]
    assert np.all((lengths > 0.35) & (lengths < 0.5))
    assert np.ptp(lengths) < 0.05


@pytest.mark.slow
def test_walks_past_the_start_with_the_real_camera_and_the_estimator():
    """camera_60hz's camera (17 ms frames, 17 ms late, 1 mm / 2 mrad noise) and the estimator.

    Before the pose sensor's start-up fix (docs/lift_walker.md, "A real camera on the paced
    walker") this fell at 2.57 s, and every sampled sensor at about 1.3 s, from a 1.7 kN m
    kick in the first 1 ms step; after it the walk is the continuous sensor's (60 s: 89
    steps of 0.46 m). 3.5 s here: past those falls, five exchanges.
    """
    from diagrams.scenario import load_scenario_from_string

    scenario = load_scenario_from_string(
        "base: bent_knee_paced\n"
        "pose_sensor: {sample_period_s: 0.017, latency_s: 0.017, position_noise_std_m: 0.001,"
        " angle_noise_std_rad: 0.002}\n"
        "pose_estimator: {enabled: true}\n")
    result = simulate_walk(scenario, 3.5)
    assert not result.summary["fell"]
    lengths = np.asarray(result.summary["step_lengths_m"])
    assert len(lengths) >= 4
    assert np.all((lengths[1:] > 0.35) & (lengths[1:] < 0.55))
