# The paper's experiments against the valves' flow capacity (issue 23, item 4; docs/simulation.md,
# "The paper's law on other plants"): impedance-1/2/3 and collision-1s/3s/5s with the force
# measured (an ideal sensor) or estimated from pressures (E-26), each unfiltered (the paper's law)
# and through the ramp filter at 0.5 Hz (the shipped estimated scenarios'), on plants whose four
# valve edges pass ×1 … ×0.3 of the spec's flow. The controller keeps the spec's nominal valve.
# 144 points, about a minute on one core.
#   vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/paper-flow.yaml --out report/sweeps/paper-flow --workers 1
description: >-
  impedance-1/2/3 and collision-1s/3s/5s, force measured or estimated, no filter or the ramp
  filter at 0.5 Hz, the valves' flow coefficients ×1, 0.7, 0.5, 0.45, 0.4, 0.3 (plant only):
  collision speed, both (P-40) metrics, X error.
scenario: [impedance-1, impedance-2, impedance-3, collision-1s, collision-3s, collision-5s]
grid:
  plant.scale.valve: [1.0, 0.7, 0.5, 0.45, 0.4, 0.3]
  force: [measured, estimated]
  spec_overrides.contact.force_filter:
    - none                                          # the paper's law
    - {cutoff: 0.5, type: ramp, damping: 0.5}       # the *-estimated scenarios' filter
metrics: [collision_speed_mps, max_force_deviation_sensed_N, max_force_deviation_N, max_x_error_m, oscillating,
          overshoot_frac]
analysis: false
