# timber_crane_4dof presses a log on the ground through the grapple's tip (the plant's contact
# point, contact.touch_frame): the grapple hangs 1.3 m below {G}; compliant along z (the log's
# normal), stiff along x and y. The pressing force is Gf_d of (P-21) along z.
name: log-press
description: "The grapple's tip descends onto a log, presses it with Gf_d = -2000 N along z for 4 s, releases and lifts"
start: [6.0, 1.0, 0.0]        # {G} [m]; the grapple's tip hangs at z = -1.3 m
duration: 14.0
path:
  - {duration: 1.0}
  - {duration: 3.0, delta: [0.0, 0.0, -0.22]}                       # tip onto the log (20 mm into it: ≈ 220 N)
  - {duration: 1.0}
  - {duration: 1.5, delta: [0.0, 0.0, -0.02], f_d: [0.0, 0.0, -2000.0]}   # press
  - {duration: 4.0}
  - {duration: 1.5, delta: [0.0, 0.0, 0.02], f_d: [0.0, 0.0, 0.0]}        # release
  - {duration: 2.0, delta: [0.0, 0.0, 0.22]}                        # lift
surface: -1.50                # the log's top, along −gravity [m]
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.5}
force: measured
delay: 1
noise: true
