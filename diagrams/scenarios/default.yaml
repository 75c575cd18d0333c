# The default scenario (`make walk`, `vls-walk` without --scenario): the high gain.
# The paper's high gain, Kp = diag[20, 290, 1100], with this project's added
# terms, each behind its own switch and documented (reason, measurement) in
# systems/vls_controller.py; what each one changes is in the README:
#   gravity_compensation  support-rooted chain gravity (not the swing leg,
#                         not the pivoting ankle)
#   posture_pd            Drake implicit joint PD: trunk, arms, neck held
#   trunk_upright         Drake implicit PD on the support hip: pelvis upright
#   exchange_filter       (off: measured to change nothing here)
#   ankle_within_sole     support ankle torque clipped to the sole's reach
#   swing_knee_pd         Drake implicit knee PD: swing knee flexed for
#                         0.7 rad for 0.55 s after t1 (once unloaded), then
#                         extended;
#                         support knee straight
# The desired head frame is re-placed at each leg exchange just ahead of the
# new support foot (rule "ahead_of_support_foot", lead 0.07 m); the pelvis
# is held 0.08 rad forward. These choices and the knee timing came out of two
# small random searches over the free choices (see the README): the second
# kept only configurations that walk at plant steps 1 ms and 0.5 ms alike.
# The run starts in the step
# stance right after an exchange (right foot ahead = support, left behind),
# moving forward at 0.6 m/s.
name: default
description: "augmented VLS, Kp = diag[20, 290, 1100]"
controller:
  mode: augmented
  kp: [20.0, 290.0, 1100.0]
  hip_feedforward_amplitude_nm: 20.0
  waist_feedforward_amplitude_nm: 50.0
  feedforward_period_s: 1.85
  hip_feedforward_positive: flexion
  desired_head_rule: ahead_of_support_foot
  desired_head_lead_m: 0.07
  desired_head_height_m: 1.47
  trunk_pitch_rad: 0.08
  gravity_compensation: true
  posture_pd: true
  trunk_upright: true
  exchange_filter: false
  ankle_within_sole: true
  swing_knee_pd: true
  support_knee_straight: true
  swing_knee_extend: true
  swing_knee_flexion_rad: 0.7
  swing_knee_duration_s: 0.55
initial:
  stance_half_angle_rad: -0.2
  forward_speed_mps: 0.6
