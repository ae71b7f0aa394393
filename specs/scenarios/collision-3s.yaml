# Fig. 5 of the paper: collision with the pallet-2 surface; Y from -0.5 to -1.0 m in 3 s.
name: collision-3s
description: "Collision (Fig. 5): Y -0.5 -> -1.0 m in 3 s, surface at Y = -0.75 m"
start: [2.0, -0.5]
duration: 5.0
path:
  - {duration: 3.0, to: [2.0, -1.0]}
surface: -0.75
contact: {k: 3.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor; the estimated-force loop is unstable with the current controller (docs/simulation.md)
noise: true
