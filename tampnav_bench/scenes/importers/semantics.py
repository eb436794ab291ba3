"""Semantic annotations of real scans: MP3D ``.house`` + ``_semantic.ply``, HM3D ``.semantic.*``.

Output, whatever the dataset: a :class:`SceneSemantics` with the semantic mesh (vertices and
triangles as stored), the regions (rooms) and the object instances, each instance naming its
category, its region and the faces and vertices of the semantic mesh that belong to it.

MP3D (``house_segmentations`` as Habitat ships them, format from Matterport's
``data_organization.md`` and its reader ``mpview/mp.cpp``): the ``.house`` file is ASCII, a
first line ``ASCII 1.1`` then one record per line, its letter first::

    H name label #images #panoramas #vertices #surfaces #segments #objects #categories
      #regions #portals #levels 0 0 0 0 0 xlo ylo zlo xhi yhi zhi 0 0 0 0 0
    L level_index #regions label px py pz xlo ylo zlo xhi yhi zhi 0 0 0 0 0
    R region_index level_index 0 0 label px py pz xlo ylo zlo xhi yhi zhi height 0 0 0 0
    P portal_index region0 region1 label xlo ylo zlo xhi yhi zhi 0 0 0 0     (portal)
    P name panorama_index region_index 0 px py pz 0 0 0 0 0                    (panorama)
    S …  V …  I …  (surfaces, vertices, images: not needed here)
    C category_index category_mapping_index category_mapping_name mpcat40_index mpcat40_name
      0 0 0 0 0                                  ('#' stands for a space in names)
    O object_index region_index category_index px py pz a0x a0y a0z a1x a1y a1z r0 r1 r2 0…
    E segment_index object_index id area px py pz xlo ylo zlo xhi yhi zhi 0 0 0 0 0

A region's label is one letter (``b`` bedroom, ``k`` kitchen, …; the table below is
Matterport's). The ``_semantic.ply`` carries a per-face ``object_id`` that is the ``.house``
object index; both are in the scan's original frame, z up (Habitat's ``.glb`` is the same scan
rotated to y up: ``(x, y, z) → (x, z, −y)``; in tampnav's MuJoCo frame the scan frame is kept
as is). An object without category gets mpcat40's own ``unlabeled`` (index 41).

HM3D: ``ID.semantic.txt`` is a header line containing ``HM3D Semantic Annotations`` then one
line per instance ``id,HEXCOLOR,"category name",region_id`` (the name may hold commas, so the
quotes delimit it); ``ID.semantic.glb`` colours each vertex with its instance's colour (y up).
Instance 0 is ``Unknown`` (as in habitat-sim); vertices whose colour no line names belong to
it. glTF vertex colours are linear while the hex colours are sRGB (habitat-sim converts the
mesh's colours to sRGB before matching), so both readings are tried (see
:func:`_instances_by_color`). A face belongs to the instance most of its three vertices
belong to (ties: the first).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from tampnav_bench.errors import SceneError

if TYPE_CHECKING:
    import trimesh

#: Matterport's region label letters (``data_organization.md``, habitat-sim's mp3d reader).
MP3D_REGION_LABELS = {
    "a": "bathroom", "b": "bedroom", "c": "closet", "d": "dining room",
    "e": "entryway/foyer/lobby", "f": "familyroom/lounge", "g": "garage", "h": "hallway",
    "i": "library", "j": "laundryroom/mudroom", "k": "kitchen", "l": "living room",
    "m": "meetingroom/conferenceroom", "n": "lounge", "o": "office",
    "p": "porch/terrace/deck", "r": "rec/game", "s": "stairs", "t": "toilet",
    "u": "utilityroom/toolroom", "v": "tv", "w": "workout/gym/exercise", "x": "outdoor",
    "y": "balcony", "z": "other room", "B": "bar", "C": "classroom", "D": "dining booth",
    "S": "spa/sauna", "Z": "junk", "-": "unlabeled",
}  # fmt: skip
UNLABELED = (41, "unlabeled")
"""mpcat40 index and name of an object whose category index is −1."""
HM3D_HEADER = "HM3D Semantic Annotations"
HM3D_UNKNOWN = "Unknown"

#: Fewest tokens of each .house record (letter first), from the format above.
_HOUSE_TOKENS = {"H": 29, "L": 18, "R": 20, "S": 22, "V": 13, "I": 41, "C": 11, "O": 24,
                 "E": 19}  # fmt: skip
_PORTAL_TOKENS, _PANORAMA_TOKENS = 15, 13
#: Positions of the text fields of each record; every other field must be a number.
_TEXT_FIELDS = {"H": {1, 2}, "L": {3}, "R": {5}, "S": {4}, "V": {3}, "I": {3}, "C": {3, 5},
                "O": set(), "E": set(), "portal": {4}, "panorama": {1}}  # fmt: skip


@dataclass(frozen=True)
class Region:
    """A room-like region."""

    id: int
    label: str
    """Region category: MP3D's label name (``bedroom``); HM3D has none (``""``)."""
    level: int = -1
    """MP3D level index (−1 unknown)."""


