# Issue 20, fault injection (docs/simulation.md, Fault injection): impedance-2 with one injected event.
# bench/faults.py runs it against the same scenario without the event.
name: retune-moderate
description: "A moderate retune at 4.5 s while pressing: K_d,y x1.5 (the params block K_d; inside the rig's retune box; impedance-2)"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured     # ideal force sensor
spec_overrides:     # the ramp-tracking filter (E-30) on the measured force, as impedance-2
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
delay: 1
noise: true
retune:
  - {at: 4.5, params: {K_d: {scale: [1.0, 1.5]}}}
