"""The on-demand partition (DESIGN.md §11): PF-states found around where the task can go.

Three steps, one module each, behind the planner's :class:`~pfplan.state_space.StateSpace`:

* :mod:`~pfplan.on_demand.discovery` samples the C-obstacle boundary block by block, only
  where a label is asked for, and names each sample by its feature pair (basic contacts);
* :mod:`~pfplan.on_demand.labelling` decides ``h in P(q_hat)`` from the contacts' constraints
  ``g_k(q) = 0`` / ``g_j(q) <= 0``: a small LP over the box ``q_hat ± U`` (and, for many
  configurations of a translational task, the same sets grown by the box as half-spaces);
  with one turn among the dofs :mod:`~pfplan.on_demand.slices` decides it slice by slice in the
  turn (at a fixed turn the constraints are affine in the translations);
* :mod:`~pfplan.on_demand.exploration` grows the SPs outward from the start region, labels
  them, and builds their PF-states (force states from the normal cones, analytically) and
  the CGraph and transitions over what it explored (:mod:`~pfplan.on_demand.space`).

With all six dofs, :mod:`~pfplan.on_demand.rotation_slices` labels slice by slice in a rotation
lattice (each part's C-obstacle at a fixed rotation is the exact hull of :mod:`~pfplan.on_demand.minkowski`;
pieces and box tests in :mod:`~pfplan.on_demand.pieces`) and :mod:`~pfplan.on_demand.rotation_explore`
explores those labels and their SPs from the start; :mod:`~pfplan.on_demand.merged_labels` merges their
feature-pair hypotheses into ones a sensor tells apart, and :mod:`~pfplan.on_demand.six_dof` builds the
PF-states, CGraph and operators over them (goals by contacts only so far).

Box and convex parts only, and translational dofs or two translations and one turn: each
part's C-obstacle is then one convex polytope (at each turn), so the labels are exact (with a
turn, up to the slices' spacing in it).
"""
