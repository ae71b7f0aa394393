# Test case 2 with the contact force estimated from the chamber pressures and the model (E-31):
# beyond the paper, which removes gravity only. Otherwise as impedance-2: contact with pallet 2 at Y = -0.75 m.
name: impedance-2-estimated-dynamic
description: "Force estimated from pressures and the VDC model (E-31), beyond the paper: target impedance (Fig. 8), surface at Y = -0.75 m"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}   # k from the paper's evidence: docs/simulation.md, Environment
force: estimated_dynamic   # the model's inertia, Coriolis, gravity and the adapted friction removed (E-31)
spec_overrides:     # the ramp-tracking filter (E-30) at 0.5 Hz: faster ones limit-cycle on the estimate
  contact: {force_filter: {cutoff: 0.5, type: ramp, damping: 0.5}}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
