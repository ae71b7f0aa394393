# serial_6dof presses on the table of press-table and slides along it (issue 12, no target): the
# table's friction, which Gf_d does not carry, has to come from the velocity error through K; at
# a point contact that error turns the wrist (the arm's inertia couples the tool's translation and
# rotation), and the normal force follows. docs/simulation.md, Torque arms.
name: slide-table
description: "As press-table, with a 10 cm slide along x while pressing with Gf_d = -100 N (friction μ = 0.2)"
start: [0.5136, -0.1392, 0.2298, 1.0466, 2.4764, -1.0453]
duration: 14.0
path:
  - {duration: 2.0, delta: [0.0, 0.0, -0.0302, 0.0, 0.0, 0.0]}     # onto the table (0.2 mm into it)
  - {duration: 1.0}
  - {duration: 1.0, delta: [0.0, 0.0, -0.0008, 0.0, 0.0, 0.0], f_d: [0.0, 0.0, -100.0, 0.0, 0.0, 0.0]}  # press
  - {duration: 2.0}
  - {duration: 2.0, delta: [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]}          # slide along x, pressing
  - {duration: 1.5}
  - {duration: 1.0, delta: [0.0, 0.0, 0.0008, 0.0, 0.0, 0.0], f_d: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}     # release
  - {duration: 1.0}
  - {duration: 1.5, delta: [0.0, 0.0, 0.0302, 0.0, 0.0, 0.0]}       # lift off
surface: 0.1998
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.2}
force: measured
delay: 1
noise: true
substep: 5.0e-5     # the table's friction (slope μ Fn / v_slip on the tool's light tangential mode) is stiff:
                    # RK4 converges here (docs/benchmarks.md; ROS2 at 2.5e-4 s matches it too, `integrator: ros2`)