@dataclass(frozen=True, eq=False)
class Instance:
    """One annotated object instance and its part of the semantic mesh."""

    id: int
    """MP3D: the .house object index (= the PLY's ``object_id``); HM3D: the instance id."""
    category: str
    """mpcat40 name (MP3D) or the annotator's raw name (HM3D)."""
    region: int
    """Region id (−1: none)."""
    faces: np.ndarray
    """Indices of the semantic mesh's triangles that belong to this instance (int64)."""
    vertices: np.ndarray
    """Indices of its vertices (int64, sorted)."""
    category_index: int = -1
    """mpcat40 index (MP3D); −1 for HM3D."""
    raw_category: str = ""
    """MP3D's raw category name (``category_mapping_name``); HM3D: same as ``category``."""
    color: tuple[int, int, int] | None = None
    """HM3D vertex colour (r, g, b)."""


@dataclass(frozen=True, eq=False)
class SceneSemantics:
    """Instances and regions of one scan, with the semantic mesh they index."""

    dataset: str
    """``"mp3d"`` or ``"hm3d"``."""
    instances: tuple[Instance, ...]
    regions: tuple[Region, ...]
    vertices: np.ndarray
    """(V, 3) float64 semantic-mesh vertices, in the file's frame (see ``up``)."""
    faces: np.ndarray
    """(F, 3) int64 triangles."""
    face_instance: np.ndarray
    """(F,) instance id of each triangle (−1: none)."""
    up: str
    """The semantic mesh's up axis: ``"z"`` (MP3D PLY) or ``"y"`` (HM3D GLB)."""
    sources: tuple[str, ...] = ()
    color_space: str = ""
    """HM3D: how the GLB's vertex colours matched the hex colours, ``srgb`` or ``linear``."""

    def instance(self, instance_id: int) -> Instance:
        """The instance with this id (KeyError if none)."""
        for inst in self.instances:
            if inst.id == instance_id:
                return inst
        raise KeyError(f"no instance {instance_id}")

    def region(self, region_id: int) -> Region:
        """The region with this id (KeyError if none)."""
        for reg in self.regions:
            if reg.id == region_id:
                return reg
        raise KeyError(f"no region {region_id}")

    def vertices_habitat(self) -> np.ndarray:
        """Vertices in Habitat's y-up frame (MP3D's z-up scan frame rotated as Habitat does)."""
        if self.up == "y":
            return self.vertices
        x, y, z = self.vertices.T
        return np.column_stack([x, z, -y])


# --------------------------------------------------------------------------- MP3D


@dataclass(frozen=True)
class _HouseObject:
    index: int
    region: int
    category: int
    line: int


