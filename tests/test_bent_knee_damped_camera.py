"""The exploratory bent_knee_damped_camera scenario (docs/lift_walker.md, "The damped walker
with a camera and pushes"): bent_knee_damped with camera_60hz's camera (17 ms frames, 17 ms
late, 1 mm / 2 mrad noise) and the pose estimator; the head speed damper measures from the
joint encoders (systems/controller_parts.py HeadSpeedDamping), held off the flat foot.
"""

import numpy as np
import pytest

from diagrams.scenario import load_scenario, scenario_as_dict
from diagrams.simulate import simulate_walk
from golden_scenarios import differences


def test_only_the_camera_differs_from_bent_knee_damped():
    camera = load_scenario("bent_knee_damped_camera")
    changed = {line.split(":")[0] for line in differences(
        scenario_as_dict(camera), scenario_as_dict(load_scenario("bent_knee_damped")))}
    assert changed == {"name", "description", "pose_sensor.sample_period_s",
                       "pose_sensor.latency_s", "pose_sensor.position_noise_std_m",
                       "pose_sensor.angle_noise_std_rad", "pose_estimator.enabled"}
    # camera_60hz's camera, value for value.
    reference = load_scenario("camera_60hz")
    assert scenario_as_dict(camera)["pose_sensor"] == scenario_as_dict(reference)["pose_sensor"]
    assert camera.pose_estimator == reference.pose_estimator


@pytest.mark.slow
def test_walks_past_the_start_with_the_camera_and_the_damper_on_the_encoders():
    """Measured: 60 s walks at Kz = 900 / 950 / 1100 (docs/lift_walker.md); 4 s here.

    The damper's speed is the controller's own state (``head_speed``): its value after
    the walk is what the encoders say, not the plant's world velocity of the head.
    """
    scenario = load_scenario("bent_knee_damped_camera")
    result = simulate_walk(scenario, 4.0)
    assert not result.summary["fell"]
    lengths = np.asarray(result.summary["step_lengths_m"])
    assert len(lengths) >= 4
    assert np.all((lengths[1:] > 0.35) & (lengths[1:] < 0.65))
    controller = result.handles.controller
    damper = controller.head_speed_damping
    assert damper is not None and damper.config.speed_filter_time_constant_s == 0.03
    speed = controller.head_speed(controller.GetMyContextFromRoot(result.root_context))
    assert 0.2 < speed < 1.5  # a walking speed [m/s]
