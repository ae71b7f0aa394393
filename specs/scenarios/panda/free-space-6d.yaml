# The Panda (specs/panda.yaml) in free space: a 3-D path of the TCP with orientation changes; the
# redundant joint held by the null-space posture.
name: free-space-6d
description: "Free space, 6-D task, 7 joints: the TCP moves 20 cm in x, y, z while turning 0.4 rad about base z, then back across and 0.3 rad about base y"
start: [0.307, 0.0, 0.487, 3.1416, 0.0, 0.0]      # the ready pose: TCP pointing down
duration: 7.0
path:
  - {duration: 2.0, delta: [0.1, 0.1, -0.15, 0.0, 0.0, 0.4]}
  - {duration: 1.0}
  - {duration: 2.0, delta: [-0.05, -0.15, 0.1, 0.0, 0.3, 0.0]}
  - {duration: 2.0}
surface: null
force: measured
delay: 1
noise: true
substep: 1.0e-3     # no stiff part in free space: RK4 at 1 ms equals the converged run to 1e-10 rad (docs/benchmarks.md)
