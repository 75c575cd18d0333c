# Exploratory (issue 14 item 5, docs/lift_walker.md "The damped walker with a
# camera and pushes"): bent_knee_damped with a real camera, camera_60hz's
# layer over default: 17 ms frames (58.8 Hz, a whole number of the 1 ms
# plant steps), one frame (17 ms) late, 1 mm per head-frame axis of position
# noise and 2 mrad per axis of orientation noise (seeded), and the pose
# estimator between the camera and the controller (systems/pose_estimator.py).
# The head speed damper measures its speed from the joint encoders
# (controller.head_speed_damping, systems/controller_parts.py), so nothing of
# the plant's truth reaches the controller but through the camera, the
# encoders and the gait-state system's contacts (the support-rooted J_h
# itself is evaluated at the plant's configuration, as in every scenario).
# Measured at bent_knee_damped's values of now (v_ref 0.35 m/s, path 0.80 s;
# sweep lc_cam, 60 s, docs/lift_walker.md "The damped walker as merged"):
# walks at Kz = 900 and 1100 (81 steps each, 0.421 / 0.446 m, 2.05 / 2.19
# km/h, waist 0.814 / 0.812 m), the gait of bent_knee_damped without the
# camera; Kz = 950 falls at 5.8 s (without the camera at 1.5 s). At the
# damper's earlier values (0.597 m/s, 0.75 s; dc04) all three walked 60 s,
# 21-24 % faster than the paper.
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
