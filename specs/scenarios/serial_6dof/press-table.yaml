# serial_6dof presses on a horizontal table (issue 12): compliant along the table's normal (z),
# stiff along x, y, orientation held. The pressing force comes from the force path Gf_d of (P-21).
name: press-table
description: "The tool descends 3 cm onto a table, presses with Gf_d = -100 N along z for 3 s, releases and lifts off; orientation held"
start: [0.5136, -0.1392, 0.2298, 1.0466, 2.4764, -1.0453]   # x, y, z [m]; rotation vector of the tool [rad]
duration: 11.0
path:
  - {duration: 2.0, delta: [0.0, 0.0, -0.0302, 0.0, 0.0, 0.0]}     # onto the table (0.2 mm into it)
  - {duration: 1.0}
  - {duration: 1.0, delta: [0.0, 0.0, -0.0008, 0.0, 0.0, 0.0], f_d: [0.0, 0.0, -100.0, 0.0, 0.0, 0.0]}  # press: 100 N compress the table 1 mm
  - {duration: 3.0}
  - {duration: 1.0, delta: [0.0, 0.0, 0.0008, 0.0, 0.0, 0.0], f_d: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}     # release
  - {duration: 0.5}
  - {duration: 1.5, delta: [0.0, 0.0, 0.0302, 0.0, 0.0, 0.0]}      # lift off
surface: 0.1998     # the table top, 3 cm below the start (z up: against gravity)
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.2}
force: measured
delay: 1
noise: true
substep: 5.0e-5     # the table's friction (slope μ Fn / v_slip on the tool's light tangential mode) is stiff:
                    # RK4 converges here (docs/benchmarks.md; ROS2 at 2.5e-4 s matches it too, `integrator: ros2`)
