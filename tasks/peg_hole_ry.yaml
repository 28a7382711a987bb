# The 8 mm peg of peg_hole_3dof in the vertical x-z plane: inserted down along z, turning about the
# horizontal axis y (dofs x, z, ry), the usual picture of a peg held by a wrist that tilts. The hole is
# 0.15 mm wider than the peg, its position known to +-0.5 mm and its tilt to +-1 degree; friction 0.25.
# A raised shoulder on the far side stops the peg as it slides along the near rim.
name: peg-hole-ry
summary: 8 mm peg into an 8.15 mm hole, inserted along z and tilting about y; position known to +-0.5 mm and
  +-1 degree, friction 0.25
dofs: [x, z, ry]
moving:
  name: peg
  shape: box
  size: [0.008, 0.008, 0.020]
  position: [0.0, 0.0, 0.010]         # the part frame is the peg's bottom centre
environment:
  - {name: rim,      shape: box, size: [0.030, 0.010, 0.003], position: [-0.019075, 0.0, -0.0015]}
  - {name: shoulder, shape: box, size: [0.030, 0.010, 0.008], position: [0.019075, 0.0, 0.001]}
  - {name: bottom,   shape: box, size: [0.070, 0.010, 0.010], position: [0.0, 0.0, -0.008]}
workspace: {x: [-0.0035, 0.001], z: [-0.004, 0.003], ry: [-0.12, 0.12]}
start: {configuration: [-0.002, 0.001, 0.0], spread: [0.0003, 0.0003, 0.005]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0005, 0.0005, 0.0175], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.25
scale_length: 0.02
planning: {directions: 360}
