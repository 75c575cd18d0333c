# The paper's high gain, Kp = diag[20, 290, 1100], with this project's added
# terms (each documented in systems/vls_controller.py and measured in the
# README): gravity compensation of the support-rooted chain (not the swing
# leg, not the pivoting ankle), Drake's implicit joint PD holding the upper
# body and arms at their initial angles, and the pelvis kept upright by
# Drake's implicit PD on the support hip.
name: high_gain
description: "augmented VLS, Kp = diag[20, 290, 1100]"
controller:
  mode: augmented
  kp: [20.0, 290.0, 1100.0]
  desired_head_rule: advancing
  desired_head_height_m: 1.46
  desired_head_speed_mps: 0.597
  gravity_compensation: true
  posture_pd: true
  trunk_upright: true
