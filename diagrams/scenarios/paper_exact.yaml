# The paper's law and nothing else: tau = J_h^T Kp dpsi + tau_t5 + tau_w11
# (eq. 30-33), Kp = diag[20, 290, 1100] (the paper's high gain). Every added
# term is off (mode "paper" ignores the switches anyway). Straight knees, feet
# together, at rest. See /work/notes/walking.md for what it does (it falls).
name: paper_exact
description: "eq. 30-33 only, Kp = diag[20, 290, 1100], head target advancing at 2.15 km/h"
controller:
  mode: paper
  kp: [20.0, 290.0, 1100.0]
  desired_head_rule: advancing
  desired_head_height_m: 1.46
  desired_head_speed_mps: 0.597
