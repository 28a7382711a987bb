"""Fillets of mesh parts (issue 10): below the tolerance a filleted part is planned as the sharp one;
above it the fillet is real geometry (or, where the exact splits cannot take it, refused in one line)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import ROOT
from pfplan.cli import main
from pfplan.errors import GeometryError, TaskError
from pfplan.fcl_scene import Scene
from pfplan.fillets import sharpen
from pfplan.geometry import mesh_info
from pfplan.pipeline import analyse
from pfplan.spec import load_task
from test_meshes import _assert_same_states_and_cgraph

_spec = importlib.util.spec_from_file_location("make_meshes", ROOT / "tasks" / "meshes" / "make_meshes.py")
make_meshes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_meshes)

#: the slot of tasks/peg_hole_2d.yaml as one counter-clockwise profile (x, y), extruded along z:
#: rim on the left (top at y = 0), shoulder on the right (top at y = 0.02), floor at y = -0.01
SLOT = [(-0.06, -0.03), (0.06, -0.03), (0.06, 0.02), (0.0052, 0.02), (0.0052, -0.01), (-0.0052, -0.01),
        (-0.0052, 0.0), (-0.06, 0.0)]
#: the peg (10 x 30 mm, its frame at the bottom centre)
PEG = [(-0.005, 0.0), (0.005, 0.0), (0.005, 0.03), (-0.005, 0.03)]


def _obj(solid, path: Path) -> Path:
    mesh = solid.to_mesh()
    v = np.asarray(mesh.vert_properties, float)[:, :3]
    f = np.asarray(mesh.tri_verts)
    path.write_text("\n".join([f"v {a:.10g} {b:.10g} {c:.10g}" for a, b, c in v]
                              + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]) + "\n")
    return path


def _task(folder: Path, peg_radius: float, slot_radius: float, segments: int = 8, **part_keys) -> Path:
    """tasks/peg_hole_2d.yaml with the peg and the slot as meshes, every edge along z rounded."""
    folder.mkdir(parents=True, exist_ok=True)
    _obj(make_meshes.prism(make_meshes.rounded_polygon(SLOT, slot_radius, segments), 0.03, -0.015), folder / "slot.obj")
    _obj(make_meshes.prism(make_meshes.rounded_polygon(PEG, peg_radius, segments), 0.02, -0.01), folder / "peg.obj")
    task = yaml.safe_load((ROOT / "tasks" / "peg_hole_2d.yaml").read_text())
    task.update(moving={"name": "peg", "shape": "mesh", "file": "peg.obj", **part_keys},
                environment=[{"name": "slot", "shape": "mesh", "file": "slot.obj", **part_keys}],
                goal={"region": {"y": [-0.0105, -0.009]}})
    (folder / "task.yaml").write_text(yaml.safe_dump(task))
    return folder / "task.yaml"


def _mesh(solid) -> tuple[np.ndarray, np.ndarray]:
    m = solid.to_mesh()
    return np.asarray(m.vert_properties, float)[:, :3], np.asarray(m.tri_verts, np.int64)


def test_a_small_fillet_is_merged_into_its_sharp_edge_and_its_deviation_is_the_geometric_one():
    r = 2e-5
    V, T = _mesh(make_meshes.prism(make_meshes.rounded_polygon(PEG, r, 8), 0.02, -0.01))
    V2, T2, fillets = sharpen(V, T, 5e-5)
    assert len(fillets) == 4 and all(f.merged for f in fillets)
    box = np.array([[x, y, z] for x in (-0.005, 0.005) for y in (0.0, 0.03) for z in (-0.01, 0.01)])
    assert len(V2) == 8 and len(T2) == 12
    assert np.abs(np.sort(V2.round(9), axis=0) - np.sort(box, axis=0)).max() < 1e-8  # manifold3d works in float32
    # a 90 deg fillet of radius r stands (sqrt 2 - 1) r from its sharp edge
    assert all(abs(f.deviation - (np.sqrt(2) - 1) * r) < 0.02 * r for f in fillets)


def test_a_rounded_box_corner_becomes_the_sharp_corner():
    import manifold3d

    r = 2e-5
    spheres = [manifold3d.Manifold.sphere(r, 24).translate([sx * (0.008 - r), sy * (0.006 - r), sz * (0.015 - r)])
               for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    V, T = _mesh(manifold3d.Manifold.batch_hull(spheres))
    V2, T2, fillets = sharpen(V, T, 5e-5)
    assert len(T) > 100 and [f.merged for f in fillets] == [True]  # all edges and corners: one fillet
    assert len(V2) == 8 and np.allclose(np.abs(V2), [0.008, 0.006, 0.015], atol=1e-8)


def test_a_filleted_peg_and_slot_below_the_tolerance_give_the_sharp_ones_states_and_cgraph(tmp_path):
    sharp = load_task(_task(tmp_path / "sharp", 0.0, 0.0))
    filleted = load_task(_task(tmp_path / "filleted", 2e-5, 2e-5))
    # the default tolerance: a tenth of the grid cell (resolution 0.25 x 1 mm)
    assert filleted.moving.fillet_tolerance == pytest.approx(2.5e-5)
    info = mesh_info(filleted.environment[0])
    assert info.file_triangles > 4 * len(info.triangles) and len(info.fillets) == 8  # 4 convex, 2+2 concave corners
    assert all(f.merged for f in info.fillets)
    _assert_same_states_and_cgraph(analyse(sharp), analyse(filleted))


def test_a_fillet_above_the_tolerance_is_kept_as_real_geometry(tmp_path):
    task = load_task(_task(tmp_path / "big", 2e-4, 0.0, segments=32))  # facets 10 um wide, edge 83 um off
    info = mesh_info(task.moving)
    assert len(info.fillets) == 4 and not any(f.merged for f in info.fillets)
    assert all("0.0828 mm off" in f.reason and "tolerance 0.025 mm" in f.reason for f in info.fillets)
    assert len(info.triangles) == info.file_triangles
    # the peg's bottom-left corner 30 um into the rim's top corner, diagonally: the sharp peg overlaps it,
    # the rounded one (its arc 83 um inside the sharp corner) does not
    q = np.array([[-0.0052 - 3e-5 + 0.005, -3e-5]])
    sharp = load_task(_task(tmp_path / "sharp", 0.0, 0.0))
    assert Scene.from_task(sharp).colliding_many(q).all()
    assert not Scene.from_task(task).colliding_many(q).any()
    assert len(analyse(task).cs.surfaces) > len(analyse(sharp).cs.surfaces)


def test_fillet_tolerance_zero_keeps_the_file_and_a_larger_one_merges_the_big_fillet(tmp_path):
    off = load_task(_task(tmp_path / "off", 2e-5, 0.0, fillet_tolerance=0))
    assert mesh_info(off.moving).fillets == () and len(mesh_info(off.moving).vertices) > 8
    raised = load_task(_task(tmp_path / "raised", 2e-4, 0.0, segments=32, fillet_tolerance=1e-4))
    assert [f.merged for f in mesh_info(raised.moving).fillets] == [True] * 4
    assert len(mesh_info(raised.moving).vertices) == 8


def test_check_prints_what_was_merged_and_what_was_kept(tmp_path, capsys):
    assert main(["check", str(_task(tmp_path / "a", 2e-5, 2e-5))]) == 0
    out = capsys.readouterr().out
    assert out.count("fillets (tolerance 0.025 mm): ") == 2
    assert "4 of 4 merged into sharp edges, 12 triangles left" in out
    assert "8 of 8 merged into sharp edges, 28 triangles left" in out
    assert out.count("fillet merged into its sharp edge: 8 narrow faces") == 12
    # a 90 deg fillet of radius r = 0.02 mm: its sharp edge stands r (sqrt 2 - 1) = 0.008284 mm off the
    # arc (the last digit printed, 0.00828 or 0.00829, depends on the CPU's floating-point kernels)
    offs = [float(x) for x in re.findall(r"the edge stands ([0-9.]+) mm off", out)]
    assert len(offs) == 12 and all(abs(x - 0.02 * (2 ** 0.5 - 1)) <= 1e-5 for x in offs)
    assert main(["check", str(_task(tmp_path / "b", 2e-4, 0.0, segments=32))]) == 0
    out = capsys.readouterr().out
    assert "0 of 4 merged" in out and out.count("fillet kept as real geometry") == 4
    assert "no face narrower than the fillet tolerance 0.025 mm" in out  # the sharp slot


def test_a_kept_fillet_the_splits_cannot_take_is_refused_naming_the_tolerance_to_raise(tmp_path, monkeypatch, capsys):
    """Concave fillets kept as curved geometry (2 x 32 facets): the exact splits need more than 64
    pieces (8 s) and CoACD (30 s) stands 0.11 mm out of the mesh. Here stand-ins keep the test short:
    the splits give up at once, CoACD gives the hull. One line saying what to set."""
    import pfplan.meshes as meshes

    def too_many(info, max_pieces=64):
        raise GeometryError(f"{info.path}: more than {max_pieces} convex pieces needed")

    monkeypatch.setattr(meshes, "exact_pieces", too_many)
    monkeypatch.setattr(meshes, "coacd_pieces", lambda info, threshold=0.02: (info.vertices,))
    path = _task(tmp_path / "c", 0.0, 2e-4, segments=32)
    assert main(["check", str(path)]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert re.search(r"its 8 fillets kept as real geometry would stand up to 0\.08\d* mm off their sharp edges: set "
                     r"the part's fillet_tolerance above that", err), err
    with pytest.raises(GeometryError):
        Scene.from_task(load_task(path))


@pytest.mark.parametrize("part, value, needle", [
    ({"name": "peg", "shape": "box", "size": [0.01, 0.03, 0.02], "fillet_tolerance": 1e-4},
     None, "moving.fillet_tolerance: not used by shape 'box' (only by mesh)"),
    (None, -1e-4, "moving.fillet_tolerance: expected a number >= 0.0, got -0.0001"),
    (None, "small", "moving.fillet_tolerance: expected a number, got 'small'"),
])
def test_a_bad_fillet_tolerance_is_one_line(tmp_path, part, value, needle):
    path = _task(tmp_path, 0.0, 0.0)
    task = yaml.safe_load(path.read_text())
    if part is not None:
        task["moving"] = part
    else:
        task["moving"]["fillet_tolerance"] = value
    path.write_text(yaml.safe_dump(task))
    with pytest.raises(TaskError) as err:
        load_task(path)
    assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_the_filleted_shipped_parts_are_merged_into_exactly_the_pieces_of_the_sharp_ones(tmp_path):
    """tasks/meshes/peg_filleted.obj and hole_block_filleted.obj (make_meshes.py --filleted) in the shipped
    mesh task: at the task's default tolerance (0.1 mm) the peg's rounded edges and chamfer corners (convex)
    and the hole's rounded inside edges (concave) merge into the pieces of peg.obj and hole_block.obj."""
    from pfplan.geometry import part_pieces

    task = yaml.safe_load((ROOT / "tasks" / "mesh_peg_hole.yaml").read_text())
    for part in [task["moving"], *task["environment"]]:
        part["file"] = str(ROOT / "tasks" / part["file"])
    sharp_path = tmp_path / "sharp.yaml"
    sharp_path.write_text(yaml.safe_dump(task))
    task["moving"]["file"] = str(ROOT / "tasks" / "meshes" / "peg_filleted.obj")
    task["environment"][0]["file"] = str(ROOT / "tasks" / "meshes" / "hole_block_filleted.obj")
    (tmp_path / "filleted.yaml").write_text(yaml.safe_dump(task))
    filleted, sharp = load_task(tmp_path / "filleted.yaml"), load_task(sharp_path)
    assert filleted.moving.fillet_tolerance == filleted.environment[0].fillet_tolerance == pytest.approx(1e-4)
    for a, b in ((filleted.moving, sharp.moving), (filleted.environment[0], sharp.environment[0])):
        info = mesh_info(a)
        assert info.file_triangles > 200 and [f.merged for f in info.fillets] == [True] * 4
        # bit for bit, in the same order (the dense grid has exact ties: corners 1e-18 m off changed the plan)
        pieces_a, pieces_b = part_pieces(a), part_pieces(b)
        assert len(pieces_a) == len(pieces_b) and all(np.array_equal(x, y) for x, y in zip(pieces_a, pieces_b))
