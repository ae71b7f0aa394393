# A 4-DOF timber (forwarder) crane: a slewing column on a hydraulic slew drive (motor and pinion
# on a slewing ring), a main boom on a lift cylinder, a jib on a cylinder through a four-bar link
# mechanism (the knuckle), and a telescopic extension in the jib on its own cylinder; 500 kg in the
# grapple below the tip. A 3-D Cartesian task at the tip {G}: four joints for three axes, the
# redundancy resolved by control.redundancy.
# SI units. Base frame {B}: origin at the slewing ring, Z up; at slew 0 the booms lie in the X-Z plane.
name: timber_crane_4dof
gravity: [0.0, 0.0, -9.81]
sample_time: 0.002

bodies:
  - name: column              # 400 kg, 2.2 m tall
    mass: 400.0
    com: [0.0, 0.0, 1.1]
    inertia: {ixx: 165.0, iyy: 165.0, izz: 20.0}
  - name: main_boom           # 300 kg, 4.2 m
    mass: 300.0
    com: [2.1, 0.0, 0.0]
    inertia: {ixx: 5.0, iyy: 441.0, izz: 441.0}
  - name: jib                 # 200 kg, 3.5 m
    mass: 200.0
    com: [1.75, 0.0, 0.0]
    inertia: {ixx: 3.0, iyy: 204.0, izz: 204.0}
  - name: extension           # 80 kg, the telescope's inner boom
    mass: 80.0
    com: [1.25, 0.0, 0.0]
    inertia: {ixx: 1.0, iyy: 42.0, izz: 42.0}
  - name: hanger              # the rotator's link between the two swing axes, its COM on them
    mass: 10.0
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 0.05, iyy: 0.05, izz: 0.02}
  - name: grapple             # 500 kg: the grapple and its log, hanging below the tip
    mass: 500.0
    com: [0.0, 0.0, -0.9]
    inertia: {ixx: 60.0, iyy: 60.0, izz: 30.0}

joints:
  - name: slew                # θ1: the column's turn about Z, 380° of slewing ring
    type: revolute
    parent: base
    child: column
    axis: [0, 0, 1]
    limits: {lower: -3.3, upper: 3.3, velocity: 0.8}
  - name: lift                # θ2: the main boom's angle up from horizontal
    type: revolute
    parent: column
    child: main_boom
    origin: {xyz: [0.0, 0.0, 2.2]}
    axis: [0, -1, 0]
    limits: {lower: -0.35, upper: 1.30}
  - name: jib                 # θ3: the jib's angle from the main boom (negative: folded down)
    type: revolute
    parent: main_boom
    child: jib
    origin: {xyz: [4.2, 0.0, 0.0]}
    axis: [0, -1, 0]
    limits: {lower: -2.40, upper: 0.0}
  - name: telescope           # q4: the extension out of the jib [m]
    type: prismatic
    parent: jib
    child: extension
    origin: {xyz: [2.0, 0.0, 0.0]}
    axis: [1, 0, 0]
    limits: {lower: 0.0, upper: 1.8}
  - name: swing_x             # passive: the grapple swings freely about two axes below {G}
    type: revolute
    parent: extension
    child: hanger
    origin: {xyz: [2.5, 0.0, 0.0]}
    axis: [1, 0, 0]
    damping: 300.0            # N m s/rad: the rotator's brake
  - name: swing_y
    type: revolute
    parent: hanger
    child: grapple
    axis: [0, 1, 0]
    damping: 300.0

actuators:
  - name: slew_motor          # 100 cm³/rev through a 1:100 pinion: 29 kN m at 18 MPa
    joint: slew
    type: hydraulic_motor
    hydraulics:
      displacement: 1.6e-5    # m³ per motor radian
      ratio: 100.0
      Va0: 1.5e-3             # motor chambers and hoses
      Vb0: 1.5e-3
      beta: 8.0e8
      p_supply: 19.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 5.3e-7, spool_frequency: 30.0, spool_damping: 0.7}   # 60 dm³/min at 3.5 MPa per notch
    control: {k_x: 2.0e-7, k_f: 5.0e-9}
  - name: lift_cylinder       # column foot to the boom's underside
    joint: lift
    type: hydraulic_cylinder
    geometry:
      pins: {parent: [0.455, 0.0, -1.985], child: [0.670, 0.0, -0.360]}
      x0: 1.40
    hydraulics:
      bore: 0.125
      rod: 0.070
      stroke: 1.15
      Va0: 2.0e-3
      Vb0: 2.0e-3
      beta: 8.0e8
      p_supply: 19.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 7.1e-7, spool_frequency: 30.0, spool_damping: 0.7}   # 80 dm³/min
    control: {k_x: 2.0e-3, k_f: 2.0e-9}
  - name: jib_cylinder        # on the main boom, through the knuckle's rocker and coupler
    joint: jib
    type: hydraulic_cylinder
    geometry:
      four_bar:
        cylinder_pin: [-2.118, 0.0, 0.353]
        rocker_pivot: [-0.058, 0.0, 0.137]
        link_pin: [0.105, 0.0, 0.229]
        rocker: 0.599
        coupler: 0.598
        branch: -1
      x0: 1.69
    hydraulics:
      bore: 0.110
      rod: 0.060
      stroke: 0.85
      Va0: 2.0e-3
      Vb0: 2.0e-3
      beta: 8.0e8
      p_supply: 19.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 6.0e-7, spool_frequency: 30.0, spool_damping: 0.7}
    control: {k_x: 2.0e-3, k_f: 2.0e-9}
  - name: telescope_cylinder  # drives the extension directly: x = q4
    joint: telescope
    type: hydraulic_cylinder
    hydraulics:
      bore: 0.060
      rod: 0.040
      stroke: 1.85
      Va0: 1.0e-3
      Vb0: 1.0e-3
      beta: 8.0e8
      p_supply: 19.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 3.56e-7, spool_frequency: 30.0, spool_damping: 0.7}
    control: {k_x: 1.0e-3, k_f: 2.0e-9}

frames:
  - name: G                   # the tip: the grapple's hanger
    body: extension
    origin: {xyz: [2.5, 0.0, 0.0]}
  - name: grapple_tip         # where the grapple touches a log (the plant's contact point)
    body: grapple
    origin: {xyz: [0.0, 0.0, -1.3]}

subsystems:
  - name: column
    bodies: [column]
  - name: main_boom
    bodies: [main_boom]
  - name: jib
    bodies: [jib]
  - name: extension           # the object in contact; the grapple below it is passive
    bodies: [extension]

contact:
  frame: G
  touch_frame: grapple_tip    # the plant's contact point, below the passive grapple
  axes: [x, y, z]
  force: estimated            # from the chamber pressures, gravity removed, as in the paper
  force_filter: 0.4
  stiffness_range: [1.0e4, 1.0e5]

impedance:
  D_d: [1.0e5, 1.0e5, 2.2e3]
  K_d: [1.0e6, 1.0e6, 1.1e4]
  f_d: [0.0, 0.0, 0.0]
  gains: condition_1

control:
  default:
    bandwidth: 8.0                # 1/s: K_A = 8 M_A (5: 9.3 mm in free-move, 12: 8.0 mm)
    rho: 1.0e-4
  derivative: filtered
  jacobian_damping: 1.0e-3
  redundancy:
    weights: [1.0, 1.0, 1.0, 4.0]
    null_space_gain: 1.0
    posture: [0.0, 0.5, -1.4, 0.6]
