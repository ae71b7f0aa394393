# The Franka Emika Panda of example-robot-data (robots/panda_description/urdf/panda.urdf), through
#   vdcgen import-urdf .../panda.urdf -o panda.yaml
# and these edits (issue 12): the two finger joints made fixed (the gripper held closed, a rigid
# tool; the fingers merge into panda_hand), their actuators removed; then the contact at the tool
# centre point panda_hand_tcp, the impedance and the control below the import. Seven joints, ideal
# torque actuators with the URDF's effort limits, a 6-D task: one redundant degree of freedom,
# held by the null-space posture (E-23).
name: panda
gravity: [0.0, 0.0, -9.81]
sample_time: 0.001

bodies:
  - name: panda_link1
    mass: 4.970684
    com: [0.003875, 0.002081, -0.04762]
    inertia: {ixx: 0.70337, iyy: 0.70661, izz: 0.009117, ixy: -0.000139, ixz: 0.006772, iyz: 0.019169}
  - name: panda_link2
    mass: 0.646926
    com: [-0.003141, -0.02872, 0.003495]
    inertia: {ixx: 0.007962, iyy: 0.02811, izz: 0.025995, ixy: -0.003925, ixz: 0.010254, iyz: 0.000704}
  - name: panda_link3
    mass: 3.228604
    com: [0.027518, 0.039252, -0.066502]
    inertia: {ixx: 0.037242, iyy: 0.036155, izz: 0.01083, ixy: -0.004761, ixz: -0.011396, iyz: -0.012805}
  - name: panda_link4
    mass: 3.587895
    com: [-0.05317, 0.104419, 0.027454]
    inertia: {ixx: 0.025853, iyy: 0.019552, izz: 0.028323, ixy: 0.007796, ixz: -0.001332, iyz: 0.008641}
  - name: panda_link5
    mass: 1.225946
    com: [-0.011953, 0.041065, -0.038437]
    inertia: {ixx: 0.035549, iyy: 0.029474, izz: 0.008627, ixy: -0.002117, ixz: -0.004037, iyz: 0.000229}
  - name: panda_link6
    mass: 1.666555
    com: [0.060149, -0.014117, -0.010517]
    inertia: {ixx: 0.001964, iyy: 0.004354, izz: 0.005433, ixy: 0.000109, ixz: -0.001158, iyz: 0.000341}
  - name: panda_link7
    mass: 0.735522
    com: [0.010517, -0.004252, 0.061597]
    inertia: {ixx: 0.012516, iyy: 0.010027, izz: 0.004815, ixy: -0.000428, ixz: -0.001196, iyz: -0.000741}
  - name: panda_hand
    mass: 0.73
    com: [-0.01, 0.0, 0.03]
    inertia: {ixx: 0.001, iyy: 0.0025, izz: 0.0017, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: panda_leftfinger
    mass: 0.015
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 2.3749999999999997e-06, iyy: 2.3749999999999997e-06, izz: 7.5e-07, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: panda_rightfinger
    mass: 0.015
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 2.3749999999999997e-06, iyy: 2.3749999999999997e-06, izz: 7.5e-07, ixy: 0.0, ixz: 0.0, iyz: 0.0}

