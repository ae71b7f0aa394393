# timber_crane_4dof: a fast slew of the tip, stopped short, with the grapple left swinging below {G}.
name: slew-stop
description: "A fast 3 m slew of the tip in 2.5 s, stopped; the grapple swings on below {G} while the crane holds"
start: [6.0, -1.5, 0.0]
duration: 12.0
path:
  - {duration: 0.5}
  - {duration: 2.5, delta: [0.0, 3.0, 0.0]}
  - {duration: 9.0}
surface: null
force: measured
delay: 1
noise: true
