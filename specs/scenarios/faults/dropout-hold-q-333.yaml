# Issue 20, fault injection (docs/simulation.md, Fault injection): free-space-hold with one injected event.
# bench/faults.py runs it against the same scenario without the event.
name: dropout-hold-q-333
description: "A dropout (NaN) of q[0] for 333 samples (1 s) from 4.0 s in a free-space hold (Y -0.5 m in 3 s, then held 4 s)"
start: [2.0, -0.5]
duration: 8.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 4.0}                        # the hold: 3 s to 7 s
surface: null
force: measured     # ideal force sensor
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force, as free-space
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1
noise: true
sensor_faults:
  - {at: 4.0, samples: 333, signal: q, index: 0, value: .nan}
