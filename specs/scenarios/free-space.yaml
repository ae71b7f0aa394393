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
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force: docs/simulation.md, Tuning
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
