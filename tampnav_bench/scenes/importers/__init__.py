"""Real indoor meshes (glTF/GLB, OBJ, PLY; Habitat navmesh and semantics) → tampnav scenes.

Public API: :data:`IMPORTER_VERSION`, :class:`ImportSettings`, :class:`ImportedLevel`,
:func:`import_scene` and :func:`level_for` (see :mod:`tampnav_bench.scenes.importers.build`).
"""

from tampnav_bench.scenes.importers.build import (
    IMPORTER_VERSION,
    ImportedLevel,
    ImportSettings,
    import_scene,
    level_for,
)

__all__ = ["IMPORTER_VERSION", "ImportSettings", "ImportedLevel", "import_scene", "level_for"]
