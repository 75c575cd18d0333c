# Exploratory (issue 14, docs/lift_walker.md "Pacing the spring walker"):
# bent_knee_spring (no gravity compensation, the support knee free of the
# straight-knee PD, a 120 N m/rad spring about 0.30 rad on the support knee)
# paced to the paper's step and speed. bent_knee_spring's swing foot lands
# when its 0.456 s swing-foot path ends: a step every 0.45 s, 3.19 km/h. A
# slower swing path and head target bring it to the paper's cadence (0.43 m
# at 2.15 km/h is a step every 0.72 s). Sweeps m01-m07 (docs/lift_walker.md):
# - swing_leg_planner.duration_s 0.70 s: 30 s runs at Kz = 1100 (head target
#   1.64 m) walk for 0.68-0.74 s and fall at 0.63, 0.64, 0.66 and 0.77 s
#   (m03, m05): the middle of a narrow region (+-5 %, not +-10 %).
# - desired_head_speed_mps 0.50 m/s: m02's interior (10 s runs, 0.45-0.55 m/s
#   walk at 0.66-0.70 s); 0.45 and 0.55 walk 30 s (m03).
# - desired_head_height_m 1.67 m: 30 s runs at Kz = 1100 walk for 1.64-1.70 m
#   and fall at 1.61 m (m04, m06); at 1.67 m the paper's three gains
#   Kz = 900 / 950 / 1100 walk 30 s (m07; at 1.64 m 900 and 950 fall, m04).
# The spring (k = 120, theta_0 = 0.30), the speed gain 0.04 s and the landing
# point 0.196 m are bent_knee_spring's; at 1.64 m each of k, theta_0 and
# landing_ahead_m +-10 % walks 30 s (m03). Not the default walker.
base: bent_knee_spring
name: bent_knee_paced
description: "augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support-knee spring, paced swing (exploratory)"
controller:
  desired_head_height_m: 1.67
  desired_head_speed_mps: 0.50
  swing_leg_planner: {duration_s: 0.70}
