# A cube into a 3-D corner: the floor, a side wall and a back wall, three translations. The
# goal is the vertex where all three meet (a formation of three C-surfaces).
name: block-corner-3d
summary: Cube into a 3-D corner (floor, side wall, back wall), three translations
dofs: [x, y, z]
moving: {name: block, shape: box, size: [0.04, 0.04, 0.04], position: [0.02, 0.02, 0.02]}
environment:
  - {name: floor, shape: box, size: [0.2, 0.05, 0.2], position: [0.08, -0.025, 0.08]}
  - {name: wall, shape: box, size: [0.05, 0.2, 0.2], position: [-0.025, 0.08, 0.08]}
  - {name: back, shape: box, size: [0.2, 0.2, 0.05], position: [0.08, 0.08, -0.025]}
workspace: {x: [-0.005, 0.05], y: [-0.005, 0.05], z: [-0.005, 0.05]}
start: {configuration: [0.03, 0.03, 0.03], spread: [0.002, 0.002, 0.002]}
goal: {contacts: [floor, wall, back]}
uncertainty: {position: [0.003, 0.003, 0.003], force_magnitude: 0.5, force_angle: 0.17}
planning: {resolution: 0.5, directions: 360}
