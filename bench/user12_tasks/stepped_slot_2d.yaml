# My fixture: a stepped slot. A 14 mm wide counterbore 4 mm deep, then the 10.3 mm slot,
# 7 mm deep. The pin is 10 mm wide. Position known to +-1.2 mm.
name: stepped-slot-2d
summary: 10 mm pin into a stepped slot (14 mm counterbore, 10.3 mm slot)
dofs: [x, y]
moving:
  name: pin
  shape: box
  size: [0.010, 0.025, 0.020]
  position: [0.0, 0.0125, 0.0]
environment:
  - {name: upper_left,  shape: box, size: [0.030, 0.004, 0.020], position: [-0.022, -0.002, 0.0]}
  - {name: upper_right, shape: box, size: [0.030, 0.004, 0.020], position: [0.022, -0.002, 0.0]}
  - {name: lower_left,  shape: box, size: [0.030, 0.007, 0.020], position: [-0.02015, -0.0075, 0.0]}
  - {name: lower_right, shape: box, size: [0.030, 0.007, 0.020], position: [0.02015, -0.0075, 0.0]}
  - {name: floor,       shape: box, size: [0.080, 0.010, 0.020], position: [0.0, -0.016, 0.0]}
workspace: {x: [-0.012, 0.012], y: [-0.013, 0.008]}
start: {configuration: [-0.004, 0.003], spread: [0.001, 0.001]}
goal: {contacts: [floor]}
uncertainty: {position: [0.0012, 0.0012], force_magnitude: 0.4, force_angle: 0.15}
friction: 0.1
