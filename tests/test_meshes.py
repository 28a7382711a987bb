"""Mesh parts (issue 10): a mesh is used as what it is, its file problems are one line, its pieces are cached."""

from __future__ import annotations

import time
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import yaml

from conftest import ROOT
from pfplan.cli import main
from pfplan.errors import GeometryError
from pfplan.fcl_scene import Scene
from pfplan.geometry import mesh_decomposition
from pfplan.meshes import decompose, deviation, exact_pieces, mesh_key, read_mesh
from pfplan.pipeline import analyse
from pfplan.spec import load_task

MESHES = ROOT / "tasks" / "meshes"
#: the slot of tasks/peg_hole_2d.yaml as three overlapping boxes (no two outer faces coplanar, so
#: their union is a clean manifold), and the same shape as one mesh
SLOT_BOXES = [
    {"name": "rim", "shape": "box", "size": [0.0548, 0.015, 0.030], "position": [-0.0326, -0.0075, 0.0]},
    {"name": "shoulder", "shape": "box", "size": [0.0548, 0.035, 0.030], "position": [0.0326, 0.0025, 0.0]},
    {"name": "bottom", "shape": "box", "size": [0.125, 0.020, 0.026], "position": [0.0, -0.020, 0.0]},
]
REGION = {"y": [-0.0105, -0.009]}  # the peg's bottom on the slot's floor (y = -0.01)


def _write_obj(solid, path: Path, scale: float = 1.0, drop: int = 0) -> Path:
    mesh = solid.to_mesh()
    v = np.round(np.asarray(mesh.vert_properties, float)[:, :3], 7) * scale
    f = np.asarray(mesh.tri_verts)[drop:]
    path.write_text("\n".join([f"v {a:.10g} {b:.10g} {c:.10g}" for a, b, c in v]
                              + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]) + "\n")
    return path


def _slot_solid():
    import manifold3d

    solid = None
    for p in SLOT_BOXES:
        box = manifold3d.Manifold.cube(p["size"], center=True).translate(p["position"])
        solid = box if solid is None else solid + box
    return solid


def _slot_tasks(tmp_path: Path) -> tuple[Path, Path]:
    base = yaml.safe_load((ROOT / "tasks" / "peg_hole_2d.yaml").read_text())
    _write_obj(_slot_solid(), tmp_path / "slot.obj")
    boxes = dict(base, environment=SLOT_BOXES, goal={"region": REGION})
    mesh = dict(base, environment=[{"name": "slot", "shape": "mesh", "file": "slot.obj"}], goal={"region": REGION})
    (tmp_path / "boxes.yaml").write_text(yaml.safe_dump(boxes))
    (tmp_path / "mesh.yaml").write_text(yaml.safe_dump(mesh))
    return tmp_path / "boxes.yaml", tmp_path / "mesh.yaml"


def _surface_key(s) -> tuple:
    """A C-surface by its geometry: world normal and the mean of its samples (to 0.1 mm)."""
    return tuple(np.round(s.contact_W, 3) + 0.0) + tuple(np.round(s.points.mean(axis=0) * 1e4) + 0.0)


def _assert_same_states_and_cgraph(boxes, mesh) -> None:
    """Two analyses of the same shape: their C-surfaces match by geometry, and their PF-states (by
    hypotheses, SP label, null force, goal) and CGraphs are the same (isomorphic, labels kept)."""
    assert len(mesh.cs.surfaces) == len(boxes.cs.surfaces) >= 4
    by_key = {_surface_key(s): s.letter for s in boxes.cs.surfaces}
    letter = {s.letter: by_key[_surface_key(s)] for s in mesh.cs.surfaces}  # mesh letter -> box letter
    assert sorted(letter.values()) == sorted(by_key.values())

    def hyp_name(an, h, rename):
        name = an.cs.hypotheses[h].name
        return name if name == "free" else "".join(sorted(rename.get(c, c) for c in name))

    def signature(an, s, rename):
        return (s.null_force, s.goal, tuple(sorted(hyp_name(an, h, rename) for h in s.hypotheses)),
                tuple(sorted(hyp_name(an, h, rename) for h in an.partition.sps[s.sp].hypotheses)))

    sig_b = sorted(map(repr, (signature(boxes, s, {}) for s in boxes.partition.states)))
    sig_m = sorted(map(repr, (signature(mesh, s, letter) for s in mesh.partition.states)))
    assert sig_m == sig_b
    assert sum(s.goal for s in mesh.partition.states) > 0

    def labelled(an, rename):
        g = nx.Graph(an.cgraph)
        nx.set_node_attributes(g, {s.name: repr(signature(an, s, rename)) for s in an.partition.states}, "sig")
        return g

    assert nx.is_isomorphic(labelled(boxes, {}), labelled(mesh, letter), node_match=lambda a, b: a["sig"] == b["sig"])


