"""``pfplan view``: the C-space page holds one point cloud and one named marker per SP.

The saved page (``Meshcat.StaticHtml``) replays the scene from base64 msgpack commands;
they are decoded here (a small msgpack reader, no browser) and checked against the
partition.
"""

from __future__ import annotations

import argparse
import base64
import re
import struct
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake")

from models import view  # noqa: E402
from pfplan import cli_view  # noqa: E402
from pfplan.errors import PlanFileError  # noqa: E402
from pfplan.pipeline import analyse  # noqa: E402
from pfplan.spec import load_task  # noqa: E402

TASKS = Path(__file__).resolve().parents[1] / "tasks"
BLOCK = TASKS / "block_corner_2d.yaml"

# msgpack ext codes of meshcat's typed arrays
_TYPED = {18: np.uint8, 21: "<i4", 22: "<u4", 23: "<f4"}


def _unpack(buf: bytes, i: int = 0):
    """Decode one msgpack value from ``buf`` at ``i``; return (value, next index)."""
    b = buf[i]
    i += 1
    if b <= 0x7F:
        return b, i
    if 0x80 <= b <= 0x8F:
        return _map(buf, i, b & 0x0F)
    if 0x90 <= b <= 0x9F:
        return _array(buf, i, b & 0x0F)
    if 0xA0 <= b <= 0xBF:
        n = b & 0x1F
        return buf[i:i + n].decode(), i + n
    if b >= 0xE0:
        return b - 0x100, i
    fixed = {0xC0: None, 0xC2: False, 0xC3: True}
    if b in fixed:
        return fixed[b], i
    sizes = {0xC4: 1, 0xC5: 2, 0xC6: 4, 0xD9: 1, 0xDA: 2, 0xDB: 4}
    if b in sizes:  # bin, str
        k = sizes[b]
        n = int.from_bytes(buf[i:i + k], "big")
        raw = buf[i + k:i + k + n]
        return (raw if b <= 0xC6 else raw.decode()), i + k + n
    if b in (0xC7, 0xC8, 0xC9):  # ext 8/16/32
        k = {0xC7: 1, 0xC8: 2, 0xC9: 4}[b]
        n = int.from_bytes(buf[i:i + k], "big")
        code = buf[i + k]
        return _ext(code, buf[i + k + 1:i + k + 1 + n]), i + k + 1 + n
    if 0xD4 <= b <= 0xD8:  # fixext
        n = 1 << (b - 0xD4)
        return _ext(buf[i], buf[i + 1:i + 1 + n]), i + 1 + n
    numbers = {0xCA: ">f", 0xCB: ">d", 0xCC: ">B", 0xCD: ">H", 0xCE: ">I", 0xCF: ">Q",
               0xD0: ">b", 0xD1: ">h", 0xD2: ">i", 0xD3: ">q"}
    if b in numbers:
        fmt = numbers[b]
        k = struct.calcsize(fmt)
        return struct.unpack(fmt, buf[i:i + k])[0], i + k
    if b in (0xDC, 0xDD, 0xDE, 0xDF):
        k = 2 if b in (0xDC, 0xDE) else 4
        n = int.from_bytes(buf[i:i + k], "big")
        return (_array if b in (0xDC, 0xDD) else _map)(buf, i + k, n)
    raise ValueError(f"msgpack byte 0x{b:02x} at {i - 1}")


def _map(buf, i, n):
    out = {}
    for _ in range(n):
        k, i = _unpack(buf, i)
        v, i = _unpack(buf, i)
        out[k] = v
    return out, i


def _array(buf, i, n):
    out = []
    for _ in range(n):
        v, i = _unpack(buf, i)
        out.append(v)
    return out, i


def _ext(code, data):
    if code in _TYPED:
        return np.frombuffer(data, dtype=_TYPED[code])
    return ("ext", code, data)


def commands(html: str) -> list[dict]:
    """The Meshcat commands replayed by a saved page, in order."""
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)', html)
    out = []
    for blob in blobs:
        value, _ = _unpack(base64.b64decode(blob))
        out.append(value)
    return out


