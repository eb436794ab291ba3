"""Polyline helpers shared by the metrics: validation, resampling and length."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Spacing of one atomic forward step in VLN-CE (metres).
STEP_LENGTH = 0.25

#: Arc-length slack under which a resampled point counts as the polyline's end.
_END_TOLERANCE = 1e-9

FloatArray = NDArray[np.float64]


def as_points(path: ArrayLike, name: str = "path") -> FloatArray:
    """Return ``path`` as a finite float64 ``(K >= 1, 3)`` array, or raise ``ValueError``."""
    arr = np.asarray(path, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise ValueError(f"{name} must have shape (K>=1, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def segment_lengths(path: ArrayLike) -> FloatArray:
    """3-D Euclidean length of each segment of ``path`` (``K - 1`` values)."""
    pts = as_points(path)
    return np.linalg.norm(np.diff(pts, axis=0), axis=1)


def path_length(path: ArrayLike) -> float:
    """Sum of 3-D Euclidean segment lengths (VLN-CE's PL / TL)."""
    return float(segment_lengths(path).sum())


def densify(path: ArrayLike, step: float = STEP_LENGTH) -> FloatArray:
    """Resample a polyline by arc length, VLN-CE style: start, one point every ``step``, end.

    Returns the points at arc lengths ``0, step, 2·step, …`` that are strictly shorter than the
    total length ``L`` (by more than 1e-9 m), followed by the end point at ``L``. Consecutive
    points are therefore exactly ``step`` apart along the polyline (so at most ``step`` apart in
    space), the last gap is in ``(0, step]``, and corner vertices are not kept unless they fall on
    a multiple of ``step``. This mirrors the ground-truth ``locations`` of VLN-CE's
    ``*_gt.json.gz`` (the start plus one point per 0.25 m expert forward step). A path of zero
    length yields its start point alone.
    """
    if not (step > 0 and math.isfinite(step)):
        raise ValueError(f"step must be a positive finite number, got {step!r}")
    pts = as_points(path)
    seg = segment_lengths(pts)
    total = float(seg.sum())
    if total <= _END_TOLERANCE:
        return pts[:1].copy()
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(math.ceil(total / step) + 1, dtype=np.float64) * step
    s = s[s < total - _END_TOLERANCE]
    # Index of the segment holding each arc length; "right" skips zero-length segments.
    idx = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(seg[idx] > 0, (s - cum[idx]) / seg[idx], 0.0)
    inner = pts[idx] + t[:, None] * (pts[idx + 1] - pts[idx])
    return np.vstack([inner, pts[-1:]])


def subdivide(path: ArrayLike, max_step: float = STEP_LENGTH) -> FloatArray:
    """Keep every vertex and split each segment longer than ``max_step`` into equal parts.

    A segment of length ``d > max_step`` gets ``ceil(d / max_step) - 1`` evenly spaced interior
    points, so no gap exceeds ``max_step``. Unlike :func:`densify`, the recorded positions are
    all kept, which is what a check "at every position visited" needs.
    """
    if not (max_step > 0 and math.isfinite(max_step)):
        raise ValueError(f"max_step must be a positive finite number, got {max_step!r}")
    pts = as_points(path)
    if len(pts) == 1:
        return pts.copy()
    seg = segment_lengths(pts)
    parts = np.maximum(1, np.ceil(seg / max_step - 1e-12)).astype(np.int64)
    seg_idx = np.repeat(np.arange(len(seg)), parts)
    offsets = np.arange(len(seg_idx)) - np.repeat(np.cumsum(parts) - parts, parts)
    t = offsets / np.repeat(parts, parts)
    inner = pts[seg_idx] + t[:, None] * (pts[seg_idx + 1] - pts[seg_idx])
    return np.vstack([inner, pts[-1:]])


def drop_consecutive_duplicates(path: ArrayLike) -> FloatArray:
    """Remove points exactly equal to their predecessor (VLN-CE's nDTW ``locations`` rule)."""
    pts = as_points(path)
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    return pts[keep]
