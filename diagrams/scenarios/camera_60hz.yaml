# The old default walker (compensated.yaml: high_gain with the DRM monitor,
# the default until 18 December 2026) with a real camera: 60 Hz frames, one
# frame late, with noise, and the pose estimator between the camera and the
# controller (systems/pose_estimator.py, docs/pose_estimator.md). Its walks
# below are of that walker; the new default's camera layer is
# bent_knee_damped_camera.yaml. The frame period is 17 ms (58.8 Hz), a whole
# number of the 1 ms plant steps, so that every frame is captured at a plant
# step; the latency is one frame (17 ms). The
# noise is 1 mm per head-frame axis on the position and 2 mrad per axis on
# the orientation, seeded (the camera of issue 14 item 5). Measured
# (docs/pose_estimator.md): walks 60 s with the estimator (94 steps, 0.40 m,
# 2.3 km/h; 95 steps before the sensor's start-up fix of docs/lift_walker.md).
# Without it (pose_estimator.enabled: false) this noisy camera happened to
# walk too (seeds 0, 1, 2); the same camera without noise fell at 7.3 s
# before that fix and walks 20 s after it (on high_gain). The estimate's error
# against the plant's truth is the measure: 2 mm rms against the raw
# frame's 165 mm while the support foot is flat.
base: compensated
name: camera_60hz
description: "compensated (the default until 18 December 2026) with a 60 Hz camera (17 ms frames, 17 ms late, 1 mm / 2 mrad noise) and the pose estimator"
pose_sensor:
  sample_period_s: 0.017
  latency_s: 0.017
  position_noise_std_m: 0.001
  angle_noise_std_rad: 0.002
pose_estimator:
  enabled: true