def test_a_mesh_and_the_same_shape_as_boxes_give_the_same_states_and_cgraph(tmp_path):
    boxes_file, mesh_file = _slot_tasks(tmp_path)
    _assert_same_states_and_cgraph(analyse(load_task(boxes_file)), analyse(load_task(mesh_file)))


def test_the_shipped_block_is_split_exactly_and_keeps_its_hole():
    info = read_mesh(MESHES / "hole_block.obj")
    assert info.watertight and not info.convex
    pieces = exact_pieces(info)
    assert 2 <= len(pieces) <= 16
    assert deviation(info, pieces) < 1e-8
    # the hole is empty: the peg's footprint goes down to the floor without touching any piece
    task = load_task(ROOT / "tasks" / "mesh_peg_hole.yaml")
    scene = Scene.from_task(task)
    inside = np.array([[0.0, 0.0, z] for z in np.linspace(-0.0149, 0.002, 40)])
    assert not scene.colliding_many(inside).any()
    assert scene.colliding_many(np.array([[0.0, 0.0, -0.0152], [0.002, 0.0, -0.009]])).all()


def test_a_convex_mesh_is_one_piece_and_its_features_merge_coplanar_triangles():
    task = load_task(ROOT / "tasks" / "mesh_peg_hole.yaml")
    scene = Scene.from_task(task)
    peg = scene.polytope(-1)
    assert len(peg.faces) == 10  # 6 sides of the box + 4 chamfer faces, from 20 triangles
    block = scene.polytope(0)
    top = [i for i, n in enumerate(block.normals) if n[2] > 0.999 and block.vertices[block.faces[i][0]][2] > -1e-9]
    assert len(top) == 1  # the top face, split between pieces, is one face of the part


def _mesh_task() -> dict:
    """The shipped mesh task as a mapping, its files made absolute (to be written elsewhere)."""
    task = yaml.safe_load((ROOT / "tasks" / "mesh_peg_hole.yaml").read_text())
    for part in [task["moving"], *task["environment"]]:
        part["file"] = str(ROOT / "tasks" / part["file"])
    return task


@pytest.mark.parametrize("content, needle", [
    (None, "expected an existing OBJ or STL file"),
    ("", "the mesh file is empty"),
    ("this is not a mesh\njust words\n", "no triangles"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "encloses no volume"),
])
def test_mesh_file_problems_are_one_line(tmp_path, capsys, content, needle):
    obj = tmp_path / "part.obj"
    if content is not None:
        obj.write_text(content)
    task = _mesh_task()
    task["environment"][0]["file"] = str(obj)
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(task))
    code = main(["check", str(path)])
    err = capsys.readouterr().err
    assert code != 0 and needle in err and len(err.strip().splitlines()) == 1, err


def test_a_file_that_is_not_obj_or_stl_is_refused_by_the_schema(tmp_path, capsys):
    (tmp_path / "part.step").write_text("ISO-10303-21;\n")
    task = _mesh_task()
    task["environment"][0]["file"] = str(tmp_path / "part.step")
    (tmp_path / "task.yaml").write_text(yaml.safe_dump(task))
    assert main(["check", str(tmp_path / "task.yaml")]) == 2
    err = capsys.readouterr().err
    assert "environment[0].file" in err and "OBJ or STL" in err and len(err.strip().splitlines()) == 1


