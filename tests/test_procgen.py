"""Tests of the procedural house generator: determinism, layout, furniture and textures."""

from __future__ import annotations

import heapq
import json
import math
import time
from collections import deque
from functools import cache

import numpy as np
import pytest
from scipy import ndimage

from tampnav_bench.scenes.procgen import GENERATOR_VERSION, SIZES, generate_house, render_texture
from tampnav_bench.scenes.procgen.furniture import PALETTE
from tampnav_bench.scenes.procgen.textures import KINDS, MATERIALS
from tampnav_bench.scenes.spec import ROOM_TYPES, HouseSpec, Material

EPS = 1e-6
VARIETY = [(s, "medium") for s in range(10)] + [(s, "large") for s in range(10)]
SAMPLE = [(s, "tiny") for s in range(4)] + [(s, "small") for s in range(4)] + VARIETY[::3]


@cache
def house(seed: int, size: str) -> HouseSpec:
    return generate_house(seed, size)


def rect(room) -> tuple[float, float, float, float]:
    xs = [p[0] for p in room.polygon]
    ys = [p[1] for p in room.polygon]
    return min(xs), min(ys), max(xs), max(ys)


def overlap_area(a, b) -> float:
    """Intersection area of (x0, y0, x1, y1) boxes."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0.0) * max(h, 0.0)


def footprint(obj) -> tuple[float, float, float, float]:
    (x0, y0, _), (x1, y1, _) = obj.bbox
    return x0, y0, x1, y1


def collides(obj) -> bool:
    return any(p.collide for p in obj.parts)


def door_fronts(spec: HouseSpec, depth: float = 0.8):
    """(room name, box in front of the opening inside that room) for every door side."""
    t = 0.05
    for d in spec.doors:
        (x, y), hw = d.position, d.width / 2
        lo, hi = d.rooms
        if d.axis == "x":
            yield lo, (x - hw, y - t - depth, x + hw, y - t)
            yield hi, (x - hw, y + t, x + hw, y + t + depth)
        else:
            yield lo, (x - t - depth, y - hw, x - t, y + hw)
            yield hi, (x + t, y - hw, x + t + depth, y + hw)


def wall_raster(spec: HouseSpec, res: float = 0.25) -> np.ndarray:
    """Occupancy (True = wall) of square cells that touch any wall box."""
    (bx0, by0), (bx1, by1) = spec.bounds
    nx, ny = round((bx1 - bx0) / res), round((by1 - by0) / res)
    occ = np.zeros((nx, ny), dtype=bool)
    for w in spec.walls:
        t = w.thickness / 2
        x0, x1 = sorted((w.p0[0], w.p1[0]))
        y0, y1 = sorted((w.p0[1], w.p1[1]))
        if y0 == y1:
            y0, y1 = y0 - t, y1 + t
        else:
            x0, x1 = x0 - t, x1 + t
        i0 = max(0, math.floor((x0 - bx0) / res + EPS))
        i1 = min(nx, math.ceil((x1 - bx0) / res - EPS))
        j0 = max(0, math.floor((y0 - by0) / res + EPS))
        j1 = min(ny, math.ceil((y1 - by0) / res - EPS))
        occ[i0:i1, j0:j1] = True
    return occ


def geodesic(occ: np.ndarray, start: tuple[int, int], res: float = 0.25) -> np.ndarray:
    """8-connected shortest-path distances (m) from ``start`` over free cells."""
    dist = np.full(occ.shape, np.inf)
    dist[start] = 0.0
    heap = [(0.0, start)]
    steps = [(dx, dy, res * math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1)]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for dx, dy, c in steps:
            a, b = i + dx, j + dy
            if (dx or dy) and 0 <= a < occ.shape[0] and 0 <= b < occ.shape[1] and not occ[a, b]:
                if d + c < dist[a, b]:
                    dist[a, b] = d + c
                    heapq.heappush(heap, (d + c, (a, b)))
    return dist


def test_public_api() -> None:
    assert GENERATOR_VERSION == "house-gen-v1"
    assert SIZES == ("tiny", "small", "medium", "large")
    spec = house(0, "tiny")
    assert spec.generator == GENERATOR_VERSION
    assert spec.scene_id.startswith(GENERATOR_VERSION)


def test_unknown_size_names_it_and_lists_valid_ones() -> None:
    with pytest.raises(ValueError, match="'huge'") as err:
        generate_house(0, "huge")
    assert all(s in str(err.value) for s in SIZES)
    with pytest.raises(ValueError):
        generate_house(-1, "tiny")


@pytest.mark.parametrize(("seed", "size"), [(3, "medium"), (1, "large"), (0, "tiny")])
def test_deterministic(seed: int, size: str) -> None:
    a, b = generate_house(seed, size), generate_house(seed, size)
    assert a == b
    assert json.dumps(a.to_json(), sort_keys=True) == json.dumps(b.to_json(), sort_keys=True)


def test_different_seeds_differ() -> None:
    dumps = {json.dumps(house(s, "small").to_json(), sort_keys=True) for s in range(4)}
    assert len(dumps) == 4
    assert house(0, "small").to_json() != house(0, "medium").to_json()


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_json_round_trip(seed: int, size: str) -> None:
    spec = house(seed, size)
    assert HouseSpec.from_json(spec.to_json()) == spec
    assert HouseSpec.from_json(json.loads(json.dumps(spec.to_json()))) == spec


@pytest.mark.parametrize("seed", range(6))
def test_tiny_is_two_small_rooms_with_few_objects(seed: int) -> None:
    spec = house(seed, "tiny")
    assert len(spec.rooms) == 2
    (x0, y0), (x1, y1) = spec.bounds
    assert 5.0 <= x1 - x0 <= 7.0 and 3.5 <= y1 - y0 <= 4.5
    assert 3 <= len(spec.objects) <= 6


@pytest.mark.parametrize(("size", "lo", "hi"), [("small", 4, 5), ("medium", 7, 9)])
def test_room_counts_and_core_rooms(size: str, lo: int, hi: int) -> None:
    for seed in range(8):
        spec = house(seed, size)
        rooms = [r.type for r in spec.rooms if r.type != "hallway"]
        assert lo <= len(rooms) <= hi
        assert {"living_room", "kitchen", "bedroom", "bathroom"} <= set(rooms)
        assert len(spec.rooms) <= hi + (2 if size == "small" else 4)


@pytest.mark.parametrize("seed", range(3))
def test_large_has_many_rooms_and_long_paths(seed: int) -> None:
    spec = house(seed, "large")
    assert len(spec.rooms) >= 12
    centres = [((r[0] + r[2]) / 2, (r[1] + r[3]) / 2) for r in map(rect, spec.rooms)]
    pairs = [(a, b) for a in range(len(centres)) for b in range(a + 1, len(centres))]
    a, b = max(pairs, key=lambda p: math.dist(centres[p[0]], centres[p[1]]))
    occ = wall_raster(spec)
    (bx0, by0), _ = spec.bounds

    def cell(c: tuple[float, float]) -> tuple[int, int]:
        return int((c[0] - bx0) / 0.25), int((c[1] - by0) / 0.25)

    assert not occ[cell(centres[a])] and not occ[cell(centres[b])]
    dist = geodesic(occ, cell(centres[a]))[cell(centres[b])]
    assert 40.0 < dist < math.inf


def test_room_type_and_category_variety() -> None:
    types = {r.type for s in VARIETY for r in house(*s).rooms}
    categories = {o.category for s in VARIETY for o in house(*s).objects}
    assert types <= set(ROOM_TYPES)
    assert len(types) >= 8, types
    assert len(categories) >= 20, categories


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_rooms_tile_the_footprint_on_the_grid(seed: int, size: str) -> None:
    spec = house(seed, size)
    (bx0, by0), (bx1, by1) = spec.bounds
    total = 0.0
    for room in spec.rooms:
        (x0, y0), (x1, y1), (x2, y2), (x3, y3) = room.polygon
        assert (x0, y0, x1, y1, x2, y2, x3, y3) == (x0, y0, x2, y0, x2, y2, x0, y2)  # CCW box
        assert x2 > x0 and y2 > y0
        assert all(abs(v * 2 - round(v * 2)) < EPS for v in (x0, y0, x2, y2))
        total += (x2 - x0) * (y2 - y0)
    assert len({r.name for r in spec.rooms}) == len(spec.rooms)
    assert total == pytest.approx((bx1 - bx0) * (by1 - by0))


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_doors_connect_every_room(seed: int, size: str) -> None:
    spec = house(seed, size)
    names = {r.name for r in spec.rooms}
    graph: dict[str, set[str]] = {n: set() for n in names}
    for d in spec.doors:
        a, b = d.rooms
        assert a in names and b in names and a != b
        halls = {spec.room(a).type, spec.room(b).type} == {"hallway"}
        assert halls or 0.9 - EPS <= d.width <= 1.0 + EPS
        assert d.axis in ("x", "y")
        graph[a].add(b)
        graph[b].add(a)
    start = spec.rooms[0].name
    seen, todo = {start}, deque([start])
    while todo:
        for nxt in graph[todo.popleft()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    assert seen == names
    assert [d.door_id for d in spec.doors] == list(range(1, len(spec.doors) + 1))


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_walls_cover_boundaries_once_and_leave_door_gaps(seed: int, size: str) -> None:
    spec = house(seed, size)
    names = {r.name for r in spec.rooms} | {""}
    lines: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for w in spec.walls:
        assert w.thickness == pytest.approx(0.1) and w.height == pytest.approx(spec.wall_height)
        assert set(w.rooms) <= names and w.rooms[0] != w.rooms[1]
        horizontal = w.p0[1] == w.p1[1]
        assert horizontal or w.p0[0] == w.p1[0]
        key = ("x", w.p0[1]) if horizontal else ("y", w.p0[0])
        a, b = sorted((w.p0[0], w.p1[0]) if horizontal else (w.p0[1], w.p1[1]))
        lines.setdefault(key, []).append((a, b))
    for segs in lines.values():
        segs.sort()
        for (_, b0), (a1, _) in zip(segs, segs[1:]):
            assert a1 >= b0 - 0.1 - EPS  # at most the two corner extensions overlap
    (bx0, by0), (bx1, by1) = spec.bounds
    outside = sum(math.dist(w.p0, w.p1) for w in spec.walls if "" in w.rooms)
    assert outside <= 2 * (bx1 - bx0 + by1 - by0) + 0.1 * len(spec.walls)
    for d in spec.doors:
        (x, y), hw = d.position, d.width / 2
        key = ("x", y) if d.axis == "x" else ("y", x)
        c = x if d.axis == "x" else y
        tol = 0.05 + EPS if d.width > 1.0 + EPS else EPS  # corner extensions at junctions
        for a, b in lines.get(key, []):
            assert b <= c - hw + tol or a >= c + hw - tol


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_objects_are_valid(seed: int, size: str) -> None:
    spec = house(seed, size)
    assert [o.instance_id for o in spec.objects] == list(range(1, len(spec.objects) + 1))
    for o in spec.objects:
        assert o.colour in PALETTE
        assert o.parts[0].rgba[:3] == pytest.approx(PALETTE[o.colour], abs=1e-4)
        assert (o.yaw / (math.pi / 2)) == pytest.approx(round(o.yaw / (math.pi / 2)), abs=1e-3)
        x0, y0, x1, y1 = rect(spec.room(o.room))
        fx0, fy0, fx1, fy1 = footprint(o)
        assert x0 + 0.05 - EPS <= fx0 < fx1 <= x1 - 0.05 + EPS
        assert y0 + 0.05 - EPS <= fy0 < fy1 <= y1 - 0.05 + EPS


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_bbox_matches_parts(seed: int, size: str) -> None:
    for o in house(seed, size).objects:
        k = round(o.yaw / (math.pi / 2)) % 4
        c, s = [1, 0, -1, 0][k], [0, 1, 0, -1][k]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for p in o.parts:
            half = (p.size[0], p.size[0], p.size[1]) if p.shape == "cylinder" else p.size
            for dx in (-half[0], half[0]):
                for dy in (-half[1], half[1]):
                    lx, ly = p.pos[0] + dx, p.pos[1] + dy
                    pt = (o.pos[0] + c * lx - s * ly, o.pos[1] + s * lx + c * ly)
                    for z in (p.pos[2] - half[2], p.pos[2] + half[2]):
                        lo = np.minimum(lo, (*pt, o.pos[2] + z))
                        hi = np.maximum(hi, (*pt, o.pos[2] + z))
        assert np.allclose(o.bbox[0], lo, atol=1e-3) and np.allclose(o.bbox[1], hi, atol=1e-3)


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_objects_do_not_overlap_or_block_doors(seed: int, size: str) -> None:
    spec = house(seed, size)
    solid = [o for o in spec.objects if collides(o)]
    flat = [o for o in spec.objects if not collides(o)]
    for group in (solid, flat):
        for i, a in enumerate(group):
            for b in group[i + 1 :]:
                assert overlap_area(footprint(a), footprint(b)) < EPS, (a.category, b.category)
    for room, zone in door_fronts(spec):
        for o in solid:
            if o.room == room:
                assert overlap_area(footprint(o), zone) < EPS, (room, o.category)


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_rooms_stay_traversable(seed: int, size: str) -> None:
    """On a 0.1 m raster, space free for a 0.1 m agent joins every doorway of each room."""
    spec, res, r = house(seed, size), 0.1, 0.1
    fronts: dict[str, list] = {}
    for room, zone in door_fronts(spec, depth=0.3):
        fronts.setdefault(room, []).append(zone)
    for room in spec.rooms:
        x0, y0, x1, y1 = rect(room)
        cx = np.arange(x0 + res / 2, x1, res)
        cy = np.arange(y0 + res / 2, y1, res)
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        free = (gx > x0 + 0.05 + r) & (gx < x1 - 0.05 - r) & (gy > y0 + 0.05 + r)
        free &= gy < y1 - 0.05 - r
        for o in spec.objects:
            if o.room == room.name and collides(o):
                fx0, fy0, fx1, fy1 = footprint(o)
                free &= ~((gx > fx0 - r) & (gx < fx1 + r) & (gy > fy0 - r) & (gy < fy1 + r))
        labels, _ = ndimage.label(free)
        common = None
        for zx0, zy0, zx1, zy1 in fronts[room.name]:
            inside = (gx > zx0) & (gx < zx1) & (gy > zy0) & (gy < zy1)
            ids = set(np.unique(labels[inside & free]).tolist()) - {0}
            common = ids if common is None else common & ids
        assert common, room.name


def test_duplicates_in_a_room_get_different_colours_when_possible() -> None:
    spec = house(2, "medium")
    seen: dict[tuple[str, str], list[str]] = {}
    for o in spec.objects:
        seen.setdefault((o.room, o.category), []).append(o.colour)
    for colours in seen.values():
        assert len(set(colours)) == len(colours) or len(colours) > 8


@pytest.mark.parametrize(("seed", "size"), SAMPLE)
def test_materials_are_listed_once_and_known(seed: int, size: str) -> None:
    spec = house(seed, size)
    names = [m.name for m in spec.materials]
    assert len(names) == len(set(names))
    for room in spec.rooms:
        assert {room.floor_material, room.wall_material, room.ceiling_material} <= set(names)
        assert room.floor_material != room.wall_material
    assert "ceiling_white" in names
    assert all(m.texture in KINDS for m in spec.materials)


def test_adjacent_rooms_have_different_floors_usually() -> None:
    spec = house(4, "medium")
    rooms = {r.name: r for r in spec.rooms}
    same = [d for d in spec.doors if len({rooms[n].floor_material for n in d.rooms}) == 1]
    assert len(same) <= len(spec.doors) // 3


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_textures_are_deterministic_rgb_and_tile(kind: str) -> None:
    mat = next(m for m in MATERIALS.values() if m.texture == kind)
    img = render_texture(mat, 64)
    assert img.mode == "RGB" and img.size == (64, 64)
    assert render_texture(mat, 64).tobytes() == img.tobytes()
    other = Material(mat.name + "_b", mat.texture, mat.rgb, mat.tile)
    assert render_texture(other, 64).tobytes() != img.tobytes() or kind == "checker"
    a = np.asarray(render_texture(mat), dtype=float)
    for axis in (0, 1):
        steps = np.abs(np.diff(a, axis=axis)).mean(axis=(1 - axis, 2))
        seam = np.abs(a.take(0, axis=axis) - a.take(-1, axis=axis)).mean()
        assert seam <= 1.05 * steps.max() + 1.0  # the wrap is no worse than an inner step


def test_texture_unknown_kind() -> None:
    with pytest.raises(ValueError, match="velvet"):
        render_texture(Material("x", "velvet", (0.5, 0.5, 0.5)))


def test_large_generation_is_fast() -> None:
    t = time.perf_counter()
    generate_house(123, "large")
    assert time.perf_counter() - t < 2.0
