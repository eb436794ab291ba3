"""MP3D .house + _semantic.ply and HM3D .semantic.txt + .semantic.glb readers (synthetic files
written here from the documented formats; no real scan is available)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from tampnav_bench.errors import SceneError
from tampnav_bench.scenes.importers.semantics import (
    _srgb_to_linear8,
    read_hm3d_semantics,
    read_hm3d_txt,
    read_house,
    read_mp3d_semantics,
    read_semantics,
)

Z5 = "0 0 0 0 0"
BOX = "0 0 0 4 4 3"


def _house_text(objects=None, extra="", n_objects=None) -> str:
    objects = objects if objects is not None else [(0, 0, 0), (1, 0, 1), (2, 1, 2), (3, 1, -1)]
    n_obj = len(objects) if n_objects is None else n_objects
    lines = [
        "ASCII 1.1",
        f"H house_x - 0 1 0 0 2 {n_obj} 3 2 1 1  {Z5}  {BOX}  {Z5}",
        f"L 0 2 -  2 2 1  {BOX}  {Z5}",
        "R 0 0 0 0 b  1 1 0  0 0 0 2 4 3  2.5  0 0 0 0",
        "R 1 0 0 0 k  3 1 0  2 0 0 4 4 3  2.5  0 0 0 0",
        "P 0 0 1 -  2 1 0 2 2 2  0 0 0 0",
        f"P pano0 0 0 0  1 1 1.5  {Z5}",
        "C 0 3 chair 3 chair 0 0 0 0 0",
        "C 1 5 dining#table 5 table 0 0 0 0 0",
        "C 2 40 kitchen#cabinet 7 cabinet 0 0 0 0 0",
    ]
    for i, r, c in objects:
        lines.append(f"O {i} {r} {c}  1 1 0.5  1 0 0  0 1 0  0.3 0.3 0.5  0 0 0 0 0 0 0 0")
    lines += [f"E 0 0 17 0.5  1 1 0.5  {BOX}  {Z5}", f"E 1 1 18 0.5  1 1 0.5  {BOX}  {Z5}"]
    return "\n".join(lines) + "\n" + extra


def _ply(path, object_ids, encoding="binary"):
    """A strip of triangles, one object id per face, written by trimesh (face property)."""
    n = len(object_ids)
    verts = np.array([[i, j, 0.0] for i in range(n + 1) for j in (0, 1)], dtype=float)
    faces = np.array([[2 * i, 2 * i + 2, 2 * i + 1] for i in range(n)])
    m = trimesh.Trimesh(verts, faces, process=False)
    m.face_attributes["object_id"] = np.asarray(object_ids, dtype=np.int32)
    path.write_bytes(m.export(file_type="ply", encoding=encoding))
    return faces


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_mp3d_house_and_ply(tmp_path, encoding):
    house = tmp_path / "x.house"
    house.write_text(_house_text())
    ply = tmp_path / "x_semantic.ply"
    ids = [0, 0, 1, 2, 2, 2, 3, -1]
    faces = _ply(ply, ids, encoding)
    sem = read_semantics(house, ply)
    assert sem.dataset == "mp3d" and sem.up == "z"
    assert [(r.id, r.label, r.level) for r in sem.regions] == [(0, "bedroom", 0),
                                                              (1, "kitchen", 0)]
    chair, table, cab, none = (sem.instance(i) for i in range(4))
    assert (chair.category, chair.category_index, chair.region) == ("chair", 3, 0)
    assert (table.category, table.raw_category) == ("table", "dining table")
    assert (cab.category, cab.raw_category, cab.region) == ("cabinet", "kitchen cabinet", 1)
    assert (none.category, none.category_index) == ("unlabeled", 41)
    assert cab.faces.tolist() == [3, 4, 5]
    assert cab.vertices.tolist() == sorted(set(faces[3:6].ravel().tolist()))
    assert sem.face_instance.tolist() == ids
    # Habitat frame: z-up scan rotated to y-up.
    hv = sem.vertices_habitat()
    assert np.allclose(hv[:, 1], sem.vertices[:, 2]) and np.allclose(hv[:, 2], -sem.vertices[:, 1])


def test_mp3d_ply_errors(tmp_path):
    house = tmp_path / "x.house"
    house.write_text(_house_text())
    ply = tmp_path / "x_semantic.ply"
    _ply(ply, [0, 9])
    with pytest.raises(SceneError, match=r"x_semantic\.ply: faces carry object_id \[9\]"):
        read_mp3d_semantics(house, ply)
    m = trimesh.Trimesh(np.eye(3), [[0, 1, 2]], process=False)
    ply.write_bytes(m.export(file_type="ply"))
    with pytest.raises(SceneError, match="no 'object_id'"):
        read_mp3d_semantics(house, ply)
    ply.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n")
    with pytest.raises(SceneError, match="x_semantic.ply"):
        read_mp3d_semantics(house, ply)
    with pytest.raises(SceneError, match="not found"):
        read_mp3d_semantics(house, tmp_path / "missing.ply")


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda t: t.replace("ASCII 1.1", "BINARY"), r"x\.house:1: not an MP3D"),
        (lambda t: t.replace("R 1 0 0 0 k", "R 1 0 0 0 q"), r"x\.house:5: unknown region label"),
        (lambda t: t.replace("C 1 5 dining#table 5 table 0 0 0 0 0", "C 1 5 dining#table 5"),
         r"x\.house:9: C record has 5 fields, expected 11"),
        (lambda t: t.replace("O 2 1 2  1 1 0.5", "O 2 1 2  1 one 0.5"),
         r"x\.house:13: malformed O record \(field 5 is 'one'"),
        (lambda t: t + "Q 1 2 3\n", r"x\.house:17: unknown record type 'Q'"),
        (lambda t: t.replace("P 0 0 1 -  2 1 0 2 2 2  0 0 0 0", "P 0 0 1 -  2 1"),
         r"x\.house:6: P record has 7 fields"),
        (lambda t: t.replace("O 3 1 -1", "O 3 1 7"), r"x\.house:14: object 3 names category 7"),
        (lambda t: t.replace("O 3 1 -1", "O 3 5 -1"), r"x\.house:14: object 3 names region 5"),
    ],
)
def test_house_malformed_lines(tmp_path, mutate, match):
    house = tmp_path / "x.house"
    house.write_text(mutate(_house_text()))
    with pytest.raises(SceneError, match=match):
        read_house(house)


def test_house_counts_must_match(tmp_path):
    house = tmp_path / "x.house"
    house.write_text(_house_text(n_objects=5))
    with pytest.raises(SceneError, match="announces 5 objects, file has 4"):
        read_house(house)


# ------------------------------------------------------------------ HM3D

TXT = """HM3D Semantic Annotations
1,FF0000,"chair",0
2,00FF00,"table, dining",1

