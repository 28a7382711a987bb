# A rectangular peg (16 x 12 mm, tip chamfered 1 mm) into the chamfered rectangular blind hole
# (17 x 13 mm, 12 mm deep, rim chamfered 3 mm) of a block, both given as OBJ meshes made by
# tasks/meshes/make_meshes.py. The block is not convex: it is split into exact convex pieces
# (pfplan/meshes.py), never used as its hull. 0.5 mm clearance per side, the hole's position
# known to +-2 mm, three translations. The goal is an inserted depth: the peg's tip within
# 5 mm of the hole's floor (at z = -0.012), pressed on it.
name: mesh-peg-hole
summary: Rectangular peg into a chamfered blind hole, both CAD meshes, 0.5 mm clearance, +-2 mm uncertainty
dofs: [x, y, z]
moving: {name: peg, shape: mesh, file: meshes/peg.obj}     # frame: the peg's bottom centre
environment:
  - {name: block, shape: mesh, file: meshes/hole_block.obj}  # top face at z = 0, hole centred on x = y = 0
workspace: {x: [-0.003, 0.003], y: [-0.003, 0.003], z: [-0.0155, 0.002]}
start: {configuration: [0.0, 0.0, 0.001], spread: [0.0005, 0.0005, 0.0005]}
goal: {region: {z: [-0.0155, -0.010]}}
uncertainty: {position: [0.002, 0.002, 0.002], force_magnitude: 0.5, force_angle: 0.17}
friction: 0.0
planning: {resolution: 0.5, surface_step: 0.25, directions: 720}   # 720: a candidate within 1 deg of -z
