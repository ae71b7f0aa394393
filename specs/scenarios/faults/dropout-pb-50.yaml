# Issue 20, fault injection (docs/simulation.md, Fault injection): impedance-2 with a 1 s hold while
# pressing after the press-in, and one injected event in that hold. bench/faults.py runs it against
# the same scenario without the event.
name: dropout-pb-50
description: "A dropout (NaN) of pb[0] for 50 samples (150 ms) from 3.4 s while pressing at rest (impedance-2 with a 1 s hold after the press-in)"
start: [2.0, -0.5]
duration: 11.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 1.0}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force, as impedance-2
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1
noise: true
sensor_faults:
  - {at: 3.4, samples: 50, signal: pb, index: 0, value: .nan}
