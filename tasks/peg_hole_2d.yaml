# A 10 mm peg into a 10.4 mm slot (0.4 mm clearance) whose position is known to +-1 mm:
# position control alone cannot find it. Two translations. The far side of the slot is a
# raised shoulder, the usual fixture stop: sliding along the near rim toward it, the peg
# drops into the slot, then slides down the shoulder's face to the bottom.
name: peg-hole-2d
summary: 10 mm peg into a slot with 0.4 mm clearance, position known to +-1 mm, start above and beside it
dofs: [x, y]
moving:
  name: peg
  shape: box
  size: [0.010, 0.030, 0.020]
  position: [0.0, 0.015, 0.0]         # the part frame is the peg's bottom centre
environment:
  - {name: rim,      shape: box, size: [0.0548, 0.010, 0.030], position: [-0.0326, -0.005, 0.0]}
  - {name: shoulder, shape: box, size: [0.0548, 0.030, 0.030], position: [0.0326, 0.005, 0.0]}
  - {name: bottom,   shape: box, size: [0.120, 0.020, 0.030], position: [0.0, -0.020, 0.0]}
workspace: {x: [-0.035, 0.004], y: [-0.012, 0.012]}
start: {configuration: [-0.020, 0.006], spread: [0.002, 0.002]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.001, 0.001], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.0