def read_house(path: str | os.PathLike[str]) -> tuple[
    tuple[Region, ...], dict[int, tuple[str, int, str]], tuple[_HouseObject, ...]
]:
    """Regions, categories ``{index: (raw name, mpcat40 index, mpcat40 name)}`` and objects."""
    path = Path(path)
    lines = _read_lines(path)
    if not lines or lines[0].split()[:1] != ["ASCII"]:
        raise SceneError(f"{path}:1: not an MP3D .house file (first line must be 'ASCII 1.1')")
    regions: list[Region] = []
    cats: dict[int, tuple[str, int, str]] = {}
    objects: list[_HouseObject] = []
    counts: dict[str, int] = {}
    for no, line in enumerate(lines[1:], start=2):
        tok = line.split()
        if not tok:
            continue
        kind = tok[0]
        where = f"{path}:{no}"
        _check_tokens(tok, where)
        try:
            _check_numbers(tok)
            if kind == "H":
                counts = dict(zip(("objects", "categories", "regions"),
                                  (int(tok[8]), int(tok[9]), int(tok[10])), strict=True))
            elif kind == "R":
                label = tok[5]
                if label not in MP3D_REGION_LABELS:
                    raise SceneError(f"{where}: unknown region label {label!r}")
                regions.append(Region(int(tok[1]), MP3D_REGION_LABELS[label], int(tok[2])))
            elif kind == "C":
                raw, mp_name = tok[3].replace("#", " "), tok[5].replace("#", " ")
                cats[int(tok[1])] = (raw, int(tok[4]), mp_name)
            elif kind == "O":
                objects.append(_HouseObject(int(tok[1]), int(tok[2]), int(tok[3]), no))
        except ValueError as exc:
            raise SceneError(f"{where}: malformed {kind} record ({exc})") from exc
    if not counts:
        raise SceneError(f"{path}: no H (house) record")
    found = {"objects": len(objects), "categories": len(cats), "regions": len(regions)}
    for key, n in found.items():
        if n != counts[key]:
            raise SceneError(f"{path}: H record announces {counts[key]} {key}, file has {n}")
    region_ids = {r.id for r in regions}
    for obj in objects:
        if obj.region >= 0 and obj.region not in region_ids:
            raise SceneError(f"{path}:{obj.line}: object {obj.index} names region {obj.region}")
        if obj.category >= 0 and obj.category not in cats:
            raise SceneError(
                f"{path}:{obj.line}: object {obj.index} names category {obj.category}"
            )
    return tuple(regions), cats, tuple(objects)


def _check_tokens(tok: list[str], where: str) -> None:
    """SceneError unless the record has a known letter and enough fields."""
    kind = tok[0]
    if kind == "P":
        if len(tok) not in (_PORTAL_TOKENS, _PANORAMA_TOKENS):
            raise SceneError(
                f"{where}: P record has {len(tok)} fields, expected {_PORTAL_TOKENS} "
                f"(portal) or {_PANORAMA_TOKENS} (panorama)"
            )
        return
    need = _HOUSE_TOKENS.get(kind)
    if need is None:
        raise SceneError(f"{where}: unknown record type {kind!r}")
    if len(tok) < need:
        raise SceneError(f"{where}: {kind} record has {len(tok)} fields, expected {need}")


def _check_numbers(tok: list[str]) -> None:
    """ValueError naming the first field of a record that should be a number and is not."""
    kind = tok[0]
    if kind == "P":
        kind = "portal" if len(tok) == _PORTAL_TOKENS else "panorama"
    text = _TEXT_FIELDS[kind]
    for i, t in enumerate(tok[1:], start=1):
        if i not in text:
            try:
                float(t)
            except ValueError:
                raise ValueError(f"field {i} is {t!r}, not a number") from None


def read_mp3d_semantics(
    house: str | os.PathLike[str], ply: str | os.PathLike[str]
) -> SceneSemantics:
    """MP3D instances from ``ID.house`` and face ownership from ``ID_semantic.ply``."""
    regions, cats, objects = read_house(house)
    vertices, faces, face_obj = _read_semantic_ply(Path(ply))
    known = {o.index for o in objects}
    unknown = set(np.unique(face_obj[face_obj >= 0]).tolist()) - known
    if unknown:
        raise SceneError(
            f"{ply}: faces carry object_id {sorted(unknown)[:5]} absent from {house}"
        )
    faces_of, verts_of = _membership(face_obj, faces)
    instances = []
    for o in objects:
        raw, idx, name = cats[o.category] if o.category >= 0 else ("", *UNLABELED)
        f = faces_of.get(o.index, np.empty(0, dtype=np.int64))
        v = verts_of.get(o.index, np.empty(0, dtype=np.int64))
        instances.append(Instance(o.index, name, o.region, f, v, idx, raw))
    return SceneSemantics("mp3d", tuple(instances), regions, vertices, faces, face_obj, "z",
                          (str(house), str(ply)))


