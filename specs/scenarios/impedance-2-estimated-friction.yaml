# impedance-2-estimated with the friction-aware estimate (E-63), beyond the paper: a valve dither
# along the compliant axis reads the pistons' creep friction from the pressures' in-phase
# response while the tool stands; otherwise (E-31). Otherwise as impedance-2-estimated.
name: impedance-2-estimated-friction
description: "Force estimated from pressures, the friction read from a valve dither (E-63), beyond the paper: target impedance (Fig. 8), surface at Y = -0.75 m"
start: [2.0, -0.5]
duration: 10.0
path:
  - {duration: 3.0, delta: [0.0, -0.5]}
  - {duration: 3.0, delta: [0.5, 0.0]}
  - {duration: 3.0, delta: [0.0, 0.5]}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}   # k from the paper's evidence: docs/simulation.md, Environment
force: estimated_friction   # (E-31), and in creep the friction read from the dither (E-63)
spec_overrides:     # the ramp-tracking filter (E-30) at 0.5 Hz, as impedance-2-estimated; the dither at its
                    # defaults, written out: 0.1 of full valve command at 20.8 Hz (N = 16), along the compliant y,
                    # fading out above 0.08 m/s of tool speed
  contact:
    force_filter: {cutoff: 0.5, type: ramp, damping: 0.5}
    dither: {amplitude: 0.1, period_samples: 16, axis: y, speed: 0.08}
delay: 1            # one-sample computation delay, as on the real controller
noise: true
