# A 40 mm cube into a corner of three walls (floor, side wall, back wall), all six dofs: the 3-D
# corner of block_corner_3d.yaml with the cube free to turn. The corner's pose is known to +-3 mm
# and +-1 deg about each axis, friction 0.2. The goal is the vertex where all three walls meet:
# the cube touching all three (pressed into the corner it lies flat on each).
name: cube-corner-6dof
summary: 40 mm cube into a three-wall corner, pose known to +-3 mm and +-1 deg, six dofs, friction 0.2
dofs: [x, y, z, rx, ry, rz]
moving: {name: cube, shape: box, size: [0.04, 0.04, 0.04], position: [0.02, 0.02, 0.02]}
environment:
  - {name: floor, shape: box, size: [0.2, 0.05, 0.2], position: [0.08, -0.025, 0.08]}
  - {name: wall, shape: box, size: [0.05, 0.2, 0.2], position: [-0.025, 0.08, 0.08]}
  - {name: back, shape: box, size: [0.2, 0.2, 0.05], position: [0.08, 0.08, -0.025]}
workspace: {x: [-0.005, 0.05], y: [-0.005, 0.05], z: [-0.005, 0.05],
            rx: [-0.1, 0.1], ry: [-0.1, 0.1], rz: [-0.1, 0.1]}
start: {configuration: [0.03, 0.03, 0.03, 0.0, 0.0, 0.0], spread: [0.002, 0.002, 0.002, 0.01, 0.01, 0.01]}
goal: {contacts: [floor, wall, back]}
uncertainty: {position: [0.003, 0.003, 0.003, 0.0175, 0.0175, 0.0175], force_magnitude: 0.5, force_angle: 0.17}
friction: 0.2
