# Exploratory (issue 14 item 5, docs/lift_walker.md "The damped walker with a
# camera and pushes" and "The lean damped walker"): bent_knee_damped (the
# default walker) with a real camera, camera_60hz's camera values
# (camera_60hz is that camera over compensated): 17 ms frames (58.8 Hz, a
# whole number of the 1 ms plant steps), one frame (17 ms) late, 1 mm per
# head-frame axis of position noise and 2 mrad per axis of orientation
# noise (seeded), and the pose estimator between the camera and the
# controller (systems/pose_estimator.py). The head speed damper measures its
# speed from the joint encoders (controller.head_speed_damping,
# systems/controller_parts.py), so nothing of the plant's truth reaches the
# controller but through the camera, the encoders and the gait-state
# system's contacts (the support-rooted J_h itself is evaluated at the
# plant's configuration, as in every scenario).
# Measured at bent_knee_damped's values of 18 December 2026, without the
# push-off and with the pelvis upright (sweep l_cam, 60 s; docs/lift_walker.md
# "The leaner damped walker"): walks at the paper's three gains, Kz = 900 /
# 950 / 1100 (82 / 82 / 81 steps, 0.451 / 0.449 / 0.452 m, 2.23 / 2.22 /
# 2.22 km/h, alternation 4-6 mm), the walks without the camera to 2 mm.
base: bent_knee_damped
name: bent_knee_damped_camera
description: "bent_knee_damped with a 60 Hz camera (17 ms frames, 17 ms late, 1 mm / 2 mrad noise) and the pose estimator (exploratory)"
pose_sensor:
  sample_period_s: 0.017
  latency_s: 0.017
  position_noise_std_m: 0.001
  angle_noise_std_rad: 0.002
pose_estimator:
  enabled: true
