# Figs. 6-9 of the paper, test case 3: contact with pallet 3 at Y = -0.894 m.
name: impedance-3
description: "Target impedance (Fig. 9): Y -0.5 m, X +0.5 m, Y +0.5 m (3 s each), surface at Y = -0.894 m"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.894
contact: {k: 3.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor; the estimated-force loop is unstable with the current controller (docs/simulation.md)
noise: true
