"""Bootstrap statistics for comparing runs, as pure functions of per-episode values.

Method (:func:`paired_bootstrap_diff`): two runs scored on the same episodes give per-episode
values ``a_i`` (reference, e.g. σ = 0) and ``b_i`` (treatment). The statistic is the difference
of means Δ = mean(b) − mean(a) = mean(d) with d_i = b_i − a_i. Each of ``n_resamples``
bootstrap replicates draws n episode indices with replacement (the same indices for both
runs: that is the pairing) and recomputes mean(d); the confidence interval is the percentile
interval of the replicates (2.5 % and 97.5 % quantiles for 95 %). Pairs with a non-finite value
on either side (NaN: metric missing; inf: NE of an unreachable episode) are dropped and
counted. The generator is ``numpy.random.default_rng(seed)``, so a table is reproducible.

Pairing matters because episodes differ far more from each other (easy vs hard) than the two
runs differ on one episode; resampling each run independently
(:func:`unpaired_bootstrap_diff`) keeps the between-episode variance in the interval and is
much wider when the runs are correlated. Identical runs give Δ = 0 with the interval [0, 0].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

DEFAULT_RESAMPLES = 10_000
DEFAULT_CONFIDENCE = 0.95
_CHUNK_ELEMENTS = 4_000_000  # index array size per chunk (32 MB of int64)


@dataclass(frozen=True)
class DiffCI:
    """Δ = mean(treatment) − mean(reference) with its bootstrap confidence interval."""

    delta: float
    lo: float
    hi: float
    n: int
    """Pairs (paired) or min(len(a), len(b)) (unpaired) actually used."""
    n_dropped: int
    """Pairs (or values) dropped because a value was NaN or infinite."""
    n_resamples: int
    confidence: float
    paired: bool
    p_value: float
    """Two-sided bootstrap p-value for Δ = 0: 2·min(P*(Δ* ≤ 0), P*(Δ* ≥ 0)), capped at 1."""

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)

    def excludes_zero(self) -> bool:
        """Whether the interval lies entirely on one side of 0."""
        return self.lo > 0 or self.hi < 0


def _check(n_resamples: int, confidence: float) -> None:
    if n_resamples < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")


def _resampled_means(x: np.ndarray, n_resamples: int, rng: np.random.Generator) -> np.ndarray:
    """Means of ``n_resamples`` bootstrap resamples of ``x`` (chunked to bound memory)."""
    n = len(x)
    out = np.empty(n_resamples)
    chunk = max(1, _CHUNK_ELEMENTS // max(n, 1))
    for s in range(0, n_resamples, chunk):
        k = min(chunk, n_resamples - s)
        idx = rng.integers(0, n, size=(k, n))
        out[s : s + k] = x[idx].mean(axis=1)
    return out


def _interval(reps: np.ndarray, confidence: float) -> tuple[float, float]:
    alpha = (1 - confidence) / 2
    lo, hi = np.quantile(reps, [alpha, 1 - alpha])
    return float(lo), float(hi)


def _p_value(reps: np.ndarray) -> float:
    return float(min(1.0, 2 * min(np.mean(reps <= 0), np.mean(reps >= 0))))


def _nan_result(n_dropped: int, n_resamples: int, confidence: float, paired: bool) -> DiffCI:
    return DiffCI(math.nan, math.nan, math.nan, 0, n_dropped, n_resamples, confidence, paired,
                  math.nan)


def paired_bootstrap_diff(reference: Sequence[float] | np.ndarray,
                          treatment: Sequence[float] | np.ndarray, *,
                          n_resamples: int = DEFAULT_RESAMPLES,
                          confidence: float = DEFAULT_CONFIDENCE, seed: int = 0) -> DiffCI:
    """Paired bootstrap CI of mean(treatment − reference); element i of both is episode i.

    Raises ValueError when the arrays differ in length. No finite pair → NaN result.
    """
    _check(n_resamples, confidence)
    a = np.asarray(reference, dtype=float).ravel()
    b = np.asarray(treatment, dtype=float).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired values need equal lengths, got {len(a)} and {len(b)}")
    keep = np.isfinite(a) & np.isfinite(b)
    d = b[keep] - a[keep]
    dropped = int((~keep).sum())
    if len(d) == 0:
        return _nan_result(dropped, n_resamples, confidence, True)
    rng = np.random.default_rng(seed)
    reps = _resampled_means(d, n_resamples, rng)
    lo, hi = _interval(reps, confidence)
    return DiffCI(float(d.mean()), lo, hi, len(d), dropped, n_resamples, confidence, True,
                  _p_value(reps))


def unpaired_bootstrap_diff(reference: Sequence[float] | np.ndarray,
                            treatment: Sequence[float] | np.ndarray, *,
                            n_resamples: int = DEFAULT_RESAMPLES,
                            confidence: float = DEFAULT_CONFIDENCE, seed: int = 0) -> DiffCI:
    """Bootstrap CI of mean(treatment) − mean(reference), resampling each run independently.

    For runs on different episodes; on the same episodes prefer :func:`paired_bootstrap_diff`.
    """
    _check(n_resamples, confidence)
    a = np.asarray(reference, dtype=float).ravel()
    b = np.asarray(treatment, dtype=float).ravel()
    ka, kb = np.isfinite(a), np.isfinite(b)
    dropped = int((~ka).sum() + (~kb).sum())
    a, b = a[ka], b[kb]
    if len(a) == 0 or len(b) == 0:
        return _nan_result(dropped, n_resamples, confidence, False)
    rng = np.random.default_rng(seed)
    reps = _resampled_means(b, n_resamples, rng) - _resampled_means(a, n_resamples, rng)
    lo, hi = _interval(reps, confidence)
    return DiffCI(float(b.mean() - a.mean()), lo, hi, min(len(a), len(b)), dropped,
                  n_resamples, confidence, False, _p_value(reps))


def bootstrap_mean_ci(values: Sequence[float] | np.ndarray, *,
                      n_resamples: int = DEFAULT_RESAMPLES,
                      confidence: float = DEFAULT_CONFIDENCE,
                      seed: int = 0) -> tuple[float, float, float]:
    """(mean, lo, hi): percentile bootstrap CI of the mean of the finite values."""
    _check(n_resamples, confidence)
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return math.nan, math.nan, math.nan
    reps = _resampled_means(x, n_resamples, np.random.default_rng(seed))
    lo, hi = _interval(reps, confidence)
    return float(x.mean()), lo, hi


def pair_values(reference: Mapping[str, float],
                treatment: Mapping[str, float]) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Align two {episode_id: value} maps on their shared ids (in the reference's order)."""
    ids = [k for k in reference if k in treatment]
    a = np.array([reference[k] for k in ids], dtype=float)
    b = np.array([treatment[k] for k in ids], dtype=float)
    return ids, a, b