def _read_semantic_ply(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles and per-face ``object_id`` of a semantic PLY (trimesh's reader)."""
    import trimesh

    if not path.exists():
        raise SceneError(f"{path}: semantic PLY not found")
    try:
        mesh = trimesh.load(path, file_type="ply", process=False, force="mesh")
    except Exception as exc:  # trimesh raises many types on corrupted files
        raise SceneError(f"{path}: cannot read PLY ({type(exc).__name__}: {exc})") from exc
    raw = (mesh.metadata or {}).get("_ply_raw", {}).get("face", {}).get("data")
    names = (raw.dtype.names or ()) if isinstance(raw, np.ndarray) else tuple(raw or ())
    if "object_id" not in names:
        raise SceneError(f"{path}: PLY faces have no 'object_id' property")
    obj = np.asarray(raw["object_id"]).reshape(-1).astype(np.int64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(obj) != len(faces):
        raise SceneError(
            f"{path}: {len(obj)} object ids for {len(faces)} triangles (faces must be triangles)"
        )
    return np.asarray(mesh.vertices, dtype=np.float64), faces, obj


# --------------------------------------------------------------------------- HM3D

_HEX = re.compile(r"^[0-9A-Fa-f]{6}$")


def read_hm3d_txt(path: str | os.PathLike[str]) -> list[tuple[int, tuple[int, int, int], str, int]]:
    """Records ``(id, (r, g, b), name, region)`` of an HM3D ``.semantic.txt``."""
    path = Path(path)
    lines = _read_lines(path)
    if not lines or HM3D_HEADER not in lines[0]:
        raise SceneError(f"{path}:1: header line must contain {HM3D_HEADER!r}")
    out = []
    seen: dict[int, int] = {}
    for no, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = line.split('"')
        head = parts[0].split(",")
        if len(parts) != 3 or len(head) != 3 or head[2].strip():
            raise SceneError(f'{path}:{no}: expected id,HEXCOLOR,"name",region, got {line!r}')
        sid, hexcol = head[0].strip(), head[1].strip()
        region = parts[2].strip().lstrip(",").strip()
        if not (sid.isdigit() and _HEX.match(hexcol) and re.fullmatch(r"-?\d+", region)):
            raise SceneError(f'{path}:{no}: expected id,HEXCOLOR,"name",region, got {line!r}')
        iid = int(sid)
        if iid in seen:
            raise SceneError(f"{path}:{no}: instance id {iid} already on line {seen[iid]}")
        seen[iid] = no
        rgb = tuple(int(hexcol[i : i + 2], 16) for i in (0, 2, 4))
        out.append((iid, rgb, parts[1], int(region)))
    return out  # type: ignore[return-value]


def read_hm3d_semantics(
    txt: str | os.PathLike[str], glb: str | os.PathLike[str]
) -> SceneSemantics:
    """HM3D instances from ``ID.semantic.txt`` and vertex ownership from ``ID.semantic.glb``."""
    records = read_hm3d_txt(txt)
    vertices, faces, colors = _read_colored_glb(Path(glb))
    vert_inst, space = _instances_by_color(colors, records)
    tri = vert_inst[faces]
    face_inst = np.where(tri[:, 1] == tri[:, 2], tri[:, 1], tri[:, 0])
    faces_of, _ = _membership(face_inst, faces)
    verts_of = _groups(vert_inst)
    have = {r[0] for r in records}
    if 0 not in have:
        records = [(0, (0, 0, 0), HM3D_UNKNOWN, -1), *records]
    instances, regions = [], set()
    empty = np.empty(0, dtype=np.int64)
    for iid, rgb, name, reg in records:
        instances.append(Instance(iid, name, reg, faces_of.get(iid, empty),
                                  verts_of.get(iid, empty), -1, name, rgb))
        if reg >= 0:
            regions.add(reg)
    regs = tuple(Region(r, "") for r in sorted(regions))
    return SceneSemantics("hm3d", tuple(instances), regs, vertices, faces, face_inst, "y",
                          (str(txt), str(glb)), space)


def _srgb_to_linear8(rgb: np.ndarray) -> np.ndarray:
    """8-bit sRGB → the 8-bit linear value a glTF ``COLOR_0`` holds for it (rounded)."""
    c = np.asarray(rgb, dtype=np.float64) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(lin * 255.0).astype(np.int64)


def _instances_by_color(
    colors: np.ndarray, records: list[tuple[int, tuple[int, int, int], str, int]]
) -> tuple[np.ndarray, str]:
    """Instance id of each vertex colour (0 if unnamed) and the colour space that matched.

    The hex colours of ``.semantic.txt`` are sRGB; glTF vertex colours are linear, and
    habitat-sim converts them to sRGB before matching. The file's colours are matched both as
    sRGB and as the linear values of the hex colours; whichever names more vertices wins
    (dark linear colours may collide; the lower id wins there).
    """
    def packed(c: np.ndarray) -> np.ndarray:
        return (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]

    ukeys, inv = np.unique(packed(colors.astype(np.int64)), return_inverse=True)
    counts = np.bincount(inv, minlength=len(ukeys))
    hexes = np.array([r[1] for r in records], dtype=np.int64).reshape(-1, 3)
    ids = [r[0] for r in records]
    best: tuple[int, str, np.ndarray] | None = None
    for space, table in (("srgb", hexes), ("linear", _srgb_to_linear8(hexes))):
        lookup: dict[int, int] = {}
        for key, iid in zip(packed(table).tolist(), ids, strict=True):
            lookup.setdefault(key, iid)
        per_key = np.array([lookup.get(int(k), 0) for k in ukeys], dtype=np.int64)
        named = int(counts[[int(k) in lookup for k in ukeys]].sum()) if len(ukeys) else 0
        if best is None or named > best[0]:
            best = (named, space, per_key)
    assert best is not None
    return best[2][inv], best[1]


def _read_colored_glb(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles and per-vertex RGB (uint8) of a vertex-coloured GLB (all nodes)."""
    import trimesh

    if not path.exists():
        raise SceneError(f"{path}: semantic GLB not found")
    try:
        scene = trimesh.load(path, process=False, force="scene")
    except Exception as exc:  # trimesh raises many types on corrupted files
        raise SceneError(f"{path}: cannot read GLB ({type(exc).__name__}: {exc})") from exc
    verts, faces, colors = [], [], []
    base = 0
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geom = scene.geometry[name]
        if not isinstance(geom, trimesh.Trimesh) or not len(geom.faces):
            continue
        col = _vertex_colors(geom)
        if col is None:
            raise SceneError(f"{path}: semantic GLB has no per-vertex colours (mesh {name!r})")
        verts.append(trimesh.transform_points(np.asarray(geom.vertices, dtype=np.float64),
                                              transform))
        faces.append(np.asarray(geom.faces, dtype=np.int64) + base)
        colors.append(col)
        base += len(geom.vertices)
    if not verts:
        raise SceneError(f"{path}: semantic GLB has no triangle meshes")
    return np.vstack(verts), np.vstack(faces), np.vstack(colors)


def _vertex_colors(geom: trimesh.Trimesh) -> np.ndarray | None:
    """(V, 3) int64 RGB of a mesh's ``COLOR_0`` (also when it has a texture), or None."""
    from trimesh.visual.color import to_rgba

    visual = geom.visual
    if getattr(visual, "kind", None) == "vertex":
        return np.asarray(visual.vertex_colors)[:, :3].astype(np.int64)
    extra = getattr(visual, "vertex_attributes", {}).get("color")
    if extra is not None and len(extra) == len(geom.vertices):
        return np.asarray(to_rgba(np.asarray(extra)))[:, :3].astype(np.int64)
    return None


# --------------------------------------------------------------------------- shared


def read_semantics(
    annotations: str | os.PathLike[str], mesh: str | os.PathLike[str]
) -> SceneSemantics:
    """Dispatch on the annotation file: ``.house`` → MP3D, ``.semantic.txt`` → HM3D."""
    name = Path(annotations).name
    if name.endswith(".house"):
        return read_mp3d_semantics(annotations, mesh)
    if name.endswith(".txt"):
        return read_hm3d_semantics(annotations, mesh)
    raise SceneError(f"{annotations}: unknown semantic annotation type (.house or .semantic.txt)")


def _read_lines(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError as exc:
        raise SceneError(f"{path}: file not found") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read ({exc})") from exc


def _groups(labels: np.ndarray) -> dict[int, np.ndarray]:
    """``{label: sorted indices}`` of a label array (int64)."""
    order = np.argsort(labels, kind="stable")
    keys, starts = np.unique(labels[order], return_index=True)
    return dict(zip(keys.tolist(), np.split(order, starts[1:]), strict=True))


def _membership(
    face_label: np.ndarray, faces: np.ndarray
) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]]:
    """Faces and (unique) vertices of each face label."""
    faces_of = _groups(face_label)
    verts_of = {k: np.unique(faces[f]) for k, f in faces_of.items()}
    return faces_of, verts_of
