# Issue 20, fault injection (docs/simulation.md, Fault injection): impedance-2-estimated with one injected event.
# bench/faults.py runs it against the same scenario without the event.
name: glitch-pb
description: "One sample of pb[0] = 1.99 p_supply (37.81 MPa) at 4.5 s while pressing with the force estimated from the pressures (impedance-2-estimated)"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: estimated    # J⁻ᵀ(τ(pa, pb) − g(q)) (E-26), the paper's method
spec_overrides:     # the ramp-tracking filter (E-30) at 0.5 Hz, as impedance-2-estimated
  contact: {force_filter: {cutoff: 0.5, type: ramp, damping: 0.5}}
delay: 1
noise: true
sensor_faults:
  - {at: 4.5, samples: 1, signal: pb, index: 0, value: 3.78100e+07}   # 1.99 × 19 MPa
