# excavator_3dof in free space: the bucket's teeth reach out and down while the bucket tilts,
# sweep back towards the machine, and return; x, z [m] and the pitch ry [rad] of {G}.
name: free-move
description: "Free space: the teeth reach 0.3 m out and 0.3 m down while the bucket tilts 0.1 rad, sweep 0.5 m back and 0.2 m up, and return"
start: [2.72, -0.99, 0.1]     # x, z of {G} [m], its pitch [rad] (boom 0.3, stick -1.4, bucket -1.0 rad)
duration: 13.0
path:
  - {duration: 1.0}
  - {duration: 3.0, delta: [0.3, -0.3, 0.1]}      # out and down (stick -0.96, bucket -1.34 rad)
  - {duration: 1.0}
  - {duration: 3.0, delta: [-0.5, 0.2, -0.2]}     # back towards the machine (stick -1.62, bucket -0.69 rad)
  - {duration: 1.0}
  - {duration: 3.0, delta: [0.2, 0.1, 0.1]}       # to the start
surface: null
force: measured
delay: 1
noise: true
