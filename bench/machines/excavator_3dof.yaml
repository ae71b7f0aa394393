# A 3-DOF hydraulic excavator arm (a mini excavator's, about 1.8 t): a boom on a cylinder from the
# swing frame, a stick (arm) on a cylinder along the top of the boom, and a bucket on a cylinder
# through the usual four-bar (rocker and H-link) at the stick's tip. A task of the bucket's tip
# {G} in its vertical plane: x, z and the bucket's pitch ry, three joints for three axes.
# Written from docs/spec.md as a user would; not shipped (bench/machines/, bench/agreement.py).
# SI units. Base frame {B}: origin at the boom foot pin on the swing frame, Z up, the arm in the
# X-Z plane; every joint turns about −Y, so a positive angle lifts its link.
name: excavator_3dof
gravity: [0.0, 0.0, -9.81]
sample_time: 0.002

bodies:
  - name: boom                # 300 kg, 2.6 m pin to pin
    mass: 300.0
    com: [1.2, 0.0, 0.05]
    inertia: {ixx: 6.0, iyy: 175.0, izz: 175.0}
  - name: stick               # 150 kg, 1.3 m pin to pin, with the rear lever of its cylinder
    mass: 150.0
    com: [0.5, 0.0, 0.0]
    inertia: {ixx: 2.0, iyy: 25.0, izz: 25.0}
  - name: bucket              # 80 kg, 0.7 m from its pin to the teeth
    mass: 80.0
    com: [0.35, 0.0, 0.05]
    inertia: {ixx: 4.0, iyy: 4.5, izz: 4.0}

joints:
  - name: boom_joint          # θ1: the boom's angle up from horizontal
    type: revolute
    parent: base
    child: boom
    axis: [0, -1, 0]
    limits: {lower: -0.70, upper: 0.90, velocity: 1.0}
  - name: stick_joint         # θ2: the stick's angle from the boom (negative: folded down)
    type: revolute
    parent: boom
    child: stick
    origin: {xyz: [2.6, 0.0, 0.0]}
    axis: [0, -1, 0]
    limits: {lower: -2.50, upper: -0.60, velocity: 1.2}
  - name: bucket_joint        # θ3: the bucket's angle from the stick (negative: curled in)
    type: revolute
    parent: stick
    child: bucket
    origin: {xyz: [1.3, 0.0, 0.0]}
    axis: [0, -1, 0]
    limits: {lower: -1.60, upper: 0.50, velocity: 1.5}

actuators:
  - name: boom_cylinder       # swing frame, below and ahead of the boom foot, to the boom's underside
    joint: boom_joint
    type: hydraulic_cylinder
    geometry:
      pins: {parent: [0.20, 0.0, -0.45], child: [1.35, 0.0, -0.20]}
      x0: 0.89                # pin to pin, fully retracted
    hydraulics:
      bore: 0.080
      rod: 0.045
      stroke: 0.72
      Va0: 1.5e-3             # dead volume and hoses
      Vb0: 1.5e-3
      beta: 8.0e8
      p_supply: 20.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 8.0e-7, spool_frequency: 30.0, spool_damping: 0.7}   # 90 dm³/min at 3.5 MPa per notch: 0.3 m/s out
    control: {k_x: 1.0e-2, k_f: 5.0e-10, friction_coulomb: 1500.0, friction_viscous: 5000.0}   # the rig's per area (80 mm)
  - name: stick_cylinder      # on top of the boom, to the stick's rear lever behind its pin
    joint: stick_joint
    type: hydraulic_cylinder
    geometry:
      pins: {parent: [-1.50, 0.0, 0.35], child: [-0.30, 0.0, 0.05]}
      x0: 1.27
    hydraulics:
      bore: 0.070
      rod: 0.040
      stroke: 0.53
      Va0: 1.2e-3
      Vb0: 1.2e-3
      beta: 8.0e8
      p_supply: 20.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 6.0e-7, spool_frequency: 30.0, spool_damping: 0.7}   # 70 dm³/min
    control: {k_x: 7.7e-3, k_f: 3.8e-10, friction_coulomb: 1500.0, friction_viscous: 5000.0}   # the rig's per area (70 mm)
  - name: bucket_cylinder     # on the stick, through the rocker (side link) and the H-link to the bucket
    joint: bucket_joint
    type: hydraulic_cylinder
    geometry:
      four_bar:
        cylinder_pin: [-1.08, 0.0, 0.21]    # A: the cylinder's foot on the stick
        rocker_pivot: [-0.15, 0.0, -0.01]   # C: the rocker's pivot on the stick, behind the bucket pin
        link_pin: [0.0, 0.0, 0.21]          # D: the H-link's pin on the bucket
        rocker: 0.40
        coupler: 0.28
        branch: 1
      x0: 0.75
    hydraulics:
      bore: 0.060
      rod: 0.035
      stroke: 0.48
      Va0: 1.0e-3
      Vb0: 1.0e-3
      beta: 8.0e8
      p_supply: 20.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 4.5e-7, spool_frequency: 30.0, spool_damping: 0.7}   # 50 dm³/min
    control: {k_x: 5.6e-3, k_f: 2.8e-10, friction_coulomb: 1500.0, friction_viscous: 5000.0}   # the rig's per area (60 mm)

frames:
  - name: G                   # the bucket's teeth; pitched so that ry = 0 with the teeth 2 rad curled
    body: bucket
    origin: {xyz: [0.7, 0.0, 0.0], rpy: [0.0, -2.0, 0.0]}

subsystems:
  - name: boom
    bodies: [boom]
  - name: stick
    bodies: [stick]
  - name: bucket              # the object in contact
    bodies: [bucket]

contact:
  frame: G
  axes: [x, z, ry]            # the teeth's position in the arm's plane and the bucket's pitch
  force: estimated            # from the chamber pressures, gravity removed, as in the paper
  force_filter: 0.4
  stiffness_range: [1.0e4, 1.0e5]

impedance:                    # stiff along x and in pitch, compliant along z (the ground's normal)
  D_d: [1.0e5, 2.2e3, 2.0e3]
  K_d: [1.0e6, 1.1e4, 2.0e4]
  f_d: [0.0, 0.0, 0.0]
  gains: condition_1

control:
  default:
    bandwidth: 8.0            # 1/s: K_A = 8 M_A, as the timber crane
    rho: 1.0e-4
  derivative: filtered
  jacobian_damping: 1.0e-3
