"""Triangle-mesh helpers for the MJCF builder: primitive meshes, merging, deterministic OBJ.

Static visual geometry is merged into a few meshes because each separate geom costs draw
calls on every observation (measured: 2,000 boxes 66 ms vs the same boxes merged 26 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

BOX_FACES = np.array(
    [
        [0, 2, 1], [0, 3, 2],  # bottom (z-)
        [4, 5, 6], [4, 6, 7],  # top (z+)
        [0, 1, 5], [0, 5, 4],  # y-
        [2, 3, 7], [2, 7, 6],  # y+
        [1, 2, 6], [1, 6, 5],  # x+
        [3, 0, 4], [3, 4, 7],  # x-
    ],
    dtype=np.int64,
)  # fmt: skip


@dataclass
class MeshBuilder:
    """Accumulates triangles (with optional world-scaled UVs) into one mesh."""

    vertices: list[np.ndarray] = field(default_factory=list)
    faces: list[np.ndarray] = field(default_factory=list)
    uvs: list[np.ndarray] = field(default_factory=list)
    _n: int = 0

    def add(self, v: np.ndarray, f: np.ndarray, uv: np.ndarray | None = None) -> None:
        """Append vertices ``v`` (N×3), faces ``f`` (indices into v) and UVs (N×2)."""
        self.vertices.append(np.asarray(v, dtype=np.float64))
        self.faces.append(np.asarray(f, dtype=np.int64) + self._n)
        self.uvs.append(np.zeros((len(v), 2)) if uv is None else np.asarray(uv, dtype=np.float64))
        self._n += len(v)

    @property
    def empty(self) -> bool:
        """True when nothing was added."""
        return self._n == 0

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(vertices, faces, uvs) as stacked arrays."""
        return np.vstack(self.vertices), np.vstack(self.faces), np.vstack(self.uvs)

    def to_obj(self, with_uv: bool) -> str:
        """Deterministic OBJ text (fixed float format): same geometry, same bytes."""
        v, f, uv = self.arrays()
        lines = [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in v]
        if with_uv:
            lines += [f"vt {a:.5f} {b:.5f}" for a, b in uv]
            lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in f]
        else:
            lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
        return "\n".join(lines) + "\n"


def rot_z(yaw: float) -> np.ndarray:
    """3×3 rotation about +z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 8 corners of an axis-aligned box, ordered to match BOX_FACES."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return np.array(
        [
            [x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
            [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1],
        ]
    )  # fmt: skip


def box_mesh(half: np.ndarray, pos: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """A box with half extents ``half`` centred at ``pos`` rotated by ``yaw``."""
    v = box_corners(-np.asarray(half), np.asarray(half)) @ rot_z(yaw).T + np.asarray(pos)
    return v, BOX_FACES


def cylinder_mesh(
    radius: float, half_height: float, pos: np.ndarray, segments: int = 20
) -> tuple[np.ndarray, np.ndarray]:
    """A closed upright cylinder centred at ``pos``."""
    a = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    bottom = np.column_stack([ring, np.full(segments, -half_height)])
    top = np.column_stack([ring, np.full(segments, half_height)])
    v = np.vstack([bottom, top, [[0, 0, -half_height], [0, 0, half_height]]]) + np.asarray(pos)
    cb, ct = 2 * segments, 2 * segments + 1
    f = []
    for i in range(segments):
        j = (i + 1) % segments
        f += [[i, j, segments + j], [i, segments + j, segments + i]]
        f += [[cb, j, i], [ct, segments + i, segments + j]]
    return v, np.array(f, dtype=np.int64)


def slab_uv(v: np.ndarray, along: np.ndarray, tile: float) -> np.ndarray:
    """World-scaled UVs for a wall slab: u along the wall, v up (one repeat per ``tile`` m)."""
    return np.column_stack([(v[:, :2] @ along) / tile, v[:, 2] / tile])


def floor_uv(v: np.ndarray, tile: float) -> np.ndarray:
    """World-scaled UVs for a horizontal slab (x, y)."""
    return v[:, :2] / tile
