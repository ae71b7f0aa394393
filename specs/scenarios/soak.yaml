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
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}   # k from the paper's evidence: docs/simulation.md, Environment
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force: docs/simulation.md, Tuning
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
seed: 1
