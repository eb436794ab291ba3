"""Resolving VLN-CE scene ids and their sidecars in a Habitat scene_datasets tree."""

from __future__ import annotations

import dataclasses

import pytest

from tampnav_bench.errors import SceneError
from tampnav_bench.scenes.importers.habitat_layout import resolve_scene, scene_name


@pytest.fixture
def tree(tmp_path):
    files = [
        "mp3d/zsNo4HB9uLZ/zsNo4HB9uLZ.glb",
        "mp3d/zsNo4HB9uLZ/zsNo4HB9uLZ.navmesh",
        "mp3d/zsNo4HB9uLZ/zsNo4HB9uLZ_semantic.ply",
        "mp3d/zsNo4HB9uLZ/zsNo4HB9uLZ.house",
        "mp3d/QUCTc6BB5sX/QUCTc6BB5sX.glb",
        "mp3d/QUCTc6BB5sX/QUCTc6BB5sX.house",  # semantic mesh missing
        "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb",
        "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.navmesh",
        "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.semantic.glb",
        "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.semantic.txt",
        "custom/room.obj",
    ]
    for f in files:
        p = tmp_path / f
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"x")
    return tmp_path


def test_mp3d_scene_with_all_sidecars(tree):
    s = resolve_scene(tree, "mp3d/zsNo4HB9uLZ/zsNo4HB9uLZ.glb")
    d = tree / "mp3d/zsNo4HB9uLZ"
    assert (s.name, s.dataset, s.mesh) == ("zsNo4HB9uLZ", "mp3d", d / "zsNo4HB9uLZ.glb")
    assert s.navmesh == d / "zsNo4HB9uLZ.navmesh"
    assert s.semantic_mesh == d / "zsNo4HB9uLZ_semantic.ply"
    assert s.semantic_annotations == d / "zsNo4HB9uLZ.house"
    assert s.has_semantics
    # habitat-lab's prefix is dropped; the result is the same files.
    pre = resolve_scene(tree, "data/scene_datasets/mp3d/zsNo4HB9uLZ/zsNo4HB9uLZ.glb")
    assert pre == dataclasses.replace(s, scene_id=pre.scene_id)


def test_partial_sidecars(tree):
    s = resolve_scene(tree, "mp3d/QUCTc6BB5sX/QUCTc6BB5sX.glb")
    assert s.navmesh is None and s.semantic_mesh is None
    assert s.semantic_annotations == tree / "mp3d/QUCTc6BB5sX/QUCTc6BB5sX.house"
    assert not s.has_semantics
    other = resolve_scene(tree, "custom/room.obj")
    assert (other.dataset, other.name, other.navmesh, other.has_semantics) == (
        "other", "room", None, False)


def test_hm3d_basis_scene(tree):
    s = resolve_scene(tree, "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb")
    d = tree / "hm3d/val/00800-TEEsavR23oF"
    assert (s.name, s.dataset) == ("TEEsavR23oF", "hm3d")
    assert s.navmesh == d / "TEEsavR23oF.basis.navmesh"
    assert (s.semantic_mesh, s.semantic_annotations) == (
        d / "TEEsavR23oF.semantic.glb", d / "TEEsavR23oF.semantic.txt")
    assert scene_name("TEEsavR23oF.basis.glb") == scene_name("TEEsavR23oF.glb") == "TEEsavR23oF"


def test_missing_mesh_names_path_and_suggests(tree):
    with pytest.raises(SceneError) as e:
        resolve_scene(tree, "mp3d/zsNo4HB9uLX/zsNo4HB9uLX.glb")
    msg = str(e.value)
    assert str(tree / "mp3d/zsNo4HB9uLX/zsNo4HB9uLX.glb") in msg
    assert "did you mean 'mp3d/zsNo4HB9uLZ'" in msg
    with pytest.raises(SceneError, match=r"did you mean 'hm3d/val/00800-TEEsavR23oF/"
                                         r"TEEsavR23oF.basis.glb'"):
        resolve_scene(tree, "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.glb")
    with pytest.raises(SceneError, match=r"did you mean 'hm3d/val/00800-TEEsavR23oF'"):
        resolve_scene(tree, "hm3d/val/TEEsavR23oF/TEEsavR23oF.basis.glb")
    with pytest.raises(SceneError, match=r"\. holds: custom, hm3d, mp3d"):
        resolve_scene(tree, "gibson/Allensville/Allensville.glb")


def test_bad_scene_ids_and_dirs(tree, tmp_path):
    for bad in ("../etc/passwd.glb", "/abs/x.glb", ""):
        with pytest.raises(SceneError, match="relative path"):
            resolve_scene(tree, bad)
    with pytest.raises(SceneError, match="does not exist"):
        resolve_scene(tmp_path / "nowhere", "mp3d/a/a.glb")