def _points(cmd: dict) -> np.ndarray:
    """(k, 3) positions of a point-cloud ``set_object`` command."""
    geom = cmd["object"]["geometries"][0]
    return np.asarray(geom["data"]["attributes"]["position"]["array"]).reshape(-1, 3)


def _objects(html: str) -> dict[str, dict]:
    return {c["path"]: c for c in commands(html) if c.get("type") == "set_object"}


@pytest.fixture(scope="module")
def block():
    task = load_task(BLOCK)
    return task, analyse(task)


@pytest.fixture(scope="module")
def page(tmp_path_factory, block):
    out = tmp_path_factory.mktemp("view") / "block.html"
    code = cli_view.view(argparse.Namespace(task=str(BLOCK), html=str(out)),
                         wait=lambda: pytest.fail("--html must not wait"))
    assert code == 0
    return out.read_text()


def test_page_has_one_cloud_and_one_marker_per_sp(page, block):
    _, an = block
    objs = _objects(page)
    names = view.sp_names(an.partition)
    # DESIGN.md §3, the paper's corner: free space, the floor, the wall and the corner
    assert sorted(names) == ["OO", "a", "ab", "b"]
    for name in names:
        assert f"{view.CELLS}/{name}" in objs, name
        assert f"{view.SPS}/{name}/marker" in objs, name
        assert f"{view.SPS}/{name}/label" in objs, name
    clouds = sorted(p for p in objs if p.startswith(view.CELLS + "/"))
    assert clouds == sorted(f"{view.CELLS}/{n}" for n in names)
    for s in an.cs.surfaces:
        assert f"{view.SURFACES}/{s.letter}" in objs


def test_cloud_sizes_match_the_partition(page, block):
    _, an = block
    objs = _objects(page)
    part = an.partition
    total = 0
    for sp, name in zip(part.sps, view.sp_names(part)):
        pts = _points(objs[f"{view.CELLS}/{name}"])
        assert len(pts) == sp.cells == int(np.sum(part.sp_grid == sp.index))
        assert np.allclose(pts[:, 2], 0.0)
        total += len(pts)
    outside = int(np.sum(part.sp_grid < 0))
    if outside:
        total += len(_points(objs[view.OUTSIDE]))
    assert total == part.sp_grid.size
    for s in an.cs.surfaces:
        assert len(_points(objs[f"{view.SURFACES}/{s.letter}"])) == len(s.points)


def test_picture_is_about_a_metre_and_places_the_corner(page, block):
    task, an = block
    objs = _objects(page)
    pts = np.vstack([_points(c) for p, c in objs.items() if p.startswith(view.CELLS + "/")])
    extent = pts.max(axis=0) - pts.min(axis=0)
    assert 0.9 <= extent[:2].max() <= 1.01
    # the corner SP's cells lie where the configurations of its cells map to
    pic = view.picture_of(task)
    part = an.partition
    ab = view.sp_names(part).index("ab")
    want = pic.xyz(part.centres()[part.sp_grid.reshape(-1) == ab]).T
    got = _points(objs[f"{view.CELLS}/ab"])
    assert np.allclose(np.sort(got, axis=0), np.sort(want, axis=0), atol=1e-6)
    # the corner of the block is at q = 0: near the workspace's lower-left
    assert np.all(got.mean(axis=0)[:2] < -0.3)


def test_surface_points_are_dark_and_clouds_are_coloured(page, block):
    _, an = block
    objs = _objects(page)
    colours = {}
    for name in view.sp_names(an.partition):
        rgb = objs[f"{view.CELLS}/{name}"]["object"]["geometries"][0]["data"]["attributes"]["color"]["array"]
        colours[name] = tuple(np.asarray(rgb).reshape(-1, 3)[0])
    assert len(set(colours.values())) == len(colours)  # every SP its own colour
    s = an.cs.surfaces[0]
    rgb = objs[f"{view.SURFACES}/{s.letter}"]["object"]["geometries"][0]["data"]["attributes"]["color"]["array"]
    assert np.max(rgb) < 0.2


