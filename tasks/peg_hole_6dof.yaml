# A 12 mm square peg into a chamfered square blind hole, all six dofs (issue 9). The hole is
# 12.30 mm wide (0.30 mm diametral clearance, 0.15 mm per side), 10 mm deep, its rim chamfered
# 1 mm x 45 deg; a 40 x 40 mm block of four convex pieces mitred along the hole's diagonals
# (east, north, west, south: each a wall with its strip of chamfer) on a floor plate. The peg is
# 12 x 12 x 25 mm, its frame at the centre of its bottom face, so its rotations turn it about its
# tip. The hole's pose is known to +-1 mm (over three times the clearance) and +-1 deg about each
# axis; friction 0.3 (steel on steel, dry). The peg starts 2 mm above the hole's mouth. Goal: the
# peg on the floor of the hole (its tip at z = -0.010), at least 8 mm in (the floor is reachable only
# inside the hole, so touching it implies the depth). Planned in six dofs on demand
# (pfplan/on_demand/six_dof.py, the region by six_dof_goals.py): a sound plan of 1,013 PF-states; in
# Drake it reaches the goal in 96/100 damping, 98/100 stiffness and 94/100 hybrid trials of seed 1
# (BENCHMARKS.md, "The rim loop OO <-> cdO", 2026-12-24).
name: peg-hole-6dof
summary: 12 mm square peg into a 12.3 mm chamfered square hole, pose known to +-1 mm and +-1 deg, six dofs, friction 0.3
dofs: [x, y, z, rx, ry, rz]
moving:
  name: peg
  shape: box
  size: [0.012, 0.012, 0.025]
  position: [0.0, 0.0, 0.0125]        # the part frame is the peg's bottom centre
environment:
  - name: east                        # x >= 6.15 mm, mitred along the diagonals |y| <= x
    shape: convex
    vertices: [[0.00715, -0.00715, 0.0], [0.00715, 0.00715, 0.0], [0.02, -0.02, 0.0], [0.02, 0.02, 0.0],
               [0.00615, -0.00615, -0.001], [0.00615, 0.00615, -0.001], [0.00615, -0.00615, -0.01],
               [0.00615, 0.00615, -0.01], [0.02, -0.02, -0.01], [0.02, 0.02, -0.01]]
  - name: north
    shape: convex
    vertices: [[0.00715, 0.00715, 0.0], [-0.00715, 0.00715, 0.0], [0.02, 0.02, 0.0], [-0.02, 0.02, 0.0],
               [0.00615, 0.00615, -0.001], [-0.00615, 0.00615, -0.001], [0.00615, 0.00615, -0.01],
               [-0.00615, 0.00615, -0.01], [0.02, 0.02, -0.01], [-0.02, 0.02, -0.01]]
  - name: west
    shape: convex
    vertices: [[-0.00715, 0.00715, 0.0], [-0.00715, -0.00715, 0.0], [-0.02, 0.02, 0.0], [-0.02, -0.02, 0.0],
               [-0.00615, 0.00615, -0.001], [-0.00615, -0.00615, -0.001], [-0.00615, 0.00615, -0.01],
               [-0.00615, -0.00615, -0.01], [-0.02, 0.02, -0.01], [-0.02, -0.02, -0.01]]
  - name: south
    shape: convex
    vertices: [[-0.00715, -0.00715, 0.0], [0.00715, -0.00715, 0.0], [-0.02, -0.02, 0.0], [0.02, -0.02, 0.0],
               [-0.00615, -0.00615, -0.001], [0.00615, -0.00615, -0.001], [-0.00615, -0.00615, -0.01],
               [0.00615, -0.00615, -0.01], [-0.02, -0.02, -0.01], [0.02, -0.02, -0.01]]
  - {name: floor, shape: box, size: [0.040, 0.040, 0.005], position: [0.0, 0.0, -0.0125]}
workspace: {x: [-0.003, 0.003], y: [-0.003, 0.003], z: [-0.0105, 0.004],
            rx: [-0.05, 0.05], ry: [-0.05, 0.05], rz: [-0.05, 0.05]}
start: {configuration: [0.0, 0.0, 0.002, 0.0, 0.0, 0.0], spread: [0.0003, 0.0003, 0.0003, 0.005, 0.005, 0.005]}
goal: {contacts: [floor], region: {z: [-0.0105, -0.008]}}
uncertainty: {position: [0.001, 0.001, 0.001, 0.0175, 0.0175, 0.0175], force_magnitude: 0.5, force_angle: 0.17}
friction: 0.3
scale_length: 0.015
