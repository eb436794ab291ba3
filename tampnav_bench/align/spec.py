"""Constants of the CPU pointer policy that need no torch: its camera rig and action grid."""

from __future__ import annotations

from tampnav_bench.sim.rig import CameraRig

#: The paper's four views (same FOV and height) at 64 × 64: cheap to render and to learn from.
ALIGN_RIG = CameraRig(name="align-64", width=64, height=64)
#: The pixel head points at the centre of one cell of a GRID × GRID grid of a view.
GRID = 8


def cell_to_pixel(cell: int, width: int, height: int, grid: int = GRID) -> tuple[float, float]:
    """Centre pixel (u, v) of grid cell ``cell`` (row-major) in a W × H view."""
    if not 0 <= cell < grid * grid:
        raise ValueError(f"cell {cell} not in 0..{grid * grid - 1}")
    r, c = divmod(cell, grid)
    return (c + 0.5) * width / grid - 0.5, (r + 0.5) * height / grid - 0.5
