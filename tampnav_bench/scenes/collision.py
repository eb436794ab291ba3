"""Convex decomposition of non-convex meshes for collision, cached by mesh content hash.

MuJoCo collides with each mesh's convex hull, so a non-convex part (an L-shaped sofa, an
imported chair) must be split into convex pieces. CoACD takes seconds for a small mesh and
minutes for a large one, so results are cached under ``cache_dir()/coacd`` keyed by the hash
of the vertices, faces and CoACD settings: rebuilding a scene reuses them.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import numpy as np

from tampnav_bench.paths import cache_dir

COACD_SETTINGS = {"threshold": 0.05, "max_convex_hull": 16, "seed": 0}
CACHE_VERSION = "coacd-cache-v1"


def mesh_hash(vertices: np.ndarray, faces: np.ndarray) -> str:
    """Content hash of a mesh (rounded to 0.1 mm) and the decomposition settings."""
    h = hashlib.sha256(CACHE_VERSION.encode())
    h.update(np.round(np.asarray(vertices, dtype=np.float64), 4).tobytes())
    h.update(np.asarray(faces, dtype=np.int64).tobytes())
    h.update(repr(sorted(COACD_SETTINGS.items())).encode())
    return h.hexdigest()[:32]


def _is_convex(vertices: np.ndarray, faces: np.ndarray) -> bool:
    import trimesh

    m = trimesh.Trimesh(vertices=vertices, faces=faces, process=True)
    return bool(m.is_volume and m.is_convex)


def convex_pieces(
    vertices: np.ndarray, faces: np.ndarray, cache: Path | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Convex pieces (vertices, faces) covering the mesh; the mesh itself when convex."""
    # Copies: CoACD normalises its input arrays in place.
    vertices = np.array(vertices, dtype=np.float64, copy=True)
    faces = np.array(faces, dtype=np.int64, copy=True)
    if _is_convex(vertices, faces):
        return [(vertices, faces)]
    root = Path(cache) if cache is not None else cache_dir() / "coacd"
    path = root / f"{mesh_hash(vertices, faces)}.npz"
    if path.exists():
        with np.load(path) as z:
            n = int(z["n"])
            return [(z[f"v{i}"], z[f"f{i}"]) for i in range(n)]
    import coacd

    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(vertices.copy(), faces.copy()), **COACD_SETTINGS)
    pieces = [(np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64)) for v, f in parts]
    root.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    arrays = {"n": np.array(len(pieces))}
    for i, (v, f) in enumerate(pieces):
        arrays[f"v{i}"], arrays[f"f{i}"] = v, f
    np.savez(buf, **arrays)
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(path)
    return pieces
