# The Fig. 6 path with no pallets: free-space tracking.
name: free-space
description: "Free-space tracking of the Fig. 6 path (no surface)"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: null
force: measured     # ideal force sensor; the estimated-force loop is unstable with the current controller (docs/simulation.md)
noise: true
