# Exploratory (issue 14 item 2, docs/lift_walker.md "Parts and values of the
# centred walker (items 2 and 3, sweeps lw01-...)"): bent_knee_centered with
# one part fewer, two knee sub-rules fewer and its inherited values rounded;
# every other value is bent_knee_centered's. 30 s runs at Kz = 1100 (lw11):
# 44 steps, 0.423 m, 2.24 km/h, knee 0.191 rad, waist 0.835 m (centered:
# 43 steps, 0.419 m, 2.20 km/h, 0.190 rad, 0.835 m).
# - push_off off: centered without it walks 30 s (lw03: 0.421 m, 2.23 km/h,
#   knee 0.202 rad) and with it never reaches the paper's cycle either
#   (in-order cycle fraction 0 in both): its 12.605 N m and phase 0.63 go.
# - knee_pd swing_extend and extend_at_mid_swing off: while the swing-leg
#   planner drives the unloaded swing knee and extend_when_loaded the loaded
#   one, neither rule is ever the last to write the swing knee's target
#   (lw07: off, with swing_flexion_rad, swing_duration_s and extend_ahead_m
#   changed too, the 30 s walk is bit-identical), so those five values are
#   inert here. extend_when_loaded stays: without it this point falls at
#   3.8 s (lw13).
# - Rounded (lw11, all together): head lead 0.076 -> 0.08 m, pelvis pitch
#   0.026 -> 0.03 rad, swing clearance 0.057 -> 0.06 m, landing point
#   0.196 -> 0.20 m, swing sole toe_up -0.012 -> 0 (level), its torque limit
#   90.777 -> 90 N m, knee PD kp 308.817 -> 300 N m/rad, start speed
#   0.435 -> 0.45 m/s. +-10 % of each value alone: sweeps lp01-lp17 in the
#   section named above.
# Not the default walker.
base: bent_knee_centered
name: bent_knee_lean
description: "augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support-knee spring, paced swing with a Raibert speed gain of 0.2 s, no push-off, rounded values (exploratory)"
controller:
  desired_head_lead_m: 0.08
  trunk_upright: {pitch_rad: 0.03}
  knee_pd: {swing_extend: false, extend_at_mid_swing: false}
  swing_leg_planner: {clearance_m: 0.06, landing_ahead_m: 0.20}
  push_off: {enabled: false}
  swing_ankle_level: {toe_up_rad: 0.0, max_nm: 90.0}
joint_pd:
  gains:
    knees: {kp: 300.0, kd: 10.0}
initial: {forward_speed_mps: 0.45}
