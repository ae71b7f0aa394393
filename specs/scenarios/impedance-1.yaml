# Figs. 6-9 of the paper, test case 1: contact with pallet 1 at Y = -0.606 m.
name: impedance-1
description: "Target impedance (Fig. 7): Y -0.5 m, X +0.5 m, Y +0.5 m (3 s each), surface at Y = -0.606 m"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.606
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}   # k from the paper's evidence: docs/simulation.md, Environment
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force: docs/simulation.md, Tuning
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
