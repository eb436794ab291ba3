"""Procedural floor and wall textures, and the catalogue of named materials that use them.

:func:`render_texture` turns a :class:`Material` into a small RGB image. Each recipe kind
(``paint``, ``wood``, ``tile``, ``carpet``, ``marble``, ``stone``, ``checker``) is built from
periodic noise and periodic patterns, so the image tiles without visible seams. The random
details are seeded from ``zlib.crc32`` of the material name (stable across processes and
platforms, unlike ``hash()``), so a material always looks the same.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np
from PIL import Image

from tampnav_bench.scenes.spec import Material

Array = np.ndarray


def _periodic_noise(rng: np.random.Generator, px: int, cells: int) -> Array:
    """Smooth value noise in [0, 1] on a px×px torus with ``cells`` lattice cells per side."""
    grid = rng.random((cells, cells))
    u = np.arange(px) * cells / px
    i0 = np.floor(u).astype(int)
    f = u - i0
    f = f * f * (3 - 2 * f)
    i1 = (i0 + 1) % cells
    rows = grid[i0][:, i0] * (1 - f)[None, :] + grid[i0][:, i1] * f[None, :]
    rows1 = grid[i1][:, i0] * (1 - f)[None, :] + grid[i1][:, i1] * f[None, :]
    return rows * (1 - f)[:, None] + rows1 * f[:, None]


def _fbm(rng: np.random.Generator, px: int, base: int = 4, octaves: int = 4) -> Array:
    """Fractal sum of periodic noise octaves, normalised to [0, 1]."""
    total = np.zeros((px, px))
    amp, norm = 1.0, 0.0
    for o in range(octaves):
        cells = min(px, base * 2**o)
        total += amp * _periodic_noise(rng, px, cells)
        norm += amp
        amp *= 0.5
    return total / norm


def _tint(rgb: tuple[float, float, float], factor: Array) -> Array:
    """An HxWx3 image: ``rgb`` scaled per pixel by ``factor``."""
    return np.asarray(rgb)[None, None, :] * factor[:, :, None]


def _paint(m: Material, rng: np.random.Generator, px: int) -> Array:
    return _tint(m.rgb, 1 + 0.06 * (_fbm(rng, px) - 0.5))


def _carpet(m: Material, rng: np.random.Generator, px: int) -> Array:
    fine = rng.random((px, px))
    return _tint(m.rgb, 1 + 0.16 * (fine - 0.5) + 0.12 * (_fbm(rng, px) - 0.5))


def _wood(m: Material, rng: np.random.Generator, px: int) -> Array:
    """Planks along x: per-plank tint, grain streaks, dark seams and staggered plank ends."""
    rows = 4
    ph = px // rows
    y = np.arange(px)
    x = np.arange(px)
    warp = _fbm(rng, px, base=2)
    grain = 0.5 + 0.5 * np.sin(2 * np.pi * (y[:, None] * rows * 5 / px + 3 * warp))
    factor = 0.88 + 0.12 * grain
    factor *= 1 + 0.1 * (_periodic_noise(rng, px, 16) - 0.5)
    row = np.minimum(y // ph, rows - 1)
    tints = rng.uniform(0.86, 1.1, size=(rows, 2))
    ends = rng.integers(0, px, size=rows)
    half = ((x[None, :] - ends[row][:, None]) % px) >= px // 2
    factor *= tints[row[:, None], half.astype(int)]
    seam = (y % ph < max(1, px // 128))[:, None] | (
        ((x[None, :] - ends[row][:, None]) % (px // 2)) < max(1, px // 128)
    )
    factor = np.where(seam, 0.55, factor)
    return _tint(m.rgb, factor)


def _tile(m: Material, rng: np.random.Generator, px: int) -> Array:
    """A 4×4 grid of slightly varied tiles with light grout lines."""
    n = 4
    t = px // n
    idx = np.minimum(np.arange(px) // t, n - 1)
    tints = rng.uniform(0.95, 1.05, size=(n, n))
    img = _tint(m.rgb, tints[idx[:, None], idx[None, :]] * (1 + 0.05 * (_fbm(rng, px) - 0.5)))
    g = max(1, px // 64)
    grout = (np.arange(px) % t) < g
    lines = grout[:, None] | grout[None, :]
    img[lines] = 0.5 * np.asarray(m.rgb) + 0.5 * 0.82
    return img


def _checker(m: Material, rng: np.random.Generator, px: int) -> Array:
    """Alternating squares of the base colour and a strongly contrasting one."""
    n = 4
    idx = np.minimum(np.arange(px) // (px // n), n - 1)
    odd = ((idx[:, None] + idx[None, :]) % 2).astype(bool)
    base = np.asarray(m.rgb)
    other = base * 0.18 if base.mean() > 0.5 else np.minimum(1.0, base + 0.6)
    img = np.where(odd[:, :, None], other[None, None, :], base[None, None, :])
    return img * (1 + 0.04 * (_fbm(rng, px) - 0.5))[:, :, None]


def _marble(m: Material, rng: np.random.Generator, px: int) -> Array:
    """Soft base with dark veins: a periodic sine field warped by fractal noise."""
    y, x = np.mgrid[0:px, 0:px] / px
    a, b = (int(v) for v in rng.integers(1, 3, size=2))
    phase = 2 * np.pi * (a * x + b * y) + 5.0 * _fbm(rng, px, base=2, octaves=5)
    vein = np.abs(np.sin(phase)) ** 0.25
    factor = (0.72 + 0.28 * vein) * (1 + 0.05 * (_fbm(rng, px) - 0.5))
    return _tint(m.rgb, factor)


def _stone(m: Material, rng: np.random.Generator, px: int) -> Array:
    """Irregular flagstones: periodic Voronoi cells with mortar joints and per-stone tints."""
    pts = rng.random((9, 2))
    y, x = np.mgrid[0:px, 0:px] / px

    def wrap(d: Array) -> Array:
        d = np.abs(d)
        return np.minimum(d, 1 - d)

    dx, dy = wrap(x[..., None] - pts[:, 0]), wrap(y[..., None] - pts[:, 1])
    dist = np.hypot(dx, dy)
    near = np.argsort(dist, axis=-1)[..., :2]
    d1 = np.take_along_axis(dist, near[..., :1], -1)[..., 0]
    d2 = np.take_along_axis(dist, near[..., 1:], -1)[..., 0]
    a, b = pts[near[..., 0]], pts[near[..., 1]]
    gap = np.hypot(wrap(a[..., 0] - b[..., 0]), wrap(a[..., 1] - b[..., 1]))
    edge = (d2**2 - d1**2) / (2 * np.maximum(gap, 1e-6))
    tints = rng.uniform(0.82, 1.12, size=len(pts))
    factor = tints[near[..., 0]] * (1 + 0.14 * (_fbm(rng, px, base=8) - 0.5))
    factor = np.where(edge < 0.012, 0.55, factor)
    return _tint(m.rgb, factor)


KINDS: dict[str, Callable[[Material, np.random.Generator, int], Array]] = {
    "paint": _paint,
    "wood": _wood,
    "tile": _tile,
    "carpet": _carpet,
    "marble": _marble,
    "stone": _stone,
    "checker": _checker,
}


def render_texture(material: Material, px: int = 128) -> Image.Image:
    """A px×px RGB image for ``material``; identical for the same name, recipe and colour."""
    if material.texture not in KINDS:
        raise ValueError(
            f"unknown texture kind {material.texture!r}; valid kinds: {', '.join(KINDS)}"
        )
    if px < 16:
        raise ValueError(f"texture size must be at least 16 px, got {px}")
    rng = np.random.default_rng(zlib.crc32(material.name.encode()))
    img = KINDS[material.texture](material, rng, px)
    return Image.fromarray(np.clip(np.round(img * 255), 0, 255).astype(np.uint8))


def _m(name: str, kind: str, rgb: tuple[float, float, float], tile: float) -> Material:
    return Material(name=name, texture=kind, rgb=rgb, tile=tile)


#: Every material a generated house may use, by name. ``tile`` is metres per texture repeat.
MATERIALS: dict[str, Material] = {
    m.name: m
    for m in (
        _m("wood_oak", "wood", (0.66, 0.48, 0.30), 2.0),
        _m("wood_walnut", "wood", (0.42, 0.28, 0.18), 2.0),
        _m("wood_ash", "wood", (0.80, 0.70, 0.54), 2.0),
        _m("wood_cherry", "wood", (0.58, 0.32, 0.22), 2.0),
        _m("carpet_beige", "carpet", (0.78, 0.72, 0.60), 1.0),
        _m("carpet_blue", "carpet", (0.36, 0.44, 0.62), 1.0),
        _m("carpet_grey", "carpet", (0.56, 0.56, 0.57), 1.0),
        _m("carpet_rose", "carpet", (0.72, 0.54, 0.54), 1.0),
        _m("carpet_green", "carpet", (0.42, 0.54, 0.40), 1.0),
        _m("tile_white", "tile", (0.90, 0.90, 0.88), 1.2),
        _m("tile_blue", "tile", (0.56, 0.68, 0.80), 1.2),
        _m("tile_grey", "tile", (0.62, 0.62, 0.63), 1.2),
        _m("tile_terracotta", "tile", (0.74, 0.44, 0.30), 1.6),
        _m("tile_white_wall", "tile", (0.93, 0.93, 0.92), 0.8),
        _m("tile_aqua_wall", "tile", (0.62, 0.82, 0.82), 0.8),
        _m("checker_bw", "checker", (0.90, 0.90, 0.88), 1.2),
        _m("marble_white", "marble", (0.92, 0.91, 0.89), 2.0),
        _m("marble_grey", "marble", (0.68, 0.68, 0.70), 2.0),
        _m("stone_slate", "stone", (0.44, 0.46, 0.48), 1.5),
        _m("stone_sand", "stone", (0.78, 0.71, 0.58), 1.5),
        _m("paint_white", "paint", (0.93, 0.92, 0.89), 2.0),
        _m("paint_cream", "paint", (0.94, 0.89, 0.76), 2.0),
        _m("paint_sage", "paint", (0.70, 0.78, 0.64), 2.0),
        _m("paint_sky", "paint", (0.66, 0.79, 0.90), 2.0),
        _m("paint_blush", "paint", (0.92, 0.74, 0.74), 2.0),
        _m("paint_lavender", "paint", (0.76, 0.71, 0.88), 2.0),
        _m("paint_butter", "paint", (0.96, 0.88, 0.58), 2.0),
        _m("paint_grey", "paint", (0.70, 0.71, 0.72), 2.0),
        _m("paint_mint", "paint", (0.70, 0.88, 0.80), 2.0),
        _m("paint_peach", "paint", (0.96, 0.76, 0.62), 2.0),
        _m("paint_taupe", "paint", (0.72, 0.64, 0.56), 2.0),
        _m("ceiling_white", "paint", (0.96, 0.96, 0.95), 2.0),
    )
}
