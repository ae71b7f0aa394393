# timber_crane_4dof in free space: a 3-D slew-and-reach of the tip {G} with the grapple hanging.
name: free-move
description: "Free space: the tip slews 1.5 m sideways, reaches 1 m out and 0.5 m down, and comes back (3-D, grapple hanging)"
start: [6.0, 0.0, 0.0]        # x, y, z of {G} [m]
duration: 16.0
path:
  - {duration: 1.0}
  - {duration: 4.0, delta: [0.0, 1.5, 0.0]}      # slew
  - {duration: 4.0, delta: [1.0, 0.0, -0.5]}     # reach out and down
  - {duration: 1.0}
  - {duration: 5.0, delta: [-1.0, -1.5, 0.5]}    # back
surface: null
force: measured
delay: 1
noise: true
