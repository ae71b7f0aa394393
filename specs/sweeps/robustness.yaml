# Robustness of the shipped controller (impedance-2, measured force, ramp filter) to a plant that is
# not the spec's: 200 draws of the payload (±30 %), the valves' flow coefficients (±20 %), the
# piston friction (×0.5 ... ×2, log-uniform) and the oil's bulk modulus (±30 %), each run with and
# without the one-sample computation delay: 400 points, a few minutes on two cores.
#   vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/robustness.yaml --out report/sweeps/robustness
description: >-
  impedance-2 with the plant drawn around the spec: payload ±30 %, valve coefficients ±20 %,
  friction ×0.5–2, bulk modulus ±30 %; delay 0 and 1 sample. The controller keeps the spec's
  nominal model (and adapts the payload and the friction).
scenario: impedance-2
samples: 200
seed: 14
random:
  plant.scale.payload_mass: {uniform: [0.7, 1.3]}
  plant.scale.valve: {uniform: [0.8, 1.2]}
  plant.scale.friction: {log-uniform: [0.5, 2.0]}
  plant.scale.beta: {uniform: [0.7, 1.3]}
grid:
  delay: [0, 1]
metrics: [max_force_deviation_N, max_x_error_m, loop_spectral_radius, valve_hf_rms]
