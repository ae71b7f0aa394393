# Fig. 5 of the paper: collision with the pallet-2 surface; Y from -0.5 to -1.0 m in 1 s.
name: collision-1s
description: "Collision (Fig. 5): Y -0.5 -> -1.0 m in 1 s, surface at Y = -0.75 m"
start: [2.0, -0.5]
duration: 3.0
path:
  - {duration: 1.0, to: [2.0, -1.0]}
surface: -0.75
contact: {k: 3.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # a measured force needs less smoothing than the estimate: 0.8 Hz keeps contact
  contact: {force_filter: 0.8}   # stable for k = 1e5 ... 1e6 N/m (docs/simulation.md, Tuning)
delay: 1            # one-sample computation delay, as on the real controller
noise: true
