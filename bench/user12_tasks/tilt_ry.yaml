# Insert a 10 mm wide tab down (-z) into a 10.25 mm slot while the wrist tilts about y.
# 0.7 mm chamfer on the right edge only. Position +-0.4 mm, tilt +-1 deg, friction 0.2.
name: tilt-ry
summary: 10 mm tab into 10.25 mm slot along -z with tilt about y
dofs: [x, z, ry]
moving:
  name: tab
  shape: box
  size: [0.010, 0.006, 0.024]
  position: [0.0, 0.0, 0.012]
environment:
  - {name: left,  shape: box, size: [0.030, 0.010, 0.005], position: [-0.020125, 0.0, -0.0025]}
  - name: right
    shape: convex
    vertices:
      - [0.005125, -0.005, -0.005]
      - [0.005125,  0.005, -0.005]
      - [0.035, -0.005, -0.005]
      - [0.035,  0.005, -0.005]
      - [0.035, -0.005, 0.0]
      - [0.035,  0.005, 0.0]
      - [0.005825, -0.005, 0.0]
      - [0.005825,  0.005, 0.0]
      - [0.005125, -0.005, -0.0007]
      - [0.005125,  0.005, -0.0007]
  - {name: bottom, shape: box, size: [0.070, 0.010, 0.010], position: [0.0, 0.0, -0.010]}
workspace: {x: [-0.003, 0.002], z: [-0.0062, 0.003], ry: [-0.10, 0.10]}
start: {configuration: [-0.0015, 0.0012, 0.0], spread: [0.0002, 0.0002, 0.004]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0004, 0.0004, 0.0175], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.2
scale_length: 0.024
planning: {directions: 360}
