# Why was the paper's own law stable on the real rig? (issue 23, item 4; docs/simulation.md,
# "The paper's law on other plants"). The law unmodified: the contact force fed into (P-31) with
# no force filter, estimated from the chamber pressures, gravity removed (E-26), as on the
# paper's rig, or measured by an ideal sensor; everything else as the shipped spec. It runs on
# plants that differ from the spec's where the real rig could: flow capacity, friction and bulk
# modulus (plant.scale), valve bandwidth (the spool's natural frequency), the pressure
# transmitters' bandwidth, the computation delay and the contact damping; and with the friction
# compensation's tanh width as before issue 22 (1e-3 m/s) and as shipped (1e-2 m/s). impedance-2 and the 1 s collision, every combination: 2016 points, about
# 11 minutes on one core (no closed-loop analysis: it assumes ideal sensors).
#   vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/paper-law.yaml --out report/sweeps/paper-law --workers 1
description: >-
  The paper's law unmodified (no force filter; the force from pressures (E-26) or measured) on
  impedance-2 and collision-1s against the plant: flow capacity ×0.5/×0.2, friction ×0.5/×2, bulk modulus
  ×0.5/×0.2 (one at a time), spool 40/20/10 Hz, pressure transmitters ideal/20/5 Hz, delay 1/0,
  contact damping 1.5/15 s/m, friction_smoothing 1e-2/1e-3 m/s.
scenario: [impedance-2-estimated, collision-1s-estimated]
grid:
  spec_overrides.contact.force_filter: [none]          # the paper's law: the force unfiltered
  force: [estimated, measured]                          # from pressures (the paper's rig), an ideal sensor
  plant.scale:                                          # one factor at a time (docs/plant.md)
    - {}                                                # the spec's plant
    - {valve: 0.5}                                      # flow capacity: the four edges' coefficients
    - {valve: 0.2}
    - {friction: 0.5}                                   # Coulomb, static and viscous friction
    - {friction: 2.0}
    - {beta: 0.5}                                       # bulk modulus (hoses, entrained air)
    - {beta: 0.2}
  plant.valve.spool_frequency: [40.0, 20.0, 10.0]       # Hz, valve bandwidth (the spec's: 40)
  plant.sensors.pressure_bandwidth: [0.0, 20.0, 5.0]    # Hz, first-order transmitter lag (0: ideal)
  delay: [1, 0]                                         # samples of computation delay
  contact.damping: [1.5, 15.0]                          # s/m, Hunt–Crossley λ (the scenarios': 1.5)
  spec_overrides.actuators:                             # the friction compensation's tanh width
    - {lift_cylinder: {control: {friction_smoothing: 1.0e-2}}, tilt_cylinder: {control: {friction_smoothing: 1.0e-2}}}
    - {lift_cylinder: {control: {friction_smoothing: 1.0e-3}}, tilt_cylinder: {control: {friction_smoothing: 1.0e-3}}}
metrics: [oscillating, max_force_deviation_N, max_force_deviation_sensed_N, collision_speed_mps, oscillation_hz,
          valve_hf_rms]
analysis: false
