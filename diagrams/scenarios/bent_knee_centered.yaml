# Exploratory (issue 14 item 3, docs/lift_walker.md "Centring the paced walker
# in its region (sweeps sr01-sr13)"): bent_knee_paced with the swing-leg
# planner's Raibert speed gain raised from 0.04 s to 0.20 s and its path
# lengthened from 0.70 s to 0.75 s; every other value is bent_knee_paced's.
# - swing_leg_planner.speed_gain_s 0.20 s (the landing point moves 0.20 m
#   ahead per m/s of pelvis speed above 0.597 m/s; a linear inverted
#   pendulum of the waist's height would use about 1/omega = 0.29 s): with
#   0.04 s a longer path runs away (bent_knee_paced at 0.77 s: steps past
#   0.5 m, falls at 5.7 s, sr01); with 0.1-0.3 s the 0.77 s path walks 30 s,
#   0.4 s falls at 23 s (sr02).
# - swing_leg_planner.duration_s 0.75 s: at speed gain 0.20 s, 30 s runs
#   walk for 0.666-0.85 s and fall at 0.89 s (sr05); 0.75 s is that range's
#   geometric middle (sqrt(0.666 x 0.85) = 0.752), so +-10 % (0.675, 0.825)
#   lies inside it.
# Not the default walker.
base: bent_knee_paced
name: bent_knee_centered
description: "augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support-knee spring, paced swing with a Raibert speed gain of 0.2 s (exploratory)"
controller:
  swing_leg_planner: {duration_s: 0.75, speed_gain_s: 0.20}
