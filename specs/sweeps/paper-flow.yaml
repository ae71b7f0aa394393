# The paper's collision speeds and (P-40) deviations against the valves' flow capacity (issue 23,
# item 4; docs/simulation.md, "The paper's law on other plants"): the six experiments with the
# paper's sensing as shipped (force from pressures (E-26), the ramp filter at 0.5 Hz, a stable
# loop), the four valve edges' coefficients ×1 … ×0.3. The controller keeps the spec's nominal
# valve. 30 points, under a minute on one core.
#   vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/paper-flow.yaml --out report/sweeps/paper-flow --workers 1
description: >-
  impedance-1/2/3-estimated and collision-1s/3s/5s-estimated with the valves' flow coefficients
  ×1, 0.5, 0.45, 0.4, 0.3 (plant only): collision speed, both (P-40) metrics, X error.
scenario: [impedance-1-estimated, impedance-2-estimated, impedance-3-estimated,
           collision-1s-estimated, collision-3s-estimated, collision-5s-estimated]
grid:
  plant.scale.valve: [1.0, 0.5, 0.45, 0.4, 0.3]
metrics: [collision_speed_mps, max_force_deviation_sensed_N, max_force_deviation_N, max_x_error_m, oscillating,
          overshoot_frac]
analysis: false
