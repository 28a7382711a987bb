# Test fixture: the 2-dof block in a corner with its turn rz as a third dof (a small grid, for the
# default test run). A 40 mm block, the corner known to +-3 mm and +-1 degree, frictionless.
name: block-corner-rz
summary: Square block into a corner (floor, wall), x y rz
dofs: [x, y, rz]
moving: {name: block, shape: box, size: [0.04, 0.04, 0.04], position: [0.02, 0.02, 0.0]}
environment:
  - {name: floor, shape: box, size: [0.30, 0.05, 0.10], position: [0.12, -0.025, 0.0]}
  - {name: wall,  shape: box, size: [0.05, 0.30, 0.10], position: [-0.025, 0.12, 0.0]}
workspace: {x: [-0.004, 0.03], y: [-0.004, 0.03], rz: [-0.035, 0.035]}
start: {configuration: [0.02, 0.02, 0.0], spread: [0.002, 0.002, 0.005]}
goal: {contacts: [floor, wall]}
uncertainty: {position: [0.003, 0.003, 0.0175], force_magnitude: 0.5, force_angle: 0.17}
friction: 0.0
scale_length: 0.02
planning: {directions: 360}
