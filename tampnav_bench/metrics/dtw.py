"""Dynamic time warping between 3-D point sequences: exact, and VLN-CE's fastdtw approximation.

Both use the Euclidean point cost and the classic step pattern ``D[i, j] = c(i, j) +
min(D[i-1, j], D[i, j-1], D[i-1, j-1])`` with ``D[0, 0] = c(0, 0)``; the returned distance is
``D[N-1, M-1]``, the sum of point costs along the cheapest monotone warping path.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from tampnav_bench.metrics.geometry import FloatArray, as_points

_CORNER, _LEFT, _UP = 0, 1, 2

#: Which build of the ``fastdtw`` package to mimic (see :func:`fastdtw_approx`).
FastDTWVariant = Literal["compiled", "python"]


def _euclid(a: FloatArray, b: FloatArray) -> FloatArray:
    """Euclidean distance along the last axis, written elementwise so every caller rounds alike."""
    d = a - b
    return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])


def dtw(p: ArrayLike, r: ArrayLike) -> float:
    """Exact DTW distance between ``p`` (N×3) and ``r`` (M×3), in O(N·M) time.

    The recursion runs over anti-diagonals ``i + j = k``, each computed as one numpy vector
    operation (every cell of a diagonal depends only on the two previous diagonals), so the
    result is bit-identical to the scalar recursion. The shorter sequence indexes the vector
    axis (DTW is symmetric), keeping memory at O((N + M) · min(N, M)).
    """
    a, b = as_points(p, "p"), as_points(r, "r")
    if len(a) > len(b):
        a, b = b, a
    n, m = len(a), len(b)
    cost = np.empty((n, m))
    for i in range(n):
        cost[i] = _euclid(b, a[i])
    # skew[k, i] = cost[i, k - i], inf where k - i is outside [0, m).
    k = np.arange(n + m - 1)[:, None]
    i = np.arange(n)[None, :]
    j = k - i
    valid = (j >= 0) & (j < m)
    skew = np.where(valid, cost[i, np.clip(j, 0, m - 1)], np.inf)
    # prev1/prev2 hold diagonals k-1 and k-2, indexed by row + 1; index 0 is row -1.
    prev2, prev1, cur = (np.full(n + 1, np.inf) for _ in range(3))
    prev2[0] = 0.0  # virtual D[-1, -1] = 0 feeds D[0, 0] = c(0, 0)
    best = np.empty(n)
    for diagonal in skew:
        np.minimum(prev1[:-1], prev1[1:], out=best)  # up (i-1, j) and left (i, j-1)
        np.minimum(best, prev2[:-1], out=best)  # corner (i-1, j-1)
        cur[0] = np.inf
        np.add(diagonal, best, out=cur[1:])
        prev2, prev1, cur = prev1, cur, prev2
    return float(prev1[n])


def fastdtw_approx(
    p: ArrayLike, r: ArrayLike, radius: int = 1, variant: FastDTWVariant = "compiled"
) -> float:
    """VLN-CE-compatible fastdtw mode: Salvador & Chan's FastDTW, as VLN-CE runs it.

    VLN-CE computes nDTW with ``fastdtw(agent_locations, gt_locations, radius=1)`` from the
    ``fastdtw`` package (``NDTW.FDTW = True``). FastDTW halves both sequences (averaging
    neighbouring pairs; an odd last point is dropped) until one is shorter than
    ``radius + 2``, solves that level exactly, then at each finer level projects the path,
    widens it by ``radius`` cells in every direction and solves DTW only inside that window.
    The result is the cost of a valid warping path, so it is never below :func:`dtw`.

    The package ships two implementations that can disagree slightly, so both are mimicked:

    - ``"compiled"`` (default): its Cython extension, which pip builds when numpy is already
      installed and the build is not isolated (older pip's behaviour for this sdist, hence
      VLN-CE-era setups). Ties between predecessors go to ``(i-1, j-1)``, then ``(i, j-1)``,
      then ``(i-1, j)``; a diagonal step into the column just right of the row above's window
      is not allowed; rows past the coarse path's end reuse its last row's bounds.
    - ``"python"``: its pure-Python fallback, which an isolated build (e.g. pip 23.2) installs
      silently. Ties go to ``(i-1, j)``, then ``(i, j-1)``, then the diagonal, and the window
      is exactly the union of the widened path cells.

    Both were checked against fastdtw 0.3.4 on random paths (equal to 1e-12).
    ``p`` plays the agent path (rows), ``r`` the reference (columns), as in VLN-CE. ``radius``
    must be >= 1: at 0 the package leaves the last row of an odd-length level unsolved.
    """
    if isinstance(radius, bool) or not isinstance(radius, int) or radius < 1:
        raise ValueError(f"radius must be an int >= 1, got {radius!r}")
    if variant not in ("compiled", "python"):
        raise ValueError(f"variant must be 'compiled' or 'python', got {variant!r}")
    a, b = as_points(p, "p"), as_points(r, "r")
    return _fastdtw(a, b, radius, variant == "compiled")[0]


def _fastdtw(
    a: FloatArray, b: FloatArray, radius: int, compiled: bool
) -> tuple[float, list[tuple[int, int]]]:
    """Recursive FastDTW: (cost, warping path) of ``a`` against ``b``."""
    n, m = len(a), len(b)
    if n < radius + 2 or m < radius + 2:
        lo, hi = np.zeros(n, dtype=np.int64), np.full(n, m - 1, dtype=np.int64)
        return _windowed_dtw(a, b, lo, hi, compiled)
    _, coarse_path = _fastdtw(_halve(a), _halve(b), radius, compiled)
    lo, hi = _expand_window(coarse_path, n, m, radius, compiled)
    return _windowed_dtw(a, b, lo, hi, compiled)


def _halve(x: FloatArray) -> FloatArray:
    """Average consecutive pairs; an odd trailing point is dropped (FastDTW's coarsening)."""
    end = len(x) - len(x) % 2
    return (x[0:end:2] + x[1:end:2]) / 2


def _expand_window(
    path: list[tuple[int, int]], n: int, m: int, radius: int, compiled: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Per-row column bounds ``[lo, hi]`` at the fine level around a coarse warping path.

    Coarse row ``x`` spans every column within ``radius`` of a path cell in rows
    ``x ± radius``; rows up to ``radius`` past the path's last row are covered too. Each coarse
    row then covers fine rows ``2x`` and ``2x + 1`` and fine columns ``2·lo`` to ``2·hi + 1``.
    """
    rows = np.array([i for i, _ in path])
    cols = np.array([j for _, j in path])
    nc = int(rows[-1]) + 1
    first = np.full(nc, np.iinfo(np.int64).max)
    last = np.full(nc, -1)
    np.minimum.at(first, rows, cols)
    np.maximum.at(last, rows, cols)
    x = np.arange(nc + radius)
    lo2 = np.maximum(0, first[np.clip(x - radius, 0, nc - 1)] - radius)
    hi2 = last[np.minimum(nc - 1, x + radius)] + radius
    if compiled:
        lo2[nc:] = lo2[nc - 1]
    lo = np.repeat(2 * lo2, 2)[:n]
    hi = np.minimum(m - 1, np.repeat(2 * hi2 + 1, 2))[:n]
    return lo, hi


def _windowed_dtw(
    a: FloatArray, b: FloatArray, lo: np.ndarray, hi: np.ndarray, compiled: bool
) -> tuple[float, list[tuple[int, int]]]:
    """DTW restricted to columns ``lo[i]..hi[i]`` of each row, with the chosen step rules."""
    n = len(a)
    inf = math.inf
    values: list[list[float]] = []
    moves: list[list[int]] = []
    prev: list[float] = []
    p_lo = p_hi = -1
    for i in range(n):
        r_lo, r_hi = int(lo[i]), int(hi[i])
        cost = _euclid(b[r_lo : r_hi + 1], a[i]).tolist()
        row: list[float] = []
        move: list[int] = []
        left = inf
        for t, c in enumerate(cost):
            j = r_lo + t
            if i == 0:
                up, corner = inf, (0.0 if j == 0 else inf)
            else:
                up = prev[j - p_lo] if p_lo <= j <= p_hi else inf
                corner_ok = p_lo <= j - 1 and (j <= p_hi if compiled else j - 1 <= p_hi)
                corner = prev[j - 1 - p_lo] if corner_ok else inf
            if compiled:
                if up < left and up < corner:
                    best, how = up, _UP
                elif left < corner:
                    best, how = left, _LEFT
                else:
                    best, how = corner, _CORNER
            elif up <= left and up <= corner:
                best, how = up, _UP
            elif left <= corner:
                best, how = left, _LEFT
            else:
                best, how = corner, _CORNER
            left = best + c
            row.append(left)
            move.append(how)
        values.append(row)
        moves.append(move)
        prev, p_lo, p_hi = row, r_lo, r_hi
    path = []
    i, j = n - 1, int(hi[-1])
    while i >= 0:
        path.append((i, j))
        how = moves[i][j - int(lo[i])]
        if how == _CORNER:
            i, j = i - 1, j - 1
        elif how == _LEFT:
            j -= 1
        else:
            i -= 1
    path.reverse()
    return values[-1][-1], path