joints:
  - name: panda_joint1
    type: revolute
    parent: base
    child: panda_link1
    origin: {xyz: [0.0, 0.0, 0.333], rpy: [0.0, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -2.8973, upper: 2.8973}
  - name: panda_joint2
    type: revolute
    parent: panda_link1
    child: panda_link2
    origin: {xyz: [0.0, 0.0, 0.0], rpy: [-1.5707963267948966, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -1.7628, upper: 1.7628}
  - name: panda_joint3
    type: revolute
    parent: panda_link2
    child: panda_link3
    origin: {xyz: [0.0, -0.316, 0.0], rpy: [1.5707963267948966, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -2.8973, upper: 2.8973}
  - name: panda_joint4
    type: revolute
    parent: panda_link3
    child: panda_link4
    origin: {xyz: [0.0825, 0.0, 0.0], rpy: [1.5707963267948966, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -3.0718, upper: -0.0698}
  - name: panda_joint5
    type: revolute
    parent: panda_link4
    child: panda_link5
    origin: {xyz: [-0.0825, 0.384, 0.0], rpy: [-1.5707963267948966, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -2.8973, upper: 2.8973}
  - name: panda_joint6
    type: revolute
    parent: panda_link5
    child: panda_link6
    origin: {xyz: [0.0, 0.0, 0.0], rpy: [1.5707963267948966, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -0.0175, upper: 3.7525}
  - name: panda_joint7
    type: revolute
    parent: panda_link6
    child: panda_link7
    origin: {xyz: [0.088, 0.0, 0.0], rpy: [1.5707963267948966, 0.0, 0.0]}
    axis: [0.0, 0.0, 1.0]
    limits: {lower: -2.8973, upper: 2.8973}
  - name: panda_hand_joint
    type: fixed
    parent: panda_link7
    child: panda_hand
    origin: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, -0.7853981633974483]}
  - name: panda_finger_joint1
    type: fixed
    parent: panda_hand
    child: panda_leftfinger
    origin: {xyz: [0.0, 0.0, 0.0584], rpy: [0.0, 0.0, 0.0]}
  - name: panda_finger_joint2
    type: fixed
    parent: panda_hand
    child: panda_rightfinger
    origin: {xyz: [0.0, 0.0, 0.0584], rpy: [0.0, 0.0, 0.0]}

actuators:
  - {name: panda_joint1_actuator, joint: panda_joint1, type: ideal, effort_limit: 87.0}
  - {name: panda_joint2_actuator, joint: panda_joint2, type: ideal, effort_limit: 87.0}
  - {name: panda_joint3_actuator, joint: panda_joint3, type: ideal, effort_limit: 87.0}
  - {name: panda_joint4_actuator, joint: panda_joint4, type: ideal, effort_limit: 87.0}
  - {name: panda_joint5_actuator, joint: panda_joint5, type: ideal, effort_limit: 12.0}
  - {name: panda_joint6_actuator, joint: panda_joint6, type: ideal, effort_limit: 12.0}
  - {name: panda_joint7_actuator, joint: panda_joint7, type: ideal, effort_limit: 12.0}

# URDF links on fixed joints: welded to the base, or merged into a body (docs/urdf.md)
frames:
  - name: panda_link8
    body: panda_link7
    origin: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, 0.0]}
  - name: panda_hand_tcp
    body: panda_hand
    origin: {xyz: [0.0, 0.0, 0.1034], rpy: [0.0, 0.0, 0.0]}

# import notes:
#   root link 'panda_link0' is the fixed base: its mass 0.629769 kg has no effect
#   joint 'panda_finger_joint2' mimics 'panda_finger_joint1': imported as an independent joint
#   (both finger joints made fixed here)

contact:
  frame: panda_hand_tcp
  axes: [x, y, z, rx, ry, rz]       # position and orientation of the TCP; orientation by log(R_d R^T) (E-35)
  force: measured
  stiffness_range: [1.0e4, 1.0e5]     # N/m: the contact stiffnesses the design is for (plausibility, retune)

# Stiff along x, y and about every axis, compliant along z: Condition 1 gives Λ_χ = K_d / D_d =
# 25 1/s in x, y and about each axis, 5 1/s in z.
impedance:
  D_d: [400.0, 400.0, 400.0, 2.0, 2.0, 2.0]
  K_d: [10000.0, 10000.0, 2000.0, 50.0, 50.0, 50.0]
  f_d: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  gains: condition_1

# K_A = 150 1/s · M_A of every link: M(q)⁻¹ Σ J_Aᵀ K_A J_A = 150 I, Ts·150 = 0.15 per sample.
control:
  default:
    bandwidth: 150.0
    rho: 1.0e-3
  redundancy:                       # the "ready" pose: the posture the null space holds, and the IK's guess
    null_space_gain: 5.0
    posture: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
