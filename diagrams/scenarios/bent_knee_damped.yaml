# Exploratory (issue 14 item 1, docs/lift_walker.md "Ordering the waist by Kz
# on the centred walker (sweeps ko01-ko06)"): bent_knee_centered with a
# horizontal damper at the camera point (controller.head_speed_damping),
# F_x = -b (v_Cx - v_ref) through J_h's x row. Every other value is
# bent_knee_centered's (head target 1.67 m, spring 120 N m/rad about 0.30
# rad, Raibert speed gain 0.20 s, swing path 0.75 s, Kz 1100).
# - head_speed_damping.damping_ns_per_m 200 N s/m: 15 s runs at Kz = 700 /
#   1100 / 1500 walk at b = 100, 200 and 400 (ko02); 100 limps at 700
#   (successive steps differ by 137 mm), 400 at 1100 (83 mm), 200 at none
#   (1-15 mm). At 200 all of Kz = 700-1500 (7 values) walk 30 s and the
#   waist rises 0.781 -> 0.815 m from 700 to 1100 and stays within 1-3 mm
#   of that up to 1500 (0.817 m; ko03); without the damper 700 and 833 fall
#   and the waist falls 1.6 cm over 1100-1500 (the lead's scan). The whole
#   scan at 150 and 300 (15 s, ko05) and 180 / 220 at Kz 700 and 1500 (30 s,
#   ko06) walk with the same order (+2.8 to +4.0 cm from 700 to 1500).
# - head_speed_damping.reference_speed_mps 0.597 m/s: the paper's 2.15 km/h
#   (the part's default), not mapped.
# Not the default walker: it walks 2.6-3.1 km/h (20-45 % faster than the
# paper) with the support knee bent 0.40-0.69 rad.
base: bent_knee_centered
name: bent_knee_damped
description: "augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support-knee spring, paced swing with a Raibert speed gain of 0.2 s, a 200 N s/m head speed damper (exploratory)"
controller:
  head_speed_damping: {enabled: true, damping_ns_per_m: 200.0, reference_speed_mps: 0.597}
