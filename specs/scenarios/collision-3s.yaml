# Fig. 5 of the paper: collision with the pallet-2 surface; Y from -0.5 to -1.0 m in 3 s.
name: collision-3s
description: "Collision (Fig. 5): Y -0.5 -> -1.0 m in 3 s, surface at Y = -0.75 m"
start: [2.0, -0.5]
duration: 5.0
path:
  - {duration: 3.0, to: [2.0, -1.0]}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}   # k from the paper's evidence: docs/simulation.md, Environment
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force: docs/simulation.md, Tuning
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
