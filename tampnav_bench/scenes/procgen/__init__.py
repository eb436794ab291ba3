"""Procedural houses: ``generate_house(seed, size)`` returns a deterministic :class:`HouseSpec`.

A house is a multi-room floor plan on a 0.5 m grid (:mod:`.floorplan`), furnished from
per-room programs of multi-part primitive objects (:mod:`.furniture`), with procedural floor
and wall textures (:mod:`.textures`); :mod:`.generator` puts them together.
"""

from collections.abc import Callable

from tampnav_bench.scenes.procgen.generator import GENERATOR_VERSION, SIZES, generate_house
from tampnav_bench.scenes.procgen.generator_v2 import GENERATOR_VERSION_V2, generate_house_v2
from tampnav_bench.scenes.procgen.textures import render_texture
from tampnav_bench.scenes.spec import HouseSpec

#: Every house generator by version: generated scene ids resolve through this table.
HOUSE_GENERATORS: dict[str, Callable[[int, str], HouseSpec]] = {
    GENERATOR_VERSION: generate_house,
    GENERATOR_VERSION_V2: generate_house_v2,
}

#: Revisions of a generator made before its benchmarks were released (house-gen-v2 r2:
#: L-shaped rooms, three room-light slots). Recorded in each built scene's ``scene.json``; a
#: cached scene of another revision is rebuilt. Generators not listed have no revisions.
GENERATOR_REVISIONS: dict[str, int] = {GENERATOR_VERSION_V2: 2}

__all__ = [
    "GENERATOR_REVISIONS", "GENERATOR_VERSION", "GENERATOR_VERSION_V2", "HOUSE_GENERATORS",
    "SIZES", "generate_house",
    "generate_house_v2", "render_texture",
]
