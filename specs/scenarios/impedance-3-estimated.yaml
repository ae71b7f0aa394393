# impedance-3 with the contact force estimated from the chamber pressures, gravity removed, as on the
# paper's rig (issue 23). Otherwise as impedance-3.
name: impedance-3-estimated
description: "Force estimated from pressures (the paper's method): Target impedance (Fig. 9): Y -0.5 m, X +0.5 m, Y +0.5 m (3 s each), surface at Y = -0.894 m"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.894
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}   # k from the paper's evidence: docs/simulation.md, Environment
force: estimated    # J⁻ᵀ(τ(pa, pb) − g(q)) (E-26), the paper's method
spec_overrides:     # the ramp-tracking filter (E-30) at 0.5 Hz, as impedance-2-estimated
  contact: {force_filter: {cutoff: 0.5, type: ramp, damping: 0.5}}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
