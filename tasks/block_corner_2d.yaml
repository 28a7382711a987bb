# The paper's example (Suarez & Basanez 1989, Fig. 2): a square block pushed into a corner,
# two translations. The floor is listed first, so its C-surface is "a" and the wall's is "b".
name: block-corner-2d
summary: Square block into a corner (the paper's example), translations x and y
dofs: [x, y]
moving:
  name: block
  shape: box
  size: [0.04, 0.04, 0.04]
  position: [0.02, 0.02, 0.0]     # the part frame is the block's lower-left corner (the paper's point A)
environment:
  - {name: floor, shape: box, size: [0.30, 0.05, 0.10], position: [0.12, -0.025, 0.0]}
  - {name: wall,  shape: box, size: [0.05, 0.30, 0.10], position: [-0.025, 0.12, 0.0]}
workspace: {x: [-0.01, 0.15], y: [-0.01, 0.15]}
start: {configuration: [0.10, 0.03], spread: [0.005, 0.005]}
goal: {contacts: [floor, wall]}
uncertainty: {position: [0.003, 0.003], force_magnitude: 0.5, force_angle: 0.17}
friction: 0.0
