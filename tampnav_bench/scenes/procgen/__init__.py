"""Procedural houses: ``generate_house(seed, size)`` returns a deterministic :class:`HouseSpec`.

A house is a multi-room floor plan on a 0.5 m grid (:mod:`.floorplan`), furnished from
per-room programs of multi-part primitive objects (:mod:`.furniture`), with procedural floor
and wall textures (:mod:`.textures`); :mod:`.generator` puts them together.
"""

from tampnav_bench.scenes.procgen.generator import GENERATOR_VERSION, SIZES, generate_house
from tampnav_bench.scenes.procgen.textures import render_texture

__all__ = ["GENERATOR_VERSION", "SIZES", "generate_house", "render_texture"]