def test_summary_table_lists_every_sp_with_its_states(block):
    _, an = block
    table = view.summary_table(an)
    part = an.partition
    for sp, name in zip(part.sps, view.sp_names(part)):
        line = next(row for row in table.splitlines() if row.split()[0] == name)
        assert str(sp.cells) in line.split()
        for s in part.states:
            if s.sp == sp.index:
                assert s.name in line.split()
    assert sum(len(row.split()) - 2 for row in table.splitlines()[2:-1]) == len(part.states)


def test_sp_names_are_unique():
    from types import SimpleNamespace as NS

    part = NS(sps=[NS(name="a"), NS(name=""), NS(name="a"), NS(name="a")])
    assert view.sp_names(part) == ["a", "OO", "a_2", "a_3"]


def test_text_mesh_spells_something():
    from models.meshcat_text import text_mesh

    v, f = text_mesh("ab", view.LABEL_HEIGHT)
    assert v.shape[0] == 3 and f.shape[0] == 3 and f.shape[1] > 10
    assert f.max() < v.shape[1]
    assert np.allclose(v[2], 0.0)
    assert 0.5 * view.LABEL_HEIGHT < np.ptp(v[1]) <= 1.2 * view.LABEL_HEIGHT


def test_refuses_to_overwrite_a_non_html_file(tmp_path):
    victim = tmp_path / "notes.txt"
    victim.write_text("keep me")
    with pytest.raises(PlanFileError, match="refusing"):
        cli_view.view(argparse.Namespace(task=str(BLOCK), html=str(victim)))
    assert victim.read_text() == "keep me"
    with pytest.raises(PlanFileError, match="does not exist"):
        cli_view.view(argparse.Namespace(task=str(BLOCK), html=str(tmp_path / "nope" / "a.html")))


def test_live_view_waits_then_returns(capsys):
    waited = []
    code = cli_view.view(argparse.Namespace(task=str(BLOCK), html=None), wait=lambda: waited.append(1))
    assert code == 0 and waited == [1]
    assert "http://localhost:" in capsys.readouterr().out


def test_more_than_three_dof_is_refused():
    from types import SimpleNamespace as NS

    from pfplan.errors import TaskError

    task = NS(n=4, name="t", dofs=("x", "y", "z", "rz"))
    with pytest.raises(TaskError, match="2 or 3 dof"):
        view.picture_of(task)


def test_three_dof_uses_the_third_axis_scaled_by_L():
    """A synthetic 3-dof partition (x, y, rz): rz is drawn on z as an arc length L·rz."""
    from types import SimpleNamespace as NS

    from pydrake.geometry import Meshcat, MeshcatParams

    L = 0.05
    task = NS(n=3, name="synthetic", dofs=("x", "y", "rz"), rotational=(False, False, True), scale_length=L,
              workspace=((0.0, 0.1), (0.0, 0.1), (-1.0, 1.0)))
    shape = (4, 4, 4)
    grid = np.full(shape, 1)
    grid[0] = 0  # the contact SP: the slab x = 0
    origin, cell = np.array([0.0125, 0.0125, -0.75]), np.array([0.025, 0.025, 0.5])
    idx = np.indices(shape).reshape(3, -1).T
    part = NS(sps=[NS(index=0, name="a", label=3, cells=16), NS(index=1, name="", label=1, cells=48)],
              states=[], sp_grid=grid, origin=origin, cell=cell, centres=lambda: origin + idx * cell)
    surf = NS(letter="a", points=np.array([[0.0, 0.05, 0.0], [0.0, 0.05, 1.0]]))
    an = NS(task=task, partition=part, cs=NS(surfaces=[surf]))
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    view.show_cspace(an, meshcat)
    objs = _objects(meshcat.StaticHtml())
    a = _points(objs[f"{view.CELLS}/a"])
    assert len(a) == 16
    # scaled workspace: 0.1 x 0.1 x 2L = 0.1: every side 1 m in the picture
    assert np.allclose(a.min(axis=0), [-0.375, -0.375, -0.375]) and np.allclose(a.max(axis=0), [-0.375, 0.375, 0.375])
    free = _points(objs[f"{view.CELLS}/OO"])
    assert len(free) == 4  # free space thinned in 3-D: every other cell per axis (x = 2, y, z in {0, 2})
    s = _points(objs[f"{view.SURFACES}/a"])
    assert np.allclose(s[1] - s[0], [0.0, 0.0, L * 10.0])  # 1 rad -> L m -> x10 picture scale
    assert view.OUTSIDE not in objs


