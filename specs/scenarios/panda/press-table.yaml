# The Panda presses on a horizontal table: compliant along its normal (z), stiff along x, y,
# orientation held; the pressing force from the force path Gf_d of (P-21).
name: press-table
description: "The TCP descends 5 cm onto a table, presses with Gf_d = -50 N along z for 3 s, releases and lifts off; orientation held"
start: [0.4, 0.0, 0.3, 3.1416, 0.0, 0.0]      # TCP pointing down
duration: 11.0
path:
  - {duration: 2.0, delta: [0.0, 0.0, -0.0501, 0.0, 0.0, 0.0]}     # onto the table (0.1 mm into it)
  - {duration: 1.0}
  - {duration: 1.0, delta: [0.0, 0.0, -0.0004, 0.0, 0.0, 0.0], f_d: [0.0, 0.0, -50.0, 0.0, 0.0, 0.0]}   # press: 50 N compress the table 0.5 mm
  - {duration: 3.0}
  - {duration: 1.0, delta: [0.0, 0.0, 0.0004, 0.0, 0.0, 0.0], f_d: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}      # release
  - {duration: 0.5}
  - {duration: 1.5, delta: [0.0, 0.0, 0.0501, 0.0, 0.0, 0.0]}      # lift off
surface: 0.25       # the table top, 5 cm below the start
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.2}
force: measured
delay: 1
noise: true
substep: 1.0e-4     # the table's friction on the TCP's light tangential mode needs it