3,0000FF,"lamp",1
"""


def _colored_glb(path, colors, shift=3.0):
    """One box per colour (8 vertices, 12 faces each), in a two-node scene."""
    scene = trimesh.Scene()
    for k, c in enumerate(colors):
        box = trimesh.creation.box()
        box.visual.vertex_colors = [*c, 255]
        tf = trimesh.transformations.translation_matrix([k * shift, 0, 0])
        scene.add_geometry(box, node_name=f"n{k}", transform=tf)
    path.write_bytes(scene.export(file_type="glb"))


def test_hm3d_txt_and_glb(tmp_path):
    txt = tmp_path / "s.semantic.txt"
    txt.write_text(TXT)
    glb = tmp_path / "s.semantic.glb"
    _colored_glb(glb, [(255, 0, 0), (0, 255, 0), (0, 0, 255), (0, 255, 0), (9, 9, 9)])
    sem = read_semantics(txt, glb)
    assert sem.dataset == "hm3d" and sem.up == "y" and sem.color_space == "srgb"
    assert [r.id for r in sem.regions] == [0, 1]
    assert [i.id for i in sem.instances] == [0, 1, 2, 3]
    unknown, chair, table, lamp = sem.instances
    assert (table.category, table.region, table.color) == ("table, dining", 1, (0, 255, 0))
    assert unknown.category == "Unknown"
    assert len(chair.faces) == 12 and len(table.faces) == 24 and len(unknown.faces) == 12
    assert len(table.vertices) == 16
    # The green boxes are the second and fourth: x near 3 and 9.
    xs = sem.vertices[table.vertices, 0]
    assert set(np.round(xs, 3).tolist()) == {2.5, 3.5, 8.5, 9.5}
    assert np.all(np.isin(sem.face_instance, [0, 1, 2, 3]))
    assert len(lamp.faces) == 12 and lamp.color == (0, 0, 255)
    assert np.bincount(sem.face_instance).tolist() == [12, 12, 24, 12]


def test_hm3d_linear_vertex_colours(tmp_path):
    """glTF colours are linear: the GLB holds the hex (sRGB) colours converted, as Habitat's."""
    txt = tmp_path / "s.semantic.txt"
    txt.write_text(TXT + '4,1A0B05,"dark rug",1\n')
    lin = _srgb_to_linear8(np.array([[255, 0, 0], [0, 255, 0], [0x1A, 0x0B, 0x05]]))
    assert lin[2].tolist() == [3, 1, 0]  # far from its sRGB value
    glb = tmp_path / "s.semantic.glb"
    _colored_glb(glb, [tuple(c) for c in lin.tolist()])
    sem = read_hm3d_semantics(txt, glb)
    assert sem.color_space == "linear"
    assert np.bincount(sem.face_instance, minlength=5).tolist() == [0, 12, 12, 0, 12]


@pytest.mark.parametrize(
    "line,match",
    [
        ('4,GG0000,"x",0', r"s\.semantic\.txt:6: expected id,HEXCOLOR"),
        ("4,FF0000,x,0", r":6: expected id,HEXCOLOR"),
        ('4,FF0000,"x"', r":6: expected id,HEXCOLOR"),
        ('1,FF0000,"x",0', r":6: instance id 1 already on line 2"),
    ],
)
def test_hm3d_malformed_lines(tmp_path, line, match):
    txt = tmp_path / "s.semantic.txt"
    txt.write_text(TXT + line + "\n")
    with pytest.raises(SceneError, match=match):
        read_hm3d_txt(txt)


def test_hm3d_header_and_glb_errors(tmp_path):
    txt = tmp_path / "s.semantic.txt"
    txt.write_text(TXT.replace("HM3D Semantic Annotations", "id,color,name,region"))
    with pytest.raises(SceneError, match=r"s\.semantic\.txt:1: header"):
        read_hm3d_txt(txt)
    txt.write_text(TXT)
    glb = tmp_path / "s.semantic.glb"
    glb.write_bytes(trimesh.creation.box().export(file_type="glb"))
    with pytest.raises(SceneError, match="no per-vertex colours"):
        read_hm3d_semantics(txt, glb)
    glb.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    with pytest.raises(SceneError, match=r"s\.semantic\.glb: cannot read GLB"):
        read_hm3d_semantics(txt, glb)
    with pytest.raises(SceneError, match="unknown semantic annotation type"):
        read_semantics(tmp_path / "a.json", glb)