def test_a_millimetre_mesh_with_scale_is_the_metre_mesh(tmp_path):
    import manifold3d

    solid = manifold3d.Manifold.cube([0.02, 0.01, 0.03], center=True)
    metres = read_mesh(_write_obj(solid, tmp_path / "m.obj"))
    mm = read_mesh(_write_obj(solid, tmp_path / "mm.obj", scale=1000.0), scale=0.001)
    assert np.allclose(mm.bounds, metres.bounds, atol=1e-12)
    assert np.allclose(mm.bounds, [[-0.01, -0.005, -0.015], [0.01, 0.005, 0.015]])
    assert mm.convex and mm.watertight


def test_a_mesh_with_a_missing_triangle_is_repaired_and_split_as_the_whole_one(tmp_path):
    holed = read_mesh(_write_obj(_slot_solid(), tmp_path / "holed.obj", drop=1))
    assert not holed.watertight and holed.repaired
    whole = read_mesh(_write_obj(_slot_solid(), tmp_path / "whole.obj"))
    a, b = exact_pieces(holed), exact_pieces(whole)
    assert sorted(len(p) for p in a) == sorted(len(p) for p in b)
    assert deviation(holed, a) < 1e-8


def test_pieces_that_stand_out_of_the_mesh_are_refused_in_one_line(tmp_path):
    info = read_mesh(MESHES / "hole_block.obj")
    hull_only = type(info)(path=info.path, vertices=info.vertices, triangles=info.triangles, watertight=True,
                           convex=True)  # a lie: the block's hull would fill the hole
    with pytest.raises(GeometryError) as err:
        decompose(hull_only, 1e-5)
    msg = str(err.value)
    assert "stand" in msg and "mm out of the mesh" in msg and "planning.mesh_tolerance" in msg and "\n" not in msg


def test_the_decomposition_is_cached_on_disk_by_file_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("PFPLAN_CACHE", str(tmp_path / "cache"))
    obj = tmp_path / "block.obj"
    obj.write_bytes((MESHES / "hole_block.obj").read_bytes())
    info = read_mesh(obj)
    key = mesh_key(str(obj), 1.0, 1e-5)
    first = decompose(info, 1e-5, key)
    assert not first.cached and (tmp_path / "cache" / "meshes" / f"{key}.npz").is_file()
    t0 = time.perf_counter()
    second = decompose(info, 1e-5, key)
    assert second.cached and time.perf_counter() - t0 < 0.5
    assert [p.tolist() for p in second.pieces] == [p.tolist() for p in first.pieces]
    obj.write_text(obj.read_text() + "# changed\n")
    assert mesh_key(str(obj), 1.0, 1e-5) != key  # other bytes, another entry


def test_check_prints_each_mesh_and_its_pieces(capsys):
    task = load_task(ROOT / "tasks" / "mesh_peg_hole.yaml")
    assert main(["check", str(ROOT / "tasks" / "mesh_peg_hole.yaml")]) == 0
    out = capsys.readouterr().out
    pieces = len(mesh_decomposition(task.environment[0]).pieces)
    assert "block:" in out and "36 triangles" in out and "watertight" in out and "not convex" in out
    assert f"{pieces} convex pieces (exact-split" in out and "out of the mesh" in out
    assert out.count("piece ") >= pieces


def test_a_short_run_of_the_slot_as_a_mesh_reaches_its_region_goal(tmp_path):
    """Default run: the 2-dof slot as one mesh (its pieces in Drake too), one damping trial, judged
    by the region (the peg's bottom on the floor) in the simulator's true pose."""
    pytest.importorskip("pydrake")
    _, mesh_file = _slot_tasks(tmp_path)
    _assert_one_damping_trial_succeeds(mesh_file, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["damping", "stiffness", "hybrid"])
