"""Floor plans on a 0.5 m grid: rectangular rooms, corridor strips, doorways and wall segments.

The footprint is cut by a binary space partition (BSP). Medium and large houses first get a
1.5 m corridor strip along their long axis (and, in large houses, side corridors that branch
off it and end in dead ends at the outer wall); the blocks left over are split into rooms.
Rooms are typed by size (long 2 m strips become hallways too), then joined by doors: a
randomised minimum spanning tree over the room-adjacency graph that prefers corridors (so a
room next to a corridor opens onto it, unless it pairs better with a neighbour, like an
en-suite bathroom), plus a few extra doors that make loops. Where a corridor ends on another
the junction is open along the whole shared side (up to 2 m); hallways sharing a longer side
get a door.

Rooms live in integer grid cells so they tile the footprint exactly; only doors and walls are
in metres. All randomness comes from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Grid pitch in metres; every room corner lies on this grid.
GRID = 0.5
#: Corridor strip width in cells (1.5 m).
CORRIDOR_CELLS = 3
#: Smallest room side in cells (2 m).
MIN_ROOM_CELLS = 4
#: Two rooms need at least this much shared wall (cells) to get a door.
MIN_DOOR_OVERLAP_CELLS = 3
DOOR_WIDTHS = (0.9, 0.95, 1.0)
#: Wall left on either side of a door opening, metres.
DOOR_MARGIN = 0.25
WALL_THICKNESS = 0.1


@dataclass(frozen=True)
class Rect:
    """A half-open rectangle of grid cells [x0, x1) × [y0, y1)."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def w(self) -> int:
        """Width in cells (along x)."""
        return self.x1 - self.x0

    @property
    def h(self) -> int:
        """Height in cells (along y)."""
        return self.y1 - self.y0

    @property
    def area_m2(self) -> float:
        """Area in square metres."""
        return self.w * self.h * GRID * GRID

    @property
    def min_side_m(self) -> float:
        """Shorter side in metres."""
        return min(self.w, self.h) * GRID

    def metres(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in metres."""
        return (self.x0 * GRID, self.y0 * GRID, self.x1 * GRID, self.y1 * GRID)

    def cut(self, axis: int, at: int) -> tuple[Rect, Rect]:
        """Split at grid line ``at``: axis 0 cuts along x = at, axis 1 along y = at."""
        if axis == 0:
            return Rect(self.x0, self.y0, at, self.y1), Rect(at, self.y0, self.x1, self.y1)
        return Rect(self.x0, self.y0, self.x1, at), Rect(self.x0, at, self.x1, self.y1)


@dataclass(frozen=True)
class SizeClass:
    """Footprint ranges (cells, inclusive), room count target and options of one house size."""

    width: tuple[int, int]
    height: tuple[int, int]
    #: Rooms besides corridors and hallway strips (inclusive range).
    rooms: tuple[int, int]
    corridor: bool = False
    #: Chance that each block beside the main corridor gets a side corridor.
    branch_prob: float = 0.0
    #: Chance that the main corridor stops at a full-depth block at one end.
    end_block_prob: float = 0.0
    extra_doors: tuple[int, int] = (0, 0)
    living_rooms: int = 1
    #: Most objects placed in one room (keeps the CI house tiny).
    objects_per_room: int = 14
    #: Chance that a BSP cut splits off a narrow (2.5–3 m) room instead of halving.
    small_cut: float = 0.3
    #: Smallest room side in cells.
    min_room_cells: int = MIN_ROOM_CELLS
    #: Type the rooms with a pair from :data:`TINY_PAIRS` and split evenly (the CI house).
    two_room: bool = False


SIZE_CLASSES: dict[str, SizeClass] = {
    "tiny": SizeClass(
        (11, 13), (8, 8), (2, 2), objects_per_room=3, small_cut=0.0, min_room_cells=5, two_room=True
    ),
    "small": SizeClass((18, 22), (14, 17), (4, 5), extra_doors=(0, 1), small_cut=0.15),
    "medium": SizeClass((28, 32), (20, 22), (7, 9), True, end_block_prob=0.4, extra_doors=(1, 2)),
    "large": SizeClass(
        (88, 92),
        (24, 27),
        (17, 20),
        True,
        branch_prob=0.7,
        extra_doors=(2, 4),
        living_rooms=2,
        small_cut=0.45,
    ),
}


@dataclass(frozen=True)
class RoomRule:
    """How a room type is drawn and sized: shortest side (m), typical area (m²), weight, cap."""

    min_side: float
    area: float
    weight: float
    cap: int


#: Every house has one of each core type; the other rooms are drawn by weight under the caps.
CORE_TYPES = ("living_room", "kitchen", "bedroom", "bathroom")
ROOM_RULES: dict[str, RoomRule] = {
    "living_room": RoomRule(3.0, 30.0, 0.3, 1),
    "dining_room": RoomRule(3.0, 18.0, 1.0, 1),
    "kitchen": RoomRule(2.5, 16.0, 0.0, 1),
    "bedroom": RoomRule(2.5, 15.0, 3.0, 8),
    "office": RoomRule(2.5, 11.0, 1.2, 3),
    "entryway": RoomRule(2.0, 7.0, 0.8, 1),
    "laundry": RoomRule(2.0, 6.0, 0.9, 1),
    "bathroom": RoomRule(2.0, 6.0, 1.2, 4),
    "closet": RoomRule(2.0, 4.0, 1.0, 3),
}

#: Room pairs of the two-room CI house.
TINY_PAIRS = (
    ("bedroom", "bathroom"),
    ("living_room", "kitchen"),
    ("office", "bathroom"),
    ("bedroom", "office"),
    ("dining_room", "kitchen"),
)

#: Room pairs that like to share a door (en-suite bathroom, walk-in closet, open kitchen…).
AFFINITY = frozenset(
    frozenset(p)
    for p in (
        ("bedroom", "bathroom"),
        ("bedroom", "closet"),
        ("kitchen", "dining_room"),
        ("living_room", "dining_room"),
        ("kitchen", "laundry"),
        ("living_room", "entryway"),
        ("living_room", "kitchen"),
    )
)
#: Types that keep a single door (no extra loop doors).
PRIVATE = frozenset({"bathroom", "closet", "laundry"})


@dataclass
class PlanRoom:
    """A rectangle with a room type ("hallway" for corridors) and, once named, a name.

    ``wing`` (house-gen-v2 only) is a second rectangle sharing part of one side of ``rect``
    so that their union is an L; v1 rooms never have one.
    """

    rect: Rect
    type: str
    name: str = ""
    wing: Rect | None = None

    @property
    def parts(self) -> tuple[Rect, ...]:
        """The room's rectangles: ``(rect,)`` or ``(rect, wing)``."""
        return (self.rect,) if self.wing is None else (self.rect, self.wing)

    @property
    def area_m2(self) -> float:
        """Floor area in square metres (both parts)."""
        return sum(r.area_m2 for r in self.parts)


@dataclass(frozen=True)
class PlanDoor:
    """An opening in the wall line between rooms ``rooms[0]`` (below/left) and ``rooms[1]``.

    ``axis`` is ``x`` when the wall runs along x (then ``line`` is its y and ``centre`` an x).
    Corridor junctions (``junction``) open the whole shared side.
    """

    rooms: tuple[int, int]
    axis: str
    line: float
    centre: float
    width: float
    junction: bool = False

    @property
    def position(self) -> tuple[float, float]:
        """Centre of the opening in world (x, y)."""
        return (self.centre, self.line) if self.axis == "x" else (self.line, self.centre)


@dataclass
class FloorPlan:
    """Footprint size (cells), rooms and doors of one house."""

    width: int
    height: int
    rooms: list[PlanRoom]
    doors: list[PlanDoor]


@dataclass(frozen=True)
class WallPiece:
    """A wall segment in metres with the room indices on its two sides (-1 = outside)."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    rooms: tuple[int, int]


def make_floorplan(rng: np.random.Generator, sc: SizeClass) -> FloorPlan:
    """Lay out, type, name and connect the rooms of one house."""
    w = int(rng.integers(sc.width[0], sc.width[1] + 1))
    h = int(rng.integers(sc.height[0], sc.height[1] + 1))
    blocks, corridors = _corridors(Rect(0, 0, w, h), rng, sc)
    target = int(rng.integers(sc.rooms[0], sc.rooms[1] + 1))
    leaves = _bsp(blocks, target, rng, sc)
    for _ in range(3):
        rooms = len(leaves) - len(hallway_strips(leaves))
        if rooms >= target or sc.two_room:
            break
        leaves = _bsp(leaves, len(leaves) + target - rooms, rng, sc)
    types = _tiny_types(leaves, rng) if sc.two_room else assign_types(leaves, rng, sc)
    rooms = [PlanRoom(r, "hallway") for r in corridors] + [
        PlanRoom(r, t) for r, t in zip(leaves, types)
    ]
    rooms.sort(key=lambda r: (r.rect.y0, r.rect.x0))
    counts: dict[str, int] = {}
    for room in rooms:
        counts[room.type] = counts.get(room.type, 0) + 1
        room.name = f"{room.type}_{counts[room.type]}"
    return FloorPlan(w, h, rooms, connect(rooms, rng, sc))


def _corridors(
    foot: Rect, rng: np.random.Generator, sc: SizeClass
) -> tuple[list[Rect], list[Rect]]:
    """Cut the corridor strips out of the footprint; return (blocks to split, corridors)."""
    if not sc.corridor:
        return [foot], []
    blocks: list[Rect] = []
    region = foot
    if rng.random() < sc.end_block_prob:
        depth = int(rng.integers(8, 12))
        if rng.random() < 0.5:
            end, region = region.cut(0, region.x0 + depth)
        else:
            region, end = region.cut(0, region.x1 - depth)
        blocks.append(end)
    mid = (region.y0 + region.y1 - CORRIDOR_CELLS) // 2
    y = int(np.clip(mid + rng.integers(-1, 2), region.y0 + 7, region.y1 - 7 - CORRIDOR_CELLS))
    south, rest = region.cut(1, y)
    main, north = rest.cut(1, y + CORRIDOR_CELLS)
    corridors = [main]
    taken: list[int] = []
    for block in (south, north):
        lo, hi = block.x0 + 16, block.x1 - 16 - CORRIDOR_CELLS
        if rng.random() >= sc.branch_prob or lo > hi:
            blocks.append(block)
            continue
        options = [x for x in range(lo, hi + 1) if all(abs(x - t) >= 8 for t in taken)]
        x = int(rng.choice(options or list(range(lo, hi + 1))))
        taken.append(x)
        left, rest = block.cut(0, x)
        branch, right = rest.cut(0, x + CORRIDOR_CELLS)
        corridors.append(branch)
        blocks += [left, right]
    return blocks, corridors


def _cut_at(r: Rect, axis: int, rng: np.random.Generator, sc: SizeClass) -> int | None:
    """A grid line that cuts ``r`` along ``axis`` into two pieces of at least the minimum size.

    Usually near the middle; with chance ``sc.small_cut`` it splits off a narrow 2.5–3 m room.
    """
    lo, hi = (r.x0, r.x1) if axis == 0 else (r.y0, r.y1)
    n, least = hi - lo, sc.min_room_cells
    if n < 2 * least:
        return None
    if n >= 12 and rng.random() < sc.small_cut:
        small = int(rng.integers(max(least, 5), 7))
        return lo + small if rng.random() < 0.5 else hi - small
    a = max(least, math.floor(0.35 * n))
    b = min(n - least, math.ceil(0.65 * n))
    return lo + int(rng.integers(a, b + 1))


def _bsp(blocks: list[Rect], target: int, rng: np.random.Generator, sc: SizeClass) -> list[Rect]:
    """Split the largest splittable leaf (along its longer side) until ``target`` leaves."""
    leaves = list(blocks)
    stuck: set[Rect] = set()
    while len(leaves) < target:
        cands = [r for r in leaves if r not in stuck]
        if not cands:
            break
        r = max(cands, key=lambda q: (q.w * q.h, -q.y0, -q.x0))
        ratio = max(r.w, r.h) / min(r.w, r.h)
        first = (0 if r.w >= r.h else 1) if ratio > 1.25 else int(rng.integers(2))
        for axis in (first, 1 - first):
            at = _cut_at(r, axis, rng, sc)
            if at is not None:
                leaves.remove(r)
                leaves += r.cut(axis, at)
                break
        else:
            stuck.add(r)
    return leaves


def hallway_strips(leaves: list[Rect]) -> set[int]:
    """Leaves typed as hallways: long strips at most 2 m wide, never two side by side."""
    halls: set[int] = set()
    for i, r in enumerate(leaves):
        if r.min_side_m > 2.0 or max(r.w, r.h) * GRID < 6.0:
            continue
        sides = (shared_side(r, leaves[j]) for j in halls)
        if not any(side and side[3] - side[2] > 4 for side in sides):
            halls.add(i)
    return halls


def assign_types(leaves: list[Rect], rng: np.random.Generator, sc: SizeClass) -> list[str]:
    """Type rooms: strips become hallways (not two side by side); the rest get a composition.

    The composition is :data:`CORE_TYPES` plus weighted draws under the caps of
    :data:`ROOM_RULES`. Core types are matched first, then the others in order of (jittered)
    typical area; each takes the largest remaining room wide enough for it, or the smallest for
    small types (typical area under 8 m²). A type that fits nowhere is dropped and the rooms
    left over get a type that fits them.
    """
    halls = hallway_strips(leaves)
    types = ["hallway" if i in halls else "" for i in range(len(leaves))]
    free = sorted((i for i, t in enumerate(types) if not t), key=lambda i: -leaves[i].area_m2)
    caps = {t: (sc.living_rooms if t == "living_room" else r.cap) for t, r in ROOM_RULES.items()}
    wanted = list(CORE_TYPES[: len(free)])
    while len(wanted) < len(free):
        wanted.append(_draw_type(rng, caps, wanted, lambda t: True))
    core, extra = wanted[: len(CORE_TYPES)], wanted[len(CORE_TYPES) :]
    jitter = rng.uniform(0.75, 1.33, size=len(extra))
    extra = [
        extra[i]
        for i in sorted(range(len(extra)), key=lambda i: -ROOM_RULES[extra[i]].area * jitter[i])
    ]
    for t in core + extra:
        fits = [j for j in free if leaves[j].min_side_m >= ROOM_RULES[t].min_side]
        if fits:
            pick = fits[-1] if ROOM_RULES[t].area < 8.0 else fits[0]
            free.remove(pick)
            types[pick] = t
    for j in free:
        types[j] = _draw_type(
            rng, caps, types, lambda t, j=j: leaves[j].min_side_m >= ROOM_RULES[t].min_side
        )
    return types


def _draw_type(
    rng: np.random.Generator, caps: dict[str, int], taken: list[str], ok: Callable[[str], bool]
) -> str:
    """A room type drawn by weight among those under their cap for which ``ok`` holds."""
    cands = [
        t for t, r in ROOM_RULES.items() if r.weight > 0 and taken.count(t) < caps[t] and ok(t)
    ]
    if not cands:
        return "closet"
    weights = np.array([ROOM_RULES[t].weight for t in cands])
    return cands[int(rng.choice(len(cands), p=weights / weights.sum()))]


def _tiny_types(leaves: list[Rect], rng: np.random.Generator) -> list[str]:
    """The two-room house: a pair from :data:`TINY_PAIRS`, the first type in the larger room."""
    pair = TINY_PAIRS[int(rng.integers(len(TINY_PAIRS)))]
    big = 0 if leaves[0].area_m2 >= leaves[1].area_m2 else 1
    out = ["", ""]
    out[big], out[1 - big] = pair
    return out


def shared_side(a: Rect, b: Rect) -> tuple[str, int, int, int, bool] | None:
    """Common wall of two rects: (axis, line, lo, hi, a_is_below_or_left) in cells, or None."""
    for axis, (a0, a1, b0, b1), (alo, ahi, blo, bhi) in (
        ("y", (a.x0, a.x1, b.x0, b.x1), (a.y0, a.y1, b.y0, b.y1)),
        ("x", (a.y0, a.y1, b.y0, b.y1), (a.x0, a.x1, b.x0, b.x1)),
    ):
        if a1 == b0 or b1 == a0:
            lo, hi = max(alo, blo), min(ahi, bhi)
            if hi > lo:
                return axis, (a1 if a1 == b0 else a0), lo, hi, a1 == b0
    return None


def room_side(a: PlanRoom, b: PlanRoom) -> tuple[str, int, int, int, bool] | None:
    """:func:`shared_side` of two rooms (of their rects; L rooms: of their parts).

    For L rooms: the longest common wall of any two parts (first on ties), so a door
    always lies on a real shared wall.
    """
    if a.wing is None and b.wing is None:
        return shared_side(a.rect, b.rect)
    best = None
    for pa in a.parts:
        for pb in b.parts:
            side = shared_side(pa, pb)
            if side is not None and (best is None or side[3] - side[2] > best[3] - best[2]):
                best = side
    return best


def _door(
    rng: np.random.Generator, rooms: tuple[int, int], axis: str, line: int, lo: int, hi: int
) -> PlanDoor:
    """A door of a random standard width at a random 0.25 m position on the shared side."""
    width = float(rng.choice(DOOR_WIDTHS))
    s0 = lo * GRID + DOOR_MARGIN + width / 2
    s1 = hi * GRID - DOOR_MARGIN - width / 2
    steps = np.arange(math.ceil(s0 / 0.25) * 0.25, s1 + 1e-9, 0.25)
    centre = float(rng.choice(steps)) if len(steps) else (s0 + s1) / 2
    return PlanDoor(rooms, axis, line * GRID, centre, width)


def connect(rooms: list[PlanRoom], rng: np.random.Generator, sc: SizeClass) -> list[PlanDoor]:
    """Doors: open corridor junctions, a random spanning tree preferring corridors, extra loops."""
    parent = list(range(len(rooms)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    doors: list[PlanDoor] = []
    edges: list[tuple[float, int, int, tuple[str, int, int, int, bool]]] = []
    for i, a in enumerate(rooms):
        for j in range(i + 1, len(rooms)):
            b = rooms[j]
            side = room_side(a, b)
            if side is None:
                continue
            axis, line, lo, hi, a_first = side
            pair = (i, j) if a_first else (j, i)
            halls = (a.type == "hallway") + (b.type == "hallway")
            if hi - lo < MIN_DOOR_OVERLAP_CELLS:
                continue
            if halls == 2 and hi - lo <= CORRIDOR_CELLS + 1:
                mid = (lo + hi) * GRID / 2
                doors.append(PlanDoor(pair, axis, line * GRID, mid, (hi - lo) * GRID, True))
                parent[find(i)] = find(j)
            else:
                weight = 2.0 - halls + float(rng.random())
                if frozenset((a.type, b.type)) in AFFINITY:
                    weight -= 0.8
                if not sc.corridor and {"living_room", "entryway"} & {a.type, b.type}:
                    weight -= 0.5
                edges.append((weight, i, j, side))
    edges.sort()
    spare = []
    for _, i, j, side in edges:
        axis, line, lo, hi, a_first = side
        pair = (i, j) if a_first else (j, i)
        if find(i) != find(j):
            parent[find(i)] = find(j)
            doors.append(_door(rng, pair, axis, line, lo, hi))
        elif not {rooms[i].type, rooms[j].type} & PRIVATE:
            spare.append((pair, axis, line, lo, hi))
    n_extra = int(rng.integers(sc.extra_doors[0], sc.extra_doors[1] + 1))
    for k in rng.permutation(len(spare))[:n_extra]:
        doors.append(_door(rng, *spare[int(k)]))
    doors.sort(key=lambda d: (d.position[1], d.position[0]))
    return doors


def build_walls(plan: FloorPlan) -> list[WallPiece]:
    """Wall segments on every boundary between different rooms (or outside), minus openings.

    Walls run along grid lines; each shared boundary appears once. Pieces along x are extended
    by half a wall thickness at ends that are not door edges, so corners are closed.
    """
    owner = np.full((plan.width, plan.height), -1, dtype=int)
    for k, room in enumerate(plan.rooms):
        for r in room.parts:  # both parts of an L room: no wall between them
            owner[r.x0 : r.x1, r.y0 : r.y1] = k
    pad = np.pad(owner, 1, constant_values=-1)
    pieces: list[WallPiece] = []
    for axis in ("x", "y"):
        n_lines, n_cells = (plan.height, plan.width) if axis == "x" else (plan.width, plan.height)
        for line in range(n_lines + 1):
            if axis == "x":
                below, above = pad[1:-1, line], pad[1:-1, line + 1]
            else:
                below, above = pad[line, 1:-1], pad[line + 1, 1:-1]
            start = 0
            for c in range(1, n_cells + 1):
                if c < n_cells and (below[c], above[c]) == (below[start], above[start]):
                    continue
                if below[start] != above[start]:
                    pair = (int(below[start]), int(above[start]))
                    pieces += _cut_openings(plan, axis, line * GRID, start, c, pair)
                start = c
    return pieces


def _cut_openings(
    plan: FloorPlan, axis: str, line: float, c0: int, c1: int, pair: tuple[int, int]
) -> list[WallPiece]:
    """The pieces of the run [c0, c1) cells on a wall line that remain after door openings."""
    gaps = sorted(
        (d.centre - d.width / 2, d.centre + d.width / 2)
        for d in plan.doors
        if d.axis == axis and abs(d.line - line) < 1e-9 and set(d.rooms) == set(pair)
    )
    ext = WALL_THICKNESS / 2 if axis == "x" else 0.0
    out: list[WallPiece] = []
    pos, pos_ext = c0 * GRID, ext
    for g0, g1 in gaps + [(c1 * GRID, c1 * GRID)]:
        end_ext = ext if g0 == c1 * GRID else 0.0
        if g0 - pos > 1e-6:
            a, b = pos - pos_ext, g0 + end_ext
            p0, p1 = ((a, line), (b, line)) if axis == "x" else ((line, a), (line, b))
            out.append(WallPiece(p0, p1, pair))
        pos, pos_ext = g1, 0.0
    return out
