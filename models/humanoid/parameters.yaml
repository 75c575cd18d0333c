# Parameter table of the 18-DOF humanoid of Kobayashi, Minami, Yanou, Maeba,
# "Dynamic Reconfiguration Capability of Bipedal Walking Based on
# Visual-Lifting Stabilization" (c. 2012).
#
# `table1` is the paper's Table 1, copied exactly. Everything else is a choice
# this project makes where the paper is silent; README.md gives the reason for
# every number. `python -m models.humanoid.generate` turns this file into
# humanoid.urdf (the committed file must equal the generator output; a test
# checks it).
#
# Units: m, kg, N*m*s/rad, rad, N*m, N/m, s.

# --- Table 1 (paper): link length l [m], mass m [kg], joint viscous friction
# d [N*m*s/rad]. Arms and legs appear twice in the body.
table1:
  head:        {length: 0.24, mass: 4.5,  damping: 0.5}
  upper_body:  {length: 0.41, mass: 21.5, damping: 10.0}
  middle_body: {length: 0.10, mass: 2.0,  damping: 10.0}
  lower_body:  {length: 0.10, mass: 2.0,  damping: 10.0}
  upper_arm:   {length: 0.31, mass: 2.3,  damping: 0.03}
  lower_arm:   {length: 0.24, mass: 1.4,  damping: 1.0}
  hand:        {length: 0.18, mass: 0.4,  damping: 2.0}
  waist:       {length: 0.27, mass: 2.0,  damping: 10.0}
  upper_leg:   {length: 0.38, mass: 7.3,  damping: 10.0}
  lower_leg:   {length: 0.40, mass: 3.4,  damping: 10.0}
  foot:        {length: 0.07, mass: 1.1,  damping: 10.0}

# Table 1 "Total" row; the generator checks the table against it.
totals: {mass: 63.8, height: 1.70}

# --- Chosen: the solid each link's mass is spread over (uniform density).
# It gives the rotational inertia and the visual shape. The solid's long
# dimension is the Table 1 length (foot: height = ankle height; waist:
# lateral width = hip width; head: sphere diameter).
#   cylinder: radius
#   box: depth (x, forward) and width (y, lateral), or depth and height for
#        the waist (its width is the Table 1 length)
#   sphere: radius = length / 2
solids:
  head:        {shape: sphere}
  upper_body:  {shape: box, depth: 0.20, width: 0.34}
  middle_body: {shape: box, depth: 0.18, width: 0.28}
  lower_body:  {shape: box, depth: 0.18, width: 0.28}
  upper_arm:   {shape: cylinder, radius: 0.045}
  lower_arm:   {shape: cylinder, radius: 0.035}
  hand:        {shape: box, depth: 0.08, width: 0.03}
  waist:       {shape: box, depth: 0.16, height: 0.10}
  upper_leg:   {shape: cylinder, radius: 0.075}
  lower_leg:   {shape: cylinder, radius: 0.05}

# --- Chosen: the foot. The sole is a box from heel_x to toe_x (foot frame,
# origin on the ankle axis, x forward), Table 1's 0.07 m high, sole_width wide.
foot:
  heel_x: -0.06                 # heel edge behind the ankle axis [m]
  toe_x: 0.18                   # toe edge (the toe pivot line) ahead of it [m]
  sole_width: 0.09              # [m]
  contact_sphere_radius: 0.01   # 4 spheres per foot, bottoms on the sole [m]

# --- Chosen: where the arms hang from the upper body.
shoulder:
  half_width: 0.19   # lateral offset of each shoulder joint from the midline [m]
  drop: 0.07         # shoulder joint height below the neck [m]

# --- Contact with the ground (paper: f_t = 0.7 f_nz).
contact:
  friction: 0.7                    # Coulomb, static = dynamic (paper)
  point_contact_stiffness: 1.0e+6  # per foot sphere [N/m] (chosen)
  hunt_crossley_dissipation: 20.0  # [s/m], used by the TAMSI/Similar/Lagged models (chosen)
  relaxation_time: 0.005           # [s], used by the SAP model (chosen)

# --- Chosen: anatomical joint limits [lower, upper] in rad. Every pitch
# joint turns about +y (x forward, z up): a positive angle swings a hanging
# segment backward. Knee flexion is positive (no hyperextension: lower = 0);
# elbow flexion is negative (no hyperextension: upper = 0); ankle
# plantarflexion (toe down) is positive.
joint_limits:
  hip:               [-2.0, 0.5]
  knee:              [0.0, 2.4]
  ankle:             [-0.6, 0.9]
  waist_pitch:       [-0.5, 0.9]
  waist_roll:        [-0.6, 0.6]
  middle_body_pitch: [-0.4, 0.6]
  upper_body_pitch:  [-0.4, 0.6]
  shoulder:          [-3.0, 1.0]
  elbow:             [-2.6, 0.0]
  wrist:             [-1.2, 1.2]
  neck:              [-0.8, 0.8]

# --- Chosen: actuator effort limit for every actuated joint [N*m]. Large
# enough never to clip the controller's torques (the paper has no limits).
effort_limit: 5000.0

# --- Chosen: visual colors, RGBA.
colors:
  trunk: [0.20, 0.35, 0.70, 1.0]
  head:  [0.95, 0.80, 0.65, 1.0]
  arm:   [0.95, 0.80, 0.65, 1.0]
  leg:   [0.25, 0.25, 0.30, 1.0]
  foot:  [0.60, 0.20, 0.15, 1.0]
  waist: [0.15, 0.15, 0.20, 1.0]
  contact: [1.0, 1.0, 0.0, 1.0]
