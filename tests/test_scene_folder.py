import filecmp
import json
import shutil

import pytest

from tampnav_bench.errors import SceneError
from tampnav_bench.paths import committed_scenes_dir
from tampnav_bench.scenes.procgen import generate_house
from tampnav_bench.scenes.scene import build_scene, get_scene, load_scene


def _tree_equal(a, b):
    cmp = filecmp.dircmp(a, b)
    if cmp.left_only or cmp.right_only or cmp.diff_files or cmp.funny_files:
        return False
    return all(_tree_equal(a / d, b / d) for d in cmp.common_dirs)


def test_build_is_byte_identical(tmp_path):
    spec = generate_house(11, "tiny")
    a = build_scene(spec, tmp_path / "a" / spec.scene_id)
    b = build_scene(generate_house(11, "tiny"), tmp_path / "b" / spec.scene_id)
    filecmp.clear_cache()
    # shallow=False compares contents, not just sizes and mtimes
    for f in a.rglob("*"):
        if f.is_file():
            assert filecmp.cmp(f, b / f.relative_to(a), shallow=False), f
    assert _tree_equal(a, b)


def test_committed_tiny_scenes_match_their_generator(tmp_path):
    """The committed scenes are exactly what the current generator and builder produce."""
    committed = sorted(p for p in committed_scenes_dir().iterdir() if (p / "scene.json").exists())
    assert committed, "no committed scenes"
    for scene_dir in committed:
        man = json.loads((scene_dir / "scene.json").read_text())
        spec = generate_house(man["seed"], man["size"])
        fresh = build_scene(spec, tmp_path / spec.scene_id)
        assert json.loads((fresh / "scene.json").read_text()) == man, scene_dir.name


def test_load_committed_scene(tiny_scene):
    assert tiny_scene.scene_id == "house-gen-v1-tiny-s0000"
    assert len(tiny_scene.spec.rooms) == 2
    for obj in tiny_scene.spec.objects:
        assert obj.geoms and obj.geoms[0] == f"inst_{obj.instance_id}_vis"
        assert tiny_scene.roles[obj.geoms[0]] == f"object:{obj.instance_id}"


@pytest.fixture
def scene_copy(tmp_path, tiny_scene):
    dst = tmp_path / tiny_scene.scene_id
    shutil.copytree(tiny_scene.path, dst)
    return dst


def test_missing_file_is_named(scene_copy):
    victim = next((scene_copy / "assets" / "meshes").glob("*.obj"))
    victim.unlink()
    with pytest.raises(SceneError, match=victim.name):
        load_scene(scene_copy)


def test_corrupted_file_is_named(scene_copy):
    model = scene_copy / "model.xml"
    model.write_text(model.read_text()[:-50])
    with pytest.raises(SceneError, match=r"model\.xml.*corrupted"):
        load_scene(scene_copy)


def test_bad_manifest_is_named(scene_copy):
    (scene_copy / "scene.json").write_text("{not json")
    with pytest.raises(SceneError, match=r"scene\.json.*not valid JSON"):
        load_scene(scene_copy)


def test_not_a_scene_folder(tmp_path):
    with pytest.raises(SceneError, match="missing scene manifest"):
        load_scene(tmp_path)
    with pytest.raises(SceneError, match="does not exist"):
        load_scene(tmp_path / "nope")


def test_unknown_scene_id():
    with pytest.raises(SceneError, match="unknown scene"):
        get_scene("kitchen-of-dreams")


def test_every_generated_category_has_a_semantic_class():
    from tampnav_bench.scenes.categories import class_id
    from tampnav_bench.scenes.procgen.furniture import RECIPES

    for category in RECIPES:
        assert class_id(category) > 3  # after background and the structure classes


def test_cached_scene_of_another_generator_revision_is_rebuilt(tmp_path, monkeypatch):
    """house-gen-v2 scenes record their generator revision; a cached one of an older revision
    (e.g. built before L-shaped rooms) is rebuilt, not reused. v1 scenes record none."""
    monkeypatch.setenv("TAMPNAV_CACHE", str(tmp_path))
    sid = "house-gen-v2-tiny-s0007"
    scene = get_scene(sid)
    manifest = json.loads((scene.path / "scene.json").read_text())
    assert manifest["generator_revision"] == 2
    manifest["generator_revision"] = 1
    (scene.path / "scene.json").write_text(json.dumps(manifest))
    rebuilt = get_scene(sid)
    assert json.loads((rebuilt.path / "scene.json").read_text())["generator_revision"] == 2
    v1 = build_scene(generate_house(11, "tiny"), tmp_path / "v1")
    assert "generator_revision" not in json.loads((v1 / "scene.json").read_text())
