# A 6-DOF electric arm with ideal torque actuators. Non-diagonal inertias, non-parallel and
# non-axis-aligned joint axes, a prismatic-free but fully spatial chain: no planar shortcut applies.
name: serial_6dof
gravity: [0.0, 0.0, -9.81]
sample_time: 0.001

bodies:
  - {name: link1, mass: 4.0, com: [0.0, -0.02, 0.10],
     inertia: {ixx: 0.040, iyy: 0.038, izz: 0.012, ixy: 0.001, ixz: -0.002, iyz: 0.003}}
  - {name: link2, mass: 3.2, com: [0.18, 0.01, 0.02],
     inertia: {ixx: 0.010, iyy: 0.060, izz: 0.058, ixy: -0.004, ixz: 0.002, iyz: 0.001}}
  - {name: link3, mass: 2.1, com: [0.12, 0.0, -0.015],
     inertia: {ixx: 0.006, iyy: 0.025, izz: 0.024, ixy: 0.0015, ixz: -0.001, iyz: 0.0005}}
  - {name: link4, mass: 1.2, com: [0.0, 0.03, 0.05],
     inertia: {ixx: 0.004, iyy: 0.0035, izz: 0.0018, ixy: 0.0002, ixz: 0.0003, iyz: -0.0004}}
  - {name: link5, mass: 0.9, com: [0.01, 0.0, 0.04],
     inertia: {ixx: 0.0021, iyy: 0.0019, izz: 0.0009, ixy: -0.0001, ixz: 0.0002, iyz: 0.0001}}
  - {name: link6, mass: 0.4, com: [0.0, 0.005, 0.02],
     inertia: {ixx: 0.0005, iyy: 0.0006, izz: 0.0004, ixy: 0.00005, ixz: -0.00003, iyz: 0.00002}}

joints:
  - {name: j1, type: revolute, parent: base, child: link1,
     origin: {xyz: [0.0, 0.0, 0.10]}, axis: [0, 0, 1], limits: {lower: -3.0, upper: 3.0}}
  - {name: j2, type: revolute, parent: link1, child: link2,
     origin: {xyz: [0.02, 0.0, 0.20], rpy: [1.5708, 0.0, 0.0]}, axis: [0, 0, 1], limits: {lower: -2.0, upper: 2.0}}
  - {name: j3, type: revolute, parent: link2, child: link3,
     origin: {xyz: [0.35, 0.01, 0.0], rpy: [0.0, 0.0, 0.3]}, axis: [0.1, 0.0, 0.995], limits: {lower: -2.5, upper: 2.5}}
  - {name: j4, type: revolute, parent: link3, child: link4,
     origin: {xyz: [0.25, 0.0, 0.02], rpy: [0.0, 1.5708, 0.0]}, axis: [0, 0, 1], limits: {lower: -3.0, upper: 3.0}}
  - {name: j5, type: revolute, parent: link4, child: link5,
     origin: {xyz: [0.0, 0.0, 0.12], rpy: [-1.5708, 0.2, 0.0]}, axis: [0.0, 0.6, 0.8], limits: {lower: -2.0, upper: 2.0}}
  - {name: j6, type: revolute, parent: link5, child: link6,
     origin: {xyz: [0.0, 0.0, 0.09], rpy: [1.5708, 0.0, 0.1]}, axis: [0, 0, 1], limits: {lower: -3.0, upper: 3.0}}

actuators:
  - {name: m1, joint: j1, type: ideal, effort_limit: 150.0}
  - {name: m2, joint: j2, type: ideal, effort_limit: 150.0}
  - {name: m3, joint: j3, type: ideal, effort_limit: 80.0}
  - {name: m4, joint: j4, type: ideal, effort_limit: 30.0}
  - {name: m5, joint: j5, type: ideal, effort_limit: 30.0}
  - {name: m6, joint: j6, type: ideal, effort_limit: 10.0}

frames:
  - name: tool
    body: link6
    origin: {xyz: [0.0, 0.0, 0.06]}

contact:
  frame: tool
  axes: [x, y, z, rx, ry, rz]       # position and orientation of {tool}; orientation by log(R_d R^T) (E-35)
  force: measured
  force_filter: {cutoff: 30.0, type: lowpass}   # by vdcgen tune: without it the loop is unstable pressing k >= 1e6 N/m
  stiffness_range: [1.0e4, 1.0e5]     # N/m: the contact stiffnesses the design is for (plausibility, retune)

# Stiff along x, y and about every axis; compliant along z (the table's normal in press-table).
# Condition 1 gives Λ_χ = K_d / D_d = 25 1/s linear in x, y, 5 1/s in z, 25 1/s about each axis.
impedance:
  D_d: [400.0, 400.0, 400.0, 2.0, 2.0, 2.0]
  K_d: [10000.0, 10000.0, 2000.0, 50.0, 50.0, 50.0]
  f_d: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  gains: condition_1

# K_A = 150 1/s · M_A of every link, so M(q)⁻¹ Σ J_Aᵀ K_A J_A = 150 I: Ts·150 = 0.15 per sample
# (a held command with one sample of delay needs it well below 1).
control:
  default:
    bandwidth: 150.0
    rho: 1.0e-3
  objects:
    link6: {bandwidth: 15.11}     # by vdcgen tune (--k 1e3:1e7): the wrist's last link, the 140 Hz contact mode at 1e6 N/m
  redundancy:                       # the start pose of the shipped scenarios: the IK's first guess
    null_space_gain: 0.0
    posture: [-0.16, 0.69, -1.61, -2.07, 0.91, 1.4]
