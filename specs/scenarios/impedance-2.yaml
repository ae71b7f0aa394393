# Figs. 6-9 of the paper, test case 2: contact with pallet 2 at Y = -0.75 m.
name: impedance-2
description: "Target impedance (Fig. 8): Y -0.5 m, X +0.5 m, Y +0.5 m (3 s each), surface at Y = -0.75 m"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.75
contact: {k: 3.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # a measured force needs less smoothing than the estimate: 0.8 Hz keeps contact
  contact: {force_filter: 0.8}   # stable for k = 1e5 ... 1e6 N/m (docs/simulation.md, Tuning)
delay: 1            # one-sample computation delay, as on the real controller
noise: true
