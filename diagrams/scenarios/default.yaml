# The default scenario (`make walk`, `vls-walk` without --scenario): the
# head-lift walker of issue 14, bent_knee_damped (bent_knee_damped.yaml, where
# its parts and values are explained; its numbers are in docs/lift_walker.md,
# last section): no gravity compensation, the support knee bent, the waist
# height ordered by the lifting gain Kz; with the DRM monitor. The monitor
# (systems/drm_monitor.py) observes the walk every 3 ms, so that
# out/walk/walk.html shows the DRM ellipsoids at the joints (paper Fig. 13).
# It only observes: the walk is bent_knee_damped's. The default until
# 18 December 2026 (high_gain with the monitor: gravity compensation and a
# straight support knee) is compensated.yaml.
base: bent_knee_damped
name: default
description: "the head-lift walker (bent_knee_damped): augmented VLS, Kp = diag[20, 290, 1100], no gravity compensation, a bent support knee, the head target at 1.75 m"
drm_monitor:
  enabled: true
