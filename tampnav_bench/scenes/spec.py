"""The house description shared by the generator, the MJCF builder and the semantics file.

A :class:`HouseSpec` is plain data: what a house *is* (rooms, walls, doors, objects made of
parts), independent of how it is simulated. The procedural generator produces one, the MJCF
builder turns it into a MuJoCo model, and its JSON form (plus the geom names the builder fills
in) is the scene's ``semantics.json``.

Conventions: MuJoCo world frame, z up, metres, floor at z = 0; yaw in radians about +z,
counter-clockwise from +x. Rooms are axis-aligned polygons given counter-clockwise.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

SEMANTICS_VERSION = "semantics-v1"

ROOM_TYPES = (
    "bedroom",
    "bathroom",
    "kitchen",
    "living_room",
    "dining_room",
    "office",
    "hallway",
    "laundry",
    "closet",
    "entryway",
)


@dataclass(frozen=True)
class Part:
    """One rigid piece of an object, in the object's local frame (origin on the floor).

    ``shape`` is ``box`` (``size`` = half extents x, y, z), ``cylinder`` (``size`` = radius,
    half height, unused) or ``mesh`` (``mesh`` = a file name under the scene's ``assets/``;
    ``size`` = scale). ``collide`` False makes the part visual only (rugs, pictures).
    """

    shape: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    yaw: float = 0.0
    collide: bool = True
    mesh: str | None = None


@dataclass(frozen=True)
class ObjectInstance:
    """A piece of furniture or an object: a category, a colour name, a room, and its parts."""

    instance_id: int
    category: str
    colour: str
    room: str
    pos: tuple[float, float, float]
    yaw: float
    parts: tuple[Part, ...]
    #: Axis-aligned world bounding box [[xmin, ymin, zmin], [xmax, ymax, zmax]].
    bbox: tuple[tuple[float, float, float], tuple[float, float, float]]
    #: MuJoCo geom names that belong to this object (filled in by the MJCF builder).
    geoms: tuple[str, ...] = ()


@dataclass(frozen=True)
class Room:
    """A room: a name unique in the house (``bedroom_1``), a type from ROOM_TYPES, a polygon."""

    name: str
    type: str
    polygon: tuple[tuple[float, float], ...]
    floor_material: str
    wall_material: str
    ceiling_material: str = "ceiling_white"


@dataclass(frozen=True)
class Door:
    """A doorway (an opening in a wall) between two rooms.

    ``axis`` is ``x`` when the wall it cuts runs along x (the door is crossed along y).
    """

    door_id: int
    position: tuple[float, float]
    width: float
    axis: str
    rooms: tuple[str, str]


@dataclass(frozen=True)
class Wall:
    """A straight wall segment (door gaps already cut out), centred on the segment p0-p1."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    thickness: float
    height: float
    #: Room names on either side ("" for outside); used to pick the visible material per side.
    rooms: tuple[str, str] = ("", "")


@dataclass(frozen=True)
class Material:
    """A named material: a procedural texture recipe and a base colour."""

    name: str
    #: Texture recipe: one of the generator's texture kinds (``paint``, ``wood``, ``tile``, ...).
    texture: str
    rgb: tuple[float, float, float]
    #: Metres covered by one repeat of the texture.
    tile: float = 1.0


@dataclass(frozen=True)
class HouseSpec:
    """Everything a house is. Deterministic output of the generator for (version, seed, size)."""

    generator: str
    seed: int
    size: str
    wall_height: float
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]
    walls: tuple[Wall, ...]
    objects: tuple[ObjectInstance, ...]
    materials: tuple[Material, ...]
    #: Footprint of the house [[xmin, ymin], [xmax, ymax]].
    bounds: tuple[tuple[float, float], tuple[float, float]]
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def scene_id(self) -> str:
        """Stable identifier and folder name, e.g. ``house-gen-v1-medium-s0042``."""
        return scene_id_for(self.generator, self.size, self.seed)

    def room(self, name: str) -> Room:
        """Return the room called ``name``."""
        for r in self.rooms:
            if r.name == name:
                return r
        raise KeyError(f"no room named {name!r} in {self.scene_id}")

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (the body of ``semantics.json``)."""
        d = asdict(self)
        d["semantics_version"] = SEMANTICS_VERSION
        d["scene_id"] = self.scene_id
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> HouseSpec:
        """Inverse of :meth:`to_json`; raises KeyError/TypeError on malformed input."""

        def tup(x: Any) -> Any:
            return tuple(tup(v) for v in x) if isinstance(x, list) else x

        def part(p: dict[str, Any]) -> Part:
            return Part(**{k: tup(v) for k, v in p.items()})

        def obj(o: dict[str, Any]) -> ObjectInstance:
            o = dict(o)
            o["parts"] = tuple(part(p) for p in o["parts"])
            return ObjectInstance(**{k: (v if k == "parts" else tup(v)) for k, v in o.items()})

        return cls(
            generator=d["generator"],
            seed=int(d["seed"]),
            size=d["size"],
            wall_height=float(d["wall_height"]),
            rooms=tuple(Room(**{k: tup(v) for k, v in r.items()}) for r in d["rooms"]),
            doors=tuple(Door(**{k: tup(v) for k, v in r.items()}) for r in d["doors"]),
            walls=tuple(Wall(**{k: tup(v) for k, v in r.items()}) for r in d["walls"]),
            objects=tuple(obj(o) for o in d["objects"]),
            materials=tuple(Material(**{k: tup(v) for k, v in m.items()}) for m in d["materials"]),
            bounds=tup(d["bounds"]),
            extra=d.get("extra", {}),
        )


def scene_id_for(generator: str, size: str, seed: int) -> str:
    """The scene id of a generated house: generator version, size class and seed."""
    return f"{generator}-{size}-s{seed:04d}"


def write_json(path: Path, data: Any) -> None:
    """Write JSON deterministically (sorted keys, fixed separators, trailing newline)."""
    text = json.dumps(data, sort_keys=True, indent=1, separators=(",", ": "))
    Path(path).write_text(text + "\n")
