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
force: measured     # ideal force sensor (the spec's pressure-based estimate: see impedance-2-estimated)
spec_overrides:     # a measured force needs less smoothing than the estimate: 0.8 Hz keeps contact
  contact: {force_filter: 0.8}   # stable for k = 1e5 ... 1e6 N/m (docs/simulation.md, Tuning)
delay: 1            # one-sample computation delay, as on the real controller
noise: true
