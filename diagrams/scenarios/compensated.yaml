# The augmented walker that was the default until 18 December 2026, kept by
# name for comparison (issue 14 item 7): high_gain (high_gain.yaml, where its
# free values are explained) with the DRM monitor, i.e. the paper's law with
# full support-chain gravity compensation and the knee PD that holds the
# support knee straight. What each added part changes and its measured walks
# are in docs/walking.md; its gains (vls-gains --scenarios
# high_gain,middle_gain,low_gain) in docs/drm.md. The monitor only observes:
# the walk is high_gain's, bit for bit (tests/golden_walks.py).
base: high_gain
name: compensated
description: "augmented VLS, Kp = diag[20, 290, 1100], full support-chain gravity compensation and a straight support knee (the default until 18 December 2026)"
drm_monitor:
  enabled: true
