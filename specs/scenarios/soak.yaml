# 60 s of repeated contact with the pallet-2 surface, with sensor noise on.
name: soak
description: "Soak: 7 press/release cycles against Y = -0.75 m over 60 s, pressure noise on"
start: [2.0, -0.5]
duration: 60.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 1.0}
  - {duration: 3.0, delta: [0.0, 0.5]}
  - {duration: 1.0}
repeat: 7
surface: -0.75
contact: {k: 3.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # a measured force needs less smoothing than the estimate: 0.8 Hz keeps contact
  contact: {force_filter: 0.8}   # stable for k = 1e5 ... 1e6 N/m (docs/simulation.md, Tuning)
delay: 1            # one-sample computation delay, as on the real controller
noise: true
seed: 1
