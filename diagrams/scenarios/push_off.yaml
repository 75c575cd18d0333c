# The high gain walker with push-off, Kp = diag[20, 290, 1100]: the shipped
# scenarios' terms plus support_push_off (with the pivoting-ankle gravity
# term and the support knee free on its toe), and its own free values. Every
# step after the transient has the paper's toe pivot (II) and a
# weight-transfer exchange followed by VII (trailing toe sticking); it walks
# 30 s at 1 ms and 0.5 ms and at the three gains, but falls at 92 s in a
# 130 s run, so the default stays without push-off (README,
# docs/walking_study.md).
#   gravity_compensation  support-rooted chain gravity (not the swing leg;
#                         also on the pivoting support ankle)
#   posture_pd            Drake implicit joint PD: trunk, arms, neck held
#   trunk_upright         Drake implicit PD on the support hip: pelvis upright
#   exchange_filter       (off: measured to change nothing here)
#   ankle_within_sole     support ankle torque clipped to the sole's reach
#   swing_knee_pd         Drake implicit knee PD (kp 309, kd 10): support knee
#                         straight while its foot is flat (free on the toe);
#                         a swing foot that takes weight gets its knee extended
#   swing_foot_trajectory the swing hip's and knee's PD targets follow the
#                         inverse kinematics of a swing-foot path: from where
#                         the foot was at t1 to 0.185 m ahead of the pelvis
#                         (+ 0.04 s x (pelvis speed - 0.597 m/s)) in 0.469 s,
#                         5.7 cm clearance (foot placement)
#   support_push_off      10.4 N m of plantarflexion on the support ankle from
#                         0.6 of the swing path on (heel lift, toe push-off)
#   swing_ankle_level     the swing sole is held 0.013 rad toe-down (torque
#                         up to 72 N m) while the swing foot touches nothing
#                         (the law gives the swing ankle no torque)
# The desired head frame is re-placed at each leg exchange 0.069 m ahead of
# the new support foot and then advances at 0.641 m/s (rule
# "advancing_from_support_foot"), at 1.452 m; the pelvis is held 0.026 rad
# forward. The run starts in the step stance right after an exchange (right
# foot ahead = support, left behind), the body turning about the support
# ankle with the pelvis at 0.425 m/s (initial.velocity_rule
# "pivot_support_foot": the support foot at rest). These free values are
# sample s5_18 of the third study's last random search (docs/walking_study.md:
# criterion "walks 30 s at 1 ms", ranked by the distance to the paper's step
# length, speed and cycle plus the time spent off the paper's cycle, minus
# the share of steps with a toe pivot and a weight-transfer exchange; checked
# at 0.5 ms and at the three gains); they are not rounded, because the walk
# is sensitive to them.
name: push_off
description: "augmented VLS with push-off, Kp = diag[20, 290, 1100]"
controller:
  mode: augmented
  kp: [20.0, 290.0, 1100.0]
  hip_feedforward_amplitude_nm: 20.0
  waist_feedforward_amplitude_nm: 50.0
  feedforward_period_s: 1.85
  hip_feedforward_positive: flexion
  desired_head_rule: advancing_from_support_foot
  desired_head_lead_m: 0.069
  desired_head_speed_mps: 0.641
  desired_head_height_m: 1.452
  trunk_pitch_rad: 0.026
  gravity_compensation: true
  gravity_compensation_pivoting_ankle: true
  posture_pd: true
  trunk_upright: true
  exchange_filter: false
  ankle_within_sole: true
  swing_knee_pd: true
  knee_pd_kp: 308.817
  knee_pd_kd: 10.0
  support_knee_straight: true
  support_knee_straight_on_toe: false
  swing_knee_extend: true
  swing_knee_flexion_rad: 0.59
  swing_knee_duration_s: 0.593
  swing_knee_extend_at_mid_swing: true
  swing_knee_extend_reference: support_foot
  swing_knee_extend_ahead_m: 0.087
  swing_knee_extend_when_loaded: true
  swing_foot_trajectory: true
  swing_foot_duration_s: 0.469
  swing_foot_landing_ahead_m: 0.185
  swing_foot_speed_gain_s: 0.04
  swing_foot_clearance_m: 0.057
  support_push_off: true
  push_off_torque_nm: 10.417
  swing_push_off_phase: 0.599
  swing_ankle_level: true
  swing_foot_toe_up_rad: -0.013
  swing_ankle_max_nm: 71.549
initial:
  stance_half_angle_rad: -0.2
  forward_speed_mps: 0.425
  velocity_rule: pivot_support_foot
