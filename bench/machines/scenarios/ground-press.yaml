# excavator_3dof presses its bucket's teeth into the ground: compliant along z (the ground's
# normal), stiff along x and in pitch. The pressing force is Gf_d of (P-21) along z.
name: ground-press
description: "The teeth descend 0.53 m onto the ground, press it with Gf_d = -2000 N along z for 3 s, release and lift; x and pitch held"
start: [2.72, -0.99, 0.1]     # x, z of {G} [m], its pitch [rad]
duration: 13.0
path:
  - {duration: 1.0}
  - {duration: 3.0, delta: [0.0, -0.53, 0.0]}                             # onto the ground (20 mm into it)
  - {duration: 1.0}
  - {duration: 1.5, delta: [0.0, -0.02, 0.0], f_d: [0.0, -2000.0, 0.0]}   # press
  - {duration: 3.0}
  - {duration: 1.5, delta: [0.0, 0.02, 0.0], f_d: [0.0, 0.0, 0.0]}        # release
  - {duration: 2.0, delta: [0.0, 0.53, 0.0]}                              # lift
surface: -1.50                # the ground, along −gravity [m]
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.5}
force: measured
delay: 1
noise: true
