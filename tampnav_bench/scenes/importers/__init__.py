"""Importers of real indoor scenes (meshes, Habitat navmeshes, semantic annotations)."""
