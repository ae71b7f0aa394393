# serial_6dof in free space: a 3-D path of the tool point with orientation changes (issue 12).
name: free-space-6d
description: "Free space, 6-D task: the tool moves 17 cm in x, y, z while turning 0.3 rad about base z, then back across and 0.2 rad about base x"
start: [0.5136, -0.1392, 0.2298, 1.0466, 2.4764, -1.0453]   # x, y, z [m]; rotation vector of the tool [rad]
duration: 7.0
path:
  - {duration: 2.0, delta: [0.1, 0.1, 0.1, 0.0, 0.0, 0.3]}     # 17 cm and 0.3 rad about base z
  - {duration: 1.0}
  - {duration: 2.0, delta: [-0.1, 0.05, -0.05, 0.2, 0.0, 0.0]}  # 12 cm and 0.2 rad about base x
  - {duration: 2.0}
surface: null
force: measured
delay: 1            # one-sample computation delay
noise: true         # (no pressure transmitters on this arm: the encoders quantise)
substep: 1.0e-3     # no stiff part in free space: RK4 at 1 ms equals the converged run to 1e-10 rad (docs/benchmarks.md)