def test_every_axis_is_drawn_and_captioned_with_its_unit_and_range(page, block):
    _, an = block
    objs = _objects(page)
    for d in an.task.dofs:
        assert f"{view.AXES}/{d}/line" in objs and f"{view.AXES}/{d}/label" in objs, d
    assert view.axis_labels(an.task) == ["x (-10.0 to 150.0 mm)", "y (-10.0 to 150.0 mm)"]
    from types import SimpleNamespace as NS

    rot = NS(dofs=("x", "z", "ry"), rotational=(False, False, True),
             workspace=((0.0, 0.01), (-0.005, 0.0), (-0.02, 0.02)))
    assert view.axis_labels(rot) == ["x (0.0 to 10.0 mm)", "z (-5.0 to 0.0 mm)", "ry (-0.020 to 0.020 rad)"]


def test_a_turning_task_is_drawn_with_its_turn_on_the_third_axis():
    """tests/data/rotation/block_corner_rz.yaml (x, y, rz): its analysis is shared with
    tests/test_rotation_planning.py. The turn (±0.035 rad, L = 20 mm: 1.4 mm of arc against 34 mm of
    x and y) is stretched to half the picture; the block's two bottom edges on the floor are C-surfaces
    on either side of rz = 0, its bottom face on the floor the sheet at rz = 0 between them."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from conftest import analysis

    an = analysis(str(Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml"))
    task, part = an.task, an.partition
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    view.show_cspace(an, meshcat)
    objs = _objects(meshcat.StaticHtml())
    pic = view.picture_of(task)
    assert pic.stretch[2] > 10 and np.all(pic.stretch[:2] == 1.0)
    contact = []
    for sp, name in zip(part.sps, view.sp_names(part)):
        got = _points(objs[f"{view.CELLS}/{name}"])
        want = pic.xyz(part.sp_cells(sp.index)).T
        if sp.label != 1:
            assert np.allclose(got, want, atol=1e-6), name
            contact.append(got)
    contact = np.vstack(contact)
    assert np.ptp(contact[:, 2]) > 0.45  # the turn spans half the picture (less one cell)
    # the rz axis: from the workspace's lower corner along z only, captioned with its stretch
    line = objs[f"{view.AXES}/rz/line"]["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    a, b = np.asarray(line).reshape(2, 3)
    assert np.allclose((b - a)[:2], 0.0) and (b - a)[2] == pytest.approx(0.5 * view.SIZE, rel=1e-6)
    assert "longer than L*rz" in view.axis_labels(task, pic)[2]
    # cells drawn as cells, not specks: the point size is a cell of x or y in the picture
    size = objs[f"{view.CELLS}/{view.sp_names(part)[0]}"]["object"]["materials"][0]["size"]
    assert size == pytest.approx(part.cell[0] * pic.scale, rel=1e-6)
    floor = [s for s in an.cs.surfaces if s.part_name == "floor"]
    z = {(s.contact.moving.kind, s.contact.moving.index): _points(objs[f"{view.SURFACES}/{s.letter}"])[:, 2]
         for s in floor}
    edges = sorted((k for k in z if k[0] == "edge"), key=lambda k: z[k].mean())
    assert len(edges) == 2 and np.all(z[edges[0]] < 0) and np.all(z[edges[1]] > 0)
    face = [k for k in z if k[0] == "face"]
    assert len(face) == 1 and np.allclose(z[face[0]], 0.0, atol=1e-9)
