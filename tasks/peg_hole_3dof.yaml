# An 8 mm square-section peg (the IndustReal class) into a hole 0.15 mm wider and 3 mm deep, in the
# plane, with the peg's turn about the plane's normal as a third dof (x, y, rz). The hole's position is
# known to +-0.5 mm (more than three times the clearance) and its orientation to +-1 degree; friction
# 0.25. The peg starts above and to the left; the far side of the hole is a raised shoulder, the usual
# fixture stop, so that sliding along the near rim towards it the peg drops in.
name: peg-hole-3dof
summary: 8 mm peg into an 8.15 mm hole, position known to +-0.5 mm and +-1 degree, x y rz, friction 0.25
dofs: [x, y, rz]
moving:
  name: peg
  shape: box
  size: [0.008, 0.020, 0.008]
  position: [0.0, 0.010, 0.0]         # the part frame is the peg's bottom centre
environment:
  - {name: rim,      shape: box, size: [0.030, 0.003, 0.010], position: [-0.019075, -0.0015, 0.0]}
  - {name: shoulder, shape: box, size: [0.030, 0.008, 0.010], position: [0.019075, 0.001, 0.0]}
  - {name: bottom,   shape: box, size: [0.070, 0.010, 0.010], position: [0.0, -0.008, 0.0]}
workspace: {x: [-0.0035, 0.001], y: [-0.004, 0.003], rz: [-0.06, 0.06]}
start: {configuration: [-0.002, 0.001, 0.0], spread: [0.0003, 0.0003, 0.005]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0005, 0.0005, 0.0175], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.25
scale_length: 0.02
planning: {directions: 360}
