# A tilted start, where the turn is what makes the task hard: the 8 mm peg of peg_hole_3dof held
# 4 degrees off vertical right above its hole (0.15 mm clearance, friction 0.3). Whitney's analysis
# says wedging is possible once the tilt exceeds c/mu = 0.0184/0.3 = 3.5 degrees: pushed straight
# down the peg can wedge in the mouth. The hole's position is known to +-0.5 mm, its tilt to +-1 degree.
name: peg-tilt-3dof
summary: 8 mm peg tilted 4 degrees above an 8.15 mm hole, friction 0.3, position known to +-0.5 mm and +-1 degree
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
workspace: {x: [-0.0035, 0.001], y: [-0.004, 0.003], rz: [-0.12, 0.12]}
start: {configuration: [0.0, 0.001, 0.07], spread: [0.0003, 0.0003, 0.005]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0005, 0.0005, 0.0175], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.3
scale_length: 0.02
planning: {directions: 360}
