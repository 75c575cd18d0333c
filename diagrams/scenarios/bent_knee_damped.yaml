# Exploratory (issue 14, docs/lift_walker.md: "The damped walker in the
# paper's band (sweeps db01-db19)", "The lean damped walker (sweeps s18)"
# and "The leaner damped walker (sweeps s19)"): bent_knee_centered with a
# horizontal damper at the camera point (controller.head_speed_damping:
# F_x = -b (v_Cx - v_ref) through J_h's x row, v_Cx from the joint
# encoders, low-passed 30 ms), the swing path lengthened, the head target
# raised, a bent-knee start, the values inherited from high_gain rounded,
# the push-off off and the pelvis upright. Kz 1100; every other value is
# bent_knee_centered's (spring 120 N m/rad about 0.30 rad, Raibert speed
# gain 0.20 s).
# - head_speed_damping b 200 N s/m about v_ref 0.35 m/s: without it the
#   waist is not ordered by Kz (ko01-ko06); at v_ref 0.597 (2.15 km/h) the
#   walk settles 0.1-0.3 m/s faster, out of the paper's band (db08-db10).
# - swing_leg_planner.duration_s 0.80 s (0.75): at 0.75 s a lower v_ref
#   limps at Kz 1100 (48-103 mm, db01-db02).
# - desired_head_height_m 1.75 m (1.67): at 1.67 m the walk limps in a
#   pocket of Kz 950-967 (87-98 mm, s18 lean_kz), at 1.70 m at Kz 900 (75
#   mm); at 1.75 m no Kz of 700-1500 limps more than 26 mm (s18 lean_h).
# - initial.knee_flexion_rad 0.3 rad (straight): start in the bent posture
#   the walker walks in (0.35-0.53 rad); from straight knees Kz 950 fell at
#   1.5 s, and the straight start's outcome flipped with +-2.5 % of the path
#   (s18 k950, kneestart).
# - knee_pd.swing_extend, extend_at_mid_swing off: under the swing-leg
#   planner they never write the swing knee's last target (inert,
#   tests/test_bent_knee_centered.py), so their three values are not free.
# - rounded: head lead 0.076 -> 0.08 m, landing 0.196 -> 0.20 m,
#   clearance 0.057 -> 0.06 m, the planner's reference speed 0.597 -> 0.60
#   m/s, swing sole level (toe_up 0) with its limit 90 N m, knee PD kp 300
#   N m/rad, start speed 0.45 m/s: each inside its +-10 % region (region30).
# - push_off off and the pelvis pitch 0 (upright; 0.026 rad): each can go
#   alone and the walk stays in the band (s18 n_ablate_1100); push_off and
#   knee_pd.extend_when_loaded stand in for each other (without both it
#   falls at Kz 900 / 950, s18 n_combo), so extend_when_loaded stays. Three
#   free values fewer (the push-off's torque and phase, the pitch).
# - every part left is needed somewhere (s19 m_ablate_*, c_kz): without the
#   damper, the spring or extend_when_loaded it falls at Kz 1100, without
#   swing_ankle_level it limps 40-111 mm, without sole_clip it falls at Kz
#   1500 (18.8 s).
# Measured at these values (30 s, s18 l_kz, l_cam, l_push, l_region, s19
# m_*; docs/lift_walker.md "The leaner damped walker"): Kz = 700-1500 (9
# values) walk in the paper's band, the waist 0.807 -> 0.824 m; the camera
# layer walks 60 s at Kz 900 / 950 / 1100; 15 N s pushes forward and back at
# four phases are survived; each of the 26 free values +-10 % alone walks
# 30 s, 24 of them +-25 % (head height -25 % and path +25 % fall). The default
# walker (default.yaml: this scenario with the DRM monitor) since 18
# December 2026. The bent-knee start leaves the rear sole 1.2 mm above the
# ground at t = 0 (thigh 0.38 m, shank 0.40 m: the two legs' heights differ
# once the knees bend); not corrected (it would change every walk above).
base: bent_knee_centered
name: bent_knee_damped
description: "augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support-knee spring, a 0.8 s paced swing with a Raibert speed gain of 0.2 s, a 200 N s/m head speed damper about 0.35 m/s, the head target at 1.75 m, no push-off (the default walker)"
controller:
  desired_head_lead_m: 0.08
  desired_head_height_m: 1.75
  trunk_upright: {pitch_rad: 0.0}
  knee_pd: {swing_extend: false, extend_at_mid_swing: false}
  head_speed_damping: {enabled: true, damping_ns_per_m: 200.0, reference_speed_mps: 0.35}
  swing_leg_planner: {duration_s: 0.80, landing_ahead_m: 0.20, clearance_m: 0.06, reference_speed_mps: 0.60}
  push_off: {enabled: false}
  swing_ankle_level: {toe_up_rad: 0.0, max_nm: 90.0}
joint_pd:
  gains:
    knees: {kp: 300.0, kd: 10.0}
initial:
  forward_speed_mps: 0.45
  knee_flexion_rad: 0.3
