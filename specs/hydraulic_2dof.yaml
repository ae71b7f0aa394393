# Reference rig: a two-DOF hydraulic boom of the paper's class (lift and tilt, 475 kg payload,
# 3.2 m reach). The paper gives the payload, the valves, the sensors and Ts; the rest is
# representative of heavy-duty booms of this family.
# SI units. Base frame {B}: origin at joint 1, X horizontal, Y up, Z out of the plane.
name: hydraulic_2dof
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
  - name: payload             # 475 kg, rigidly at the tool point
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
  - name: payload_mount
    type: fixed
    parent: tilt_link
    child: payload
    origin: {xyz: [1.60, 0.0, 0.0]}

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
    control: {k_x: 1.0e-2, k_f: 5.0e-10, rho_friction: 1.0e6, rho_pressure: 0.0,   # docs/simulation.md, Tuning
              friction_smoothing: 1.0e-2}   # m/s: 1e-3 limit-cycles at 28 Hz, 5e-3 with the force estimate (vdcgen check, (E-55))
  - name: tilt_cylinder
    joint: tilt
    type: hydraulic_cylinder
    geometry: {L1: 1.132, L11: 0.309, x0: 0.85, angle_offset: -0.20, angle_sign: -1}  # q2 = -θ2 - 0.20
    hydraulics:
      <<: *boom_cylinder
      stroke: 0.59              # the tilt triangle reaches x = 0.591 m
      Va0: 4.0e-3
      Vb0: 4.0e-3
    control: {k_x: 1.0e-2, k_f: 5.0e-10, rho_friction: 1.0e6, rho_pressure: 0.0,   # docs/simulation.md, Tuning
              friction_smoothing: 1.0e-2}   # m/s: 1e-3 limit-cycles at 28 Hz, 5e-3 with the force estimate (vdcgen check, (E-55))

frames:
  - name: G                   # end-effector target frame {G} at the tool point
    body: tilt_link
    origin: {xyz: [1.60, 0.0, 0.0]}

subsystems:
  - name: object_1
    bodies: [lift_link]
  - name: object_2            # the paper's Object 2: tilt link and payload as one rigid body
    bodies: [tilt_link, payload]

contact:
  frame: G
  axes: [x, y]                # N_c of (P-14): linear X and Y of {G}, in base axes
  force: estimated            # from chamber pressures, gravity removed, as in the paper
  force_filter: 0.4           # Hz: inside the contact-force loop; the estimate carries inertia and
                              # friction forces (docs/simulation.md, Tuning; measured-force scenarios use 0.8)
  stiffness_range: [1.0e4, 3.0e5]     # N/m: the contact stiffnesses the design is for (plausibility, retune)

impedance:                    # Table I
  D_d: [1.0e5, 2.2e3]
  K_d: [1.0e6, 1.1e4]
  f_d: [0.0, 0.0]
  gains: condition_1          # Λ_f = D_d⁻¹, Λ_χ = K_d D_d⁻¹  (P-32, P-33)

control:                      # tuned in closed loop against the plant, docs/simulation.md "Tuning"
  default:
    K: [2.0e4, 2.0e4, 2.0e4, 2.0e4, 2.0e4, 2.0e4]
    rho: 1.0e3                # adaptation gain: the payload mass estimate moves within seconds in free space
  theta_bounds: {relative: 0.5, absolute: 1.0}
  derivative: filtered        # d/dt V_r by a filtered difference of q̇_r
  filter_cutoff: 150.0        # Hz: that difference is inside the contact-force loop; keep its lag small
  jacobian_damping: 1.0e-3

retune:                       # the runtime gains compile verifies (the sampled loop over contact.stiffness_range
                              # and in free space, docs/zwidth.md) and the step accepts; the others stay as above
  D_d: {scale: [[1.0, 0.8], [1.0, 2.0]]}     # the compliant Y axis: 0.8 to 2 times Table I's (0.5 is unstable)
  K_d: {scale: [[1.0, 0.5], [1.0, 2.0]]}     # Y: half to twice (10 times cannot hold the stand-in's press)
  lift.k_x: {scale: [0.8, 1.25]}
  lift.k_f: {scale: [0.8, 1.25]}
  tilt.k_x: {scale: [0.8, 1.25]}
  tilt.k_f: {scale: [0.8, 1.25]}
