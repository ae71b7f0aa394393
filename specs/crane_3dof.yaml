# A 3-DOF crane: the reference rig of specs/hydraulic_2dof.yaml plus a telescopic
# extension, a prismatic joint along the tilt link driven directly by its own cylinder
# (50 mm bore, 30 mm rod, 1.1 m stroke, 40 dm³/min valve). The payload moves to its tip.
# Three joints drive a 2-D Cartesian task: control.redundancy resolves the extra DOF.
name: crane_3dof
gravity: [0.0, -9.81, 0.0]
sample_time: 0.003            # dSPACE DS1103 rate of the paper

bodies:
  - name: lift_link
    mass: 80.0
    com: [0.80, 0.05, 0.0]
    inertia: {ixx: 0.6, iyy: 17.1, izz: 17.1}
  - name: tilt_link
    mass: 35.0
    com: [0.80, 0.0, 0.0]
    inertia: {ixx: 0.3, iyy: 7.5, izz: 7.5}
  - name: extension_barrel    # 9 kg of steel in the cylinder, fixed to the tilt link
    mass: 9.0
    com: [1.05, 0.0, 0.0]
    inertia: {ixx: 0.0144, iyy: 0.9075, izz: 0.9075}
  - name: extension_rod       # 7 kg in the rod, moves with the extension
    mass: 7.0
    com: [0.50, 0.0, 0.0]
    inertia: {ixx: 0.005, iyy: 0.5833, izz: 0.5833}
  - name: payload             # 475 kg, rigidly at the tip of the extension
    mass: 475.0
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 7.1, iyy: 7.1, izz: 7.1}

joints:
  - name: lift                # θ1: lift-link angle from +X
    type: revolute
    parent: base
    child: lift_link
    axis: [0, 0, 1]
    limits: {lower: -0.17, upper: 1.40}
  - name: tilt                # θ2: tilt angle relative to the lift link
    type: revolute
    parent: lift_link
    child: tilt_link
    origin: {xyz: [1.60, 0.0, 0.0]}
    axis: [0, 0, 1]
    limits: {lower: -2.79, upper: -0.52}
  - name: barrel_mount
    type: fixed
    parent: tilt_link
    child: extension_barrel
  - name: extension           # q3: extension of the telescope [m]; tip at 1.6 m + q3 on the tilt link
    type: prismatic
    parent: tilt_link
    child: extension_rod
    origin: {xyz: [0.60, 0.0, 0.0]}
    axis: [1, 0, 0]
    limits: {lower: 0.0, upper: 1.0}
  - name: payload_mount
    type: fixed
    parent: extension_rod
    child: payload
    origin: {xyz: [1.00, 0.0, 0.0]}

actuators:
  - name: lift_cylinder
    joint: lift
    type: hydraulic_cylinder
    geometry: {L1: 1.007, L11: 0.376, x0: 0.80, angle_offset: 2.05, angle_sign: -1}   # q1 = 2.05 - θ1
    hydraulics: &boom_cylinder
      bore: 0.080
      rod: 0.045
      stroke: 0.58              # the lift triangle closes only up to x = L1 + L11 - x0 = 0.583 m
      Va0: 3.0e-3
      Vb0: 3.0e-3
      beta: 8.0e8
      p_supply: 19.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 8.9e-7, spool_frequency: 40.0, spool_damping: 0.7}
    control: {k_x: 7.397e-3, k_f: 2.0e-9, rho_friction: 0.0, rho_pressure: 0.0}   # k_x by vdcgen tune (docs/tune.md)
  - name: tilt_cylinder
    joint: tilt
    type: hydraulic_cylinder
    geometry: {L1: 1.132, L11: 0.309, x0: 0.85, angle_offset: -0.20, angle_sign: -1}  # q2 = -θ2 - 0.20
    hydraulics:
      <<: *boom_cylinder
      stroke: 0.59              # the tilt triangle reaches x = 0.591 m
      Va0: 4.0e-3
      Vb0: 4.0e-3
    control: {k_x: 7.397e-3, k_f: 2.0e-9, rho_friction: 0.0, rho_pressure: 0.0}   # k_x by vdcgen tune (docs/tune.md)
  - name: extension_cylinder  # drives the prismatic joint directly: x = q3, J_x = 1
    joint: extension
    type: hydraulic_cylinder
    hydraulics:
      bore: 0.050
      rod: 0.030
      stroke: 1.10
      Va0: 1.0e-3
      Vb0: 1.0e-3
      beta: 8.0e8
      p_supply: 19.0e6
      p_return: 1.0e6
      leakage: 1.0e-13
      valve: {c: 3.56e-7, spool_frequency: 40.0, spool_damping: 0.7}   # 40 dm³/min at 3.5 MPa per notch
    control: {k_x: 3.698e-3, k_f: 2.0e-9, rho_friction: 0.0, rho_pressure: 0.0}   # k_x by vdcgen tune

frames:
  - name: G                   # end-effector target frame {G} at the tip of the extension
    body: extension_rod
    origin: {xyz: [1.00, 0.0, 0.0]}

subsystems:
  - name: object_1
    bodies: [lift_link]
  - name: object_2            # tilt link with the extension cylinder's barrel
    bodies: [tilt_link, extension_barrel]
  - name: object_3            # the extension rod and the payload: the object in contact
    bodies: [extension_rod, payload]

contact:
  frame: G
  axes: [x, y]                # N_c of (P-14): linear X and Y of {G}, in base axes
  force: estimated            # from chamber pressures, gravity removed, as in the paper
  force_filter: 0.4           # Hz, as the rig: the estimate from pressures closes a loop (pressure → Gf → (P-31) → valve); at 10 Hz its 42 Hz mode is unstable (vdcgen zwidth)
  stiffness_range: [1.0e4, 1.0e5]     # N/m: the contact stiffnesses the design is for (plausibility, retune)

impedance:                    # Table I
  D_d: [1.0e5, 2.2e3]
  K_d: [1.0e6, 1.1e4]
  f_d: [0.0, 0.0]
  gains: condition_1          # Λ_f = D_d⁻¹, Λ_χ = K_d D_d⁻¹: (P-32), (P-33)

control:
  default:
    K: [5.0e3, 5.0e3, 5.0e3, 5.0e3, 5.0e3, 5.0e3]   # 2e4 made a 41-43 Hz lift-valve mode unstable (vdcgen zwidth)
    rho: 1.0e-4
  objects:
    object_2: {K: [2903.0, 2903.0, 2903.0, 2903.0, 2903.0, 2903.0]}   # by vdcgen tune: the margin of the 38 Hz lift-valve mode
  theta_bounds: {relative: 0.5, absolute: 1.0}
  derivative: filtered        # d/dt V_r by a filtered difference of q̇_r
  jacobian_damping: 1.0e-3
  redundancy:                 # weighted pseudo-inverse with a null-space posture term
    weights: [1.0, 1.0, 4.0]  # the telescope moves least in the range space
    null_space_gain: 2.0      # 1/s
    posture: [0.626, -1.742, 0.20]
