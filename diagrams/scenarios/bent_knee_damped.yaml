# Exploratory (issue 14 items 1 and 4, docs/lift_walker.md "Ordering the
# waist by Kz on the centred walker (sweeps ko01-ko06)" and "The damped
# walker in the paper's band (sweeps db01-db19)"): bent_knee_centered with a
# horizontal damper at the camera point (controller.head_speed_damping),
# F_x = -b (v_Cx - v_ref) through J_h's x row, and the swing path lengthened
# from 0.75 s to 0.80 s. Every other value is bent_knee_centered's (head
# target 1.67 m, spring 120 N m/rad about 0.30 rad, Raibert speed gain
# 0.20 s about 0.597 m/s, Kz 1100).
# - head_speed_damping.damping_ns_per_m 200 N s/m: 15 s runs at Kz = 700 /
#   1100 / 1500 walk at b = 100, 200 and 400 (ko02, v_ref 0.597); 100 limps
#   at 700 (successive steps differ by 137 mm), 400 at 1100 (83 mm), 200 at
#   none (1-15 mm). The whole scan at 150 and 300 (15 s, ko05) and 180 / 220
#   at Kz 700 and 1500 (30 s, ko06) walk with the same order. At v_ref 0.45
#   (path 0.75 s) b = 100-300 does not remove the limp at 1100 (62-175 mm,
#   db03).
# - head_speed_damping.reference_speed_mps 0.35 m/s (was 0.597, the paper's
#   2.15 km/h): the damped walks settle 0.1-0.3 m/s above v_ref, so at 0.597
#   they walked 2.56-3.13 km/h with 0.48-0.57 m steps. At path 0.80 s and
#   Kz 1100 (15 s, db08, db10) v_ref = 0.30 / 0.35 / 0.40 / 0.45 walk in the
#   paper's band (0.420-0.483 m, 2.04-2.42 km/h, alternation 4-17 mm) and
#   0.50 leaves it (0.513 m, 2.60 km/h); 0.35 is inside that range, whose
#   lower edge was not reached.
# - swing_leg_planner.duration_s 0.80 s (bent_knee_centered's 0.75): with
#   the 0.75 s path a lower v_ref reaches the band but limps at Kz 1100
#   (v_ref 0.35-0.50: 48-103 mm, db01-db02), and tying the planner's own
#   reference speed to v_ref limps worse (133-409 mm, db05-db06); at v_ref
#   0.40 the path walks at 0.72 s (limping, 143 mm), 0.80 s (17 mm) and
#   0.85 s (10 mm, step 0.512 m: above the band) (db08, db11).
# At these values (30 s, db12-db17): all 7 of Kz = 700-1500 walk in the
# paper's band (0.433-0.473 m, 2.12-2.36 km/h), the waist rising at every
# step 0.793 -> 0.825 m; 155 s at 1100 is 211 steps; 0.5 and 2 ms plant steps
# walk the same to 6 mm; v_ref and the path +-10 % alone walk (the path's
# +-10 % leaves the band: 0.358 / 0.512 m). It limps at Kz 700, 950 and 967
# (68-112 mm). These were measured with the damper on the plant's head
# velocity; on its encoder measure (main, db20-db22) 700 / 900 / 1100 /
# 1500 walk 30 s in the band (0.425-0.466 m, 2.07-2.33 km/h), but Kz 950
# falls at 1.5 s and 967 limps 236 mm (15 s). Not the default walker.
base: bent_knee_centered
name: bent_knee_damped
description: "augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support-knee spring, a 0.8 s paced swing with a Raibert speed gain of 0.2 s, a 200 N s/m head speed damper about 0.35 m/s (exploratory)"
controller:
  head_speed_damping: {enabled: true, damping_ns_per_m: 200.0, reference_speed_mps: 0.35}
  swing_leg_planner: {duration_s: 0.80}