def test_a_short_run_of_the_mesh_peg_hole_reaches_the_goal(tmp_path_factory, mode):
    """The shipped mesh task, planned once (minutes), then two trials per mode."""
    pytest.importorskip("pydrake")
    import json

    plan = tmp_path_factory.getbasetemp() / "mesh_peg_hole.plan.json"
    task = str(ROOT / "tasks" / "mesh_peg_hole.yaml")
    if not plan.is_file():
        assert main(["plan", task, "-o", str(plan)]) == 0
    out = tmp_path_factory.mktemp(mode) / "results.json"
    assert main(["simulate", task, "--plan", str(plan), "--mode", mode, "--trials", "2", "--seed", "5",
                 "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["successes"] == 2, res["runs"]


#: a stepped peg (CCW profile in x, y; extruded 20 mm along z): a 10 mm shank 40 mm long under a 20 mm
#: collar 5 mm tall. Not convex: its exact pieces are the shank and the collar's two overhangs.
STEPPED = [(-0.005, 0.0), (0.005, 0.0), (0.005, 0.04), (0.01, 0.04), (0.01, 0.045), (-0.01, 0.045), (-0.01, 0.04),
           (-0.005, 0.04)]


def _stepped_tasks(tmp_path: Path) -> tuple[Path, Path]:
    """The slot of tasks/peg_hole_2d.yaml (one mesh) with the stepped peg as a mesh, and with a plain
    10 x 40 mm box peg. The collar stays above the shoulder's top (y = 0.02) everywhere in the
    workspace (its bottom at y >= 0.028), so the two must plan alike."""
    import manifold3d

    slot = [(-0.06, -0.03), (0.06, -0.03), (0.06, 0.02), (0.0052, 0.02), (0.0052, -0.01), (-0.0052, -0.01),
            (-0.0052, 0.0), (-0.06, 0.0)]

    def prism(poly, height):
        return manifold3d.CrossSection([poly]).extrude(height).translate([0.0, 0.0, -height / 2])

    _write_obj(prism(slot, 0.03), tmp_path / "slot.obj")
    _write_obj(prism(STEPPED, 0.02), tmp_path / "stepped.obj")
    base = yaml.safe_load((ROOT / "tasks" / "peg_hole_2d.yaml").read_text())
    env = [{"name": "slot", "shape": "mesh", "file": "slot.obj"}]
    stepped = dict(base, moving={"name": "peg", "shape": "mesh", "file": "stepped.obj"}, environment=env,
                   goal={"region": REGION})
    box = dict(stepped, moving={"name": "peg", "shape": "box", "size": [0.01, 0.04, 0.02], "position": [0, 0.02, 0]})
    (tmp_path / "stepped.yaml").write_text(yaml.safe_dump(stepped))
    (tmp_path / "box.yaml").write_text(yaml.safe_dump(box))
    return tmp_path / "stepped.yaml", tmp_path / "box.yaml"


def test_a_non_convex_moving_mesh_is_its_pieces_and_plans_as_the_same_peg_without_its_collar(tmp_path):
    stepped_file, box_file = _stepped_tasks(tmp_path)
    stepped = load_task(stepped_file)
    assert len(mesh_decomposition(stepped.moving).pieces) >= 2
    scene = Scene.from_task(stepped)
    assert len(scene.moving) >= 2
    # the collar is there: beside the shoulder's far end (x = 0.06), lowered past its top (y = 0.02), the
    # collar's overhang hits it where the shank and the box peg pass free (out of the workspace)
    low = np.array([[0.069, -0.025], [0.069, -0.015]])
    assert scene.colliding_many(low).tolist() == [True, False]
    assert not Scene.from_task(load_task(box_file)).colliding_many(low[:1]).any()
    _assert_same_states_and_cgraph(analyse(load_task(box_file)), analyse(stepped))


def test_a_short_run_of_a_non_convex_moving_mesh_reaches_its_region_goal(tmp_path):
    """Drake: each convex piece of the stepped peg is a compliant hydroelastic geometry on the one body."""
    pytest.importorskip("pydrake")
    stepped_file, _ = _stepped_tasks(tmp_path)
    _assert_one_damping_trial_succeeds(stepped_file, tmp_path)


def _assert_one_damping_trial_succeeds(task_file, tmp_path):
    """``pfplan simulate TASK --mode damping --trials 1 --seed 3`` exits 0 and its trial reaches the goal."""
    import json

    out = tmp_path / "results.json"
    assert main(["simulate", str(task_file), "--mode", "damping", "--trials", "1", "--seed", "3",
                 "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["successes"] == 1, res["runs"][0]
