import time

import numpy as np
import trimesh

from tampnav_bench.scenes.collision import convex_pieces, mesh_hash


def _l_shape():
    a = trimesh.creation.box(extents=(2.0, 0.5, 0.5))
    b = trimesh.creation.box(extents=(0.5, 1.5, 0.5))
    b.apply_translation((-0.75, 0.5, 0.0))
    m = trimesh.util.concatenate([a, b])
    return np.asarray(m.vertices), np.asarray(m.faces)


def test_convex_mesh_is_its_own_piece(tmp_path):
    m = trimesh.creation.box(extents=(1, 2, 3))
    pieces = convex_pieces(m.vertices, m.faces, cache=tmp_path)
    assert len(pieces) == 1
    assert not list(tmp_path.iterdir()), "convex meshes need no decomposition cache"


def test_non_convex_mesh_is_split_and_cached(tmp_path):
    v, f = _l_shape()
    t0 = time.perf_counter()
    pieces = convex_pieces(v, f, cache=tmp_path)
    cold = time.perf_counter() - t0
    assert len(pieces) >= 2
    cached = list(tmp_path.glob("*.npz"))
    assert [p.stem for p in cached] == [mesh_hash(v, f)]
    # The caller's arrays are untouched, and the pieces cover the L (volume 0.75) far more
    # tightly than its single convex hull (1.125) would.
    v0, f0 = _l_shape()
    assert np.array_equal(v, v0) and np.array_equal(f, f0)
    vol = sum(trimesh.Trimesh(pv, pf).convex_hull.volume for pv, pf in pieces)
    assert abs(trimesh.Trimesh(v, f).convex_hull.volume - 1.125) < 1e-6
    assert 0.7 < vol < 0.95, vol
    t0 = time.perf_counter()
    again = convex_pieces(v, f, cache=tmp_path)
    assert time.perf_counter() - t0 < cold
    assert len(again) == len(pieces)
    for (a, b), (c, d) in zip(pieces, again):
        assert np.array_equal(a, c) and np.array_equal(b, d)
