"""Floor plans of ``house-gen-v2``: shaped footprints, bending hallways, open plan, varied doors.

v1's grid machinery (:mod:`.floorplan`: BSP, room typing, doors, walls) is reused unchanged;
v2 changes what it is given and post-processes the doors:

* **footprints** (:data:`FOOTPRINTS`): rectangle, L, T, U and courtyard (a ring round an open
  void), as a union of grid rectangles; cells outside it are outside the house, so
  :func:`.floorplan.build_walls` closes them with exterior walls;
* **hallways**: per footprint a strip along each wing, joined into a bending (L), branching
  (T) or U-shaped hallway, or a loop round the courtyard; with some chance (and always in
  small houses) there is no hallway and rooms open into each other;
* **open plan**: living room, dining room and kitchen that touch are joined by a wide opening
  over almost their whole shared wall, with no lintel (listed in ``open_doors``);
* **doorways** of varied width (0.8–1.2 m; wide openings up to the shared wall);
* **L-shaped rooms** (medium and large houses): with chance ``l_room_prob`` per living room,
  bedroom or office, the room absorbs a smaller adjacent leaf whose side it shares with one
  end aligned, so the union is an L (``PlanRoom.wing``; no wall between the two parts).

Randomness comes only from the generator passed in.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from tampnav_bench.scenes.procgen import floorplan as fp
from tampnav_bench.scenes.procgen.floorplan import CORRIDOR_CELLS, GRID, FloorPlan, PlanRoom, Rect

FOOTPRINTS = ("rectangle", "L", "T", "U", "courtyard")
#: Door widths of v2 (metres); wide openings are sized to the shared wall instead.
DOOR_WIDTHS_V2 = (0.8, 0.85, 0.9, 0.95, 1.0, 1.1, 1.2)
OPEN_TYPES = frozenset({"living_room", "dining_room", "kitchen"})
#: Wall kept at each end of an open-plan opening, metres.
OPEN_MARGIN = 0.3
#: Room types that may become L-shaped, and the leaf types they may absorb as the L's wing.
L_HOSTS = ("living_room", "bedroom", "office")
L_WINGS = frozenset({"closet", "office", "bedroom", "laundry", "entryway", "bathroom"})
#: Smallest step (cells) between the two parts' ends, so an L is clearly not a rectangle.
L_MIN_STEP = 3


@dataclass(frozen=True)
class SizeClassV2:
    """Bounding box (cells), room count, footprint weights, hallway and open-plan chances."""

    width: tuple[int, int]
    height: tuple[int, int]
    rooms: tuple[int, int]
    footprints: dict[str, float]
    corridor_prob: float
    open_plan_prob: float
    extra_doors: tuple[int, int]
    living_rooms: int = 1
    small_cut: float = 0.3
    objects_per_room: int = 14
    #: Chance per living room / bedroom / office of becoming an L (see :func:`_l_rooms`).
    l_room_prob: float = 0.0

    def v1(self, corridor: bool) -> fp.SizeClass:
        """The v1 size class the reused BSP, typing and door code read."""
        return fp.SizeClass(self.width, self.height, self.rooms, corridor,
                            extra_doors=self.extra_doors, living_rooms=self.living_rooms,
                            objects_per_room=self.objects_per_room, small_cut=self.small_cut)


SIZE_CLASSES_V2: dict[str, SizeClassV2] = {
    "tiny": SizeClassV2((11, 13), (8, 8), (2, 2), {"rectangle": 1.0}, 0.0, 1.0, (0, 0),
                        objects_per_room=3, small_cut=0.0),
    "small": SizeClassV2((18, 24), (14, 18), (4, 6), {"rectangle": 0.5, "L": 0.5}, 0.0, 0.6,
                         (0, 1), small_cut=0.15),
    "medium": SizeClassV2((28, 34), (22, 26), (7, 10),
                          {"rectangle": 0.25, "L": 0.3, "T": 0.2, "U": 0.25}, 0.6, 0.5, (1, 2),
                          l_room_prob=0.35),
    "large": SizeClassV2((44, 56), (34, 42), (15, 19),
                         {"rectangle": 0.15, "L": 0.25, "T": 0.2, "U": 0.2, "courtyard": 0.2},
                         0.8, 0.5, (2, 4), living_rooms=2, small_cut=0.4, l_room_prob=0.3),
}


def _wings(shape: str, w: int, h: int, rng: np.random.Generator) -> list[Rect]:
    """The footprint as disjoint rectangles ("wings"); the first is the main one."""
    def span(lo: float, hi: float, n: int) -> int:
        return int(rng.integers(int(lo * n), int(hi * n) + 1))

    if shape == "rectangle":
        return [Rect(0, 0, w, h)]
    if shape == "L":
        a, b = span(0.4, 0.55, w), span(0.4, 0.55, h)
        return [Rect(0, 0, w, h - b), Rect(0, h - b, w - a, h)]
    if shape == "T":
        bar = span(0.4, 0.5, h)
        stem = span(0.36, 0.46, w)
        x0 = (w - stem) // 2 + int(rng.integers(-2, 3))
        return [Rect(0, h - bar, w, h), Rect(x0, 0, x0 + stem, h - bar)]
    if shape == "U":
        bar = span(0.38, 0.45, h)
        arm = span(0.3, 0.36, w)
        return [Rect(0, 0, w, bar), Rect(0, bar, arm, h), Rect(w - arm, bar, w, h)]
    if shape == "courtyard":
        dx, dy = span(0.3, 0.34, w), span(0.3, 0.34, h)
        return [Rect(0, 0, w, dy), Rect(0, h - dy, w, h), Rect(0, dy, dx, h - dy),
                Rect(w - dx, dy, w, h - dy)]
    raise ValueError(f"unknown footprint {shape!r}; valid: {', '.join(FOOTPRINTS)}")


def _mid(lo: int, hi: int, rng: np.random.Generator) -> int:
    """Start of a corridor strip near the middle of [lo, hi), leaving ≥ 4 cells either side."""
    m = (lo + hi - CORRIDOR_CELLS) // 2 + int(rng.integers(-1, 2))
    return int(np.clip(m, lo + 4, hi - 4 - CORRIDOR_CELLS))


def _hallways(shape: str, wings: list[Rect], rng: np.random.Generator) -> list[Rect]:
    """Corridor strips joining the wings (bend, branch, U or loop); [] when they do not fit."""
    C = CORRIDOR_CELLS
    main = wings[0]
    long_x = main.w >= main.h
    if shape == "courtyard":
        top, bottom, left, right = wings[1], wings[0], wings[2], wings[3]
        if min(bottom.h, top.h, left.w, right.w) < C + 5:
            return []
        # A loop hugging the courtyard: strips on the inner side of each wing.
        return [Rect(left.x1 - C, bottom.y1 - C, right.x0 + C, bottom.y1),
                Rect(left.x1 - C, top.y0, right.x0 + C, top.y0 + C),
                Rect(left.x1 - C, bottom.y1, left.x1, top.y0),
                Rect(right.x0, bottom.y1, right.x0 + C, top.y0)]
    if shape == "rectangle":
        if long_x and main.h >= 2 * 4 + C:
            y = _mid(main.y0, main.y1, rng)
            return [Rect(main.x0, y, main.x1, y + C)]
        if not long_x and main.w >= 2 * 4 + C:
            x = _mid(main.x0, main.x1, rng)
            return [Rect(x, main.y0, x + C, main.y1)]
        return []
    # L, T, U: a strip along the main wing, then one up (or down) each other wing.
    if main.h < 2 * 4 + C:
        return []
    y = _mid(main.y0, main.y1, rng)
    strips = [Rect(main.x0, y, main.x1, y + C)]
    for wing in wings[1:]:
        if wing.w < 2 * 4 + C:
            return []
        x = _mid(wing.x0, wing.x1, rng)
        if wing.y0 >= main.y1:  # above the main wing: from the strip's top to the wing's end
            strips.append(Rect(x, y + C, x + C, wing.y1))
        else:  # below (T stem)
            strips.append(Rect(x, wing.y0, x + C, y))
    if shape == "L" and rng.random() < 0.6:
        # A bend rather than a T: the main strip starts at the branch.
        b = strips[1]
        strips[0] = Rect(b.x0, y, main.x1, y + C)
    return strips


def _blocks(wings: list[Rect], halls: list[Rect], w: int, h: int) -> list[Rect]:
    """The footprint minus the hallways as greedy maximal rectangles (row-major)."""
    free = np.zeros((w, h), dtype=bool)
    for r in wings:
        free[r.x0 : r.x1, r.y0 : r.y1] = True
    for r in halls:
        free[r.x0 : r.x1, r.y0 : r.y1] = False
    out: list[Rect] = []
    for y in range(h):
        for x in range(w):
            if not free[x, y]:
                continue
            x1 = x
            while x1 < w and free[x1, y]:
                x1 += 1
            y1 = y + 1
            while y1 < h and free[x:x1, y1].all():
                y1 += 1
            free[x:x1, y:y1] = False
            out.append(Rect(x, y, x1, y1))
    return out


def make_floorplan_v2(rng: np.random.Generator, sc: SizeClassV2, two_room: bool = False
                      ) -> tuple[FloorPlan, dict[str, Any]]:
    """Lay out, type, name and connect the rooms; also return the layout facts.

    Layout facts: ``footprint``, ``corridor`` (has hallway strips), ``open_doors`` (indices
    of plan doors that are open-plan openings).
    """
    w = int(rng.integers(sc.width[0], sc.width[1] + 1))
    h = int(rng.integers(sc.height[0], sc.height[1] + 1))
    names, weights = zip(*sorted(sc.footprints.items()))
    p = np.array(weights, dtype=float)
    shape = str(names[int(rng.choice(len(names), p=p / p.sum()))])
    foot = _wings(shape, w, h, rng)
    halls = _hallways(shape, foot, rng) if rng.random() < sc.corridor_prob else []
    v1 = sc.v1(bool(halls))
    if two_room:
        v1 = replace(fp.SIZE_CLASSES["tiny"])
    blocks = [b for b in _blocks(foot, halls, w, h)]
    target = int(rng.integers(sc.rooms[0], sc.rooms[1] + 1))
    leaves = fp._bsp(blocks, max(target, len(blocks)), rng, v1)
    types = fp._tiny_types(leaves, rng) if two_room else fp.assign_types(leaves, rng, v1)
    # L rooms draw from a child of the layout generator (``spawn`` leaves the parent's stream
    # untouched), so houses without an L room keep exactly the doors they had before.
    wings = _l_rooms(leaves, types, rng.spawn(1)[0], sc.l_room_prob) if sc.l_room_prob else {}
    rooms = [PlanRoom(r, "hallway") for r in halls]
    absorbed = set(wings.values())
    rooms += [PlanRoom(r, t, wing=leaves[wings[i]] if i in wings else None)
              for i, (r, t) in enumerate(zip(leaves, types)) if i not in absorbed]
    rooms.sort(key=lambda r: (r.rect.y0, r.rect.x0))
    counts: Counter[str] = Counter()
    for room in rooms:
        counts[room.type] += 1
        room.name = f"{room.type}_{counts[room.type]}"
    doors = fp.connect(rooms, rng, v1)
    doors, open_idx = _vary_doors(rooms, doors, rng, sc.open_plan_prob)
    plan = FloorPlan(w, h, rooms, doors)
    return plan, {"footprint": shape, "corridor": bool(halls), "open_doors": open_idx,
                  "wings": len(foot)}


def forms_l(a: Rect, b: Rect) -> bool:
    """Whether two rects share part of a side with exactly one end aligned (union is an L)."""
    side = fp.shared_side(a, b)
    if side is None:
        return False
    axis = side[0]
    a0, a1, b0, b1 = (a.y0, a.y1, b.y0, b.y1) if axis == "y" else (a.x0, a.x1, b.x0, b.x1)
    if (a0 == b0) == (a1 == b1):
        return False
    return max(abs(a0 - b0), abs(a1 - b1)) >= L_MIN_STEP


def _l_rooms(leaves: list[Rect], types: list[str], rng: np.random.Generator,
             prob: float) -> dict[int, int]:
    """Pick L rooms: host leaf index → absorbed (wing) leaf index.

    Each leaf typed in :data:`L_HOSTS` (in leaf order) draws against ``prob``; on success
    it absorbs, drawn uniformly, one smaller neighbouring leaf of a :data:`L_WINGS` type
    (never the last room of a core type, a hallway, another host or wing) for which
    :func:`forms_l` holds. Contracting an adjacency edge keeps every room reachable.
    """
    counts = Counter(types)
    out: dict[int, int] = {}
    for i, t in enumerate(types):
        if t not in L_HOSTS or i in out.values() or rng.random() >= prob:
            continue
        taken = set(out) | set(out.values()) | {i}
        cands = [j for j, b in enumerate(leaves)
                 if j not in taken and types[j] in L_WINGS
                 and not (types[j] in fp.CORE_TYPES and counts[types[j]] <= 1)
                 and b.area_m2 < leaves[i].area_m2 and forms_l(leaves[i], b)]
        if not cands:
            continue
        j = cands[int(rng.integers(len(cands)))]
        out[i] = j
        counts[types[j]] -= 1
    return out


def _vary_doors(rooms: list[PlanRoom], doors: list[fp.PlanDoor], rng: np.random.Generator,
                open_prob: float) -> tuple[list[fp.PlanDoor], list[int]]:
    """Redraw door widths (v2 range) and open up living/dining/kitchen pairs.

    Also adds an opening between open-plan rooms that touch but got no door.
    """
    out: list[fp.PlanDoor] = []
    open_pairs: set[frozenset[int]] = set()
    if rng.random() < open_prob:
        for i, a in enumerate(rooms):
            for j in range(i + 1, len(rooms)):
                b = rooms[j]
                if {a.type, b.type} <= OPEN_TYPES and a.type != b.type:
                    side = fp.room_side(a, b)
                    if side and (side[3] - side[2]) * GRID >= 2.0:
                        open_pairs.add(frozenset((i, j)))
    done: set[frozenset[int]] = set()
    for d in doors:
        pair = frozenset(d.rooms)
        if d.junction:
            out.append(d)
            continue
        side = fp.room_side(rooms[d.rooms[0]], rooms[d.rooms[1]])
        assert side is not None
        axis, line, lo, hi, _ = side
        if pair in open_pairs:
            if pair in done:
                continue
            done.add(pair)
            out.append(_opening(d.rooms, axis, line, lo, hi))
            continue
        width = float(rng.choice(DOOR_WIDTHS_V2))
        s0 = lo * GRID + fp.DOOR_MARGIN + width / 2
        s1 = hi * GRID - fp.DOOR_MARGIN - width / 2
        if s1 < s0:
            out.append(d)
            continue
        steps = np.arange(np.ceil(s0 / 0.25) * 0.25, s1 + 1e-9, 0.25)
        centre = float(rng.choice(steps)) if len(steps) else (s0 + s1) / 2
        out.append(replace(d, centre=centre, width=width))
    for pair in sorted(open_pairs - done, key=sorted):
        i, j = sorted(pair)
        side = fp.room_side(rooms[i], rooms[j])
        assert side is not None
        axis, line, lo, hi, a_first = side
        out.append(_opening((i, j) if a_first else (j, i), axis, line, lo, hi))
    out.sort(key=lambda d: (d.position[1], d.position[0]))
    open_idx = [k for k, d in enumerate(out) if frozenset(d.rooms) in open_pairs]
    return out, open_idx


def _opening(pair: tuple[int, int], axis: str, line: int, lo: int, hi: int) -> fp.PlanDoor:
    """A frameless opening over the shared wall minus OPEN_MARGIN at each end."""
    a, b = lo * GRID + OPEN_MARGIN, hi * GRID - OPEN_MARGIN
    return fp.PlanDoor(pair, axis, line * GRID, (a + b) / 2, b - a)


def room_graph_shape(plan: FloorPlan) -> str:
    """A coarse name for the room graph: ``tree``/``loops`` and ``spine``/``hub``/``none``.

    ``spine``: hallway pieces touch at least half the rooms; ``hub``: a non-hallway room
    has doors to at least four rooms; else ``none``.
    """
    adj: dict[int, set[int]] = {i: set() for i in range(len(plan.rooms))}
    for d in plan.doors:
        a, b = d.rooms
        adj[a].add(b)
        adj[b].add(a)
    edges = sum(len(v) for v in adj.values()) // 2
    loops = "loops" if edges >= len(plan.rooms) else "tree"
    halls = [i for i, r in enumerate(plan.rooms) if r.type == "hallway"]
    on_hall = {j for i in halls for j in adj[i]} - set(halls)
    rooms = len(plan.rooms) - len(halls)
    if halls and len(on_hall) >= rooms / 2:
        core = "spine"
    elif any(len(adj[i]) >= 4 for i in range(len(plan.rooms)) if i not in halls):
        core = "hub"
    else:
        core = "none"
    return f"{loops}/{core}"
