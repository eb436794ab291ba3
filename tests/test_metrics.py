from __future__ import annotations

import math
import time
from collections.abc import Callable
from functools import cache

import numpy as np
import pytest

from tampnav_bench.errors import EpisodeError, RegistryError
from tampnav_bench.metrics import (
    METRICS,
    SUCCESS_DISTANCE,
    Metric,
    MetricInput,
    aggregate,
    compute_all,
    densify,
    drop_consecutive_duplicates,
    dtw,
    fastdtw_approx,
    path_length,
    subdivide,
    versions,
)


def line(x0: float, x1: float, step: float = 0.25, y: float = 0.0) -> np.ndarray:
    """Points from (x0, y, 0) to (x1, y, 0) every ``step`` metres along x."""
    n = round(abs(x1 - x0) / step) + 1
    xs = np.linspace(x0, x1, n)
    return np.stack([xs, np.full(n, y), np.zeros(n)], axis=1)


def euclid_to(goal) -> Callable[[np.ndarray], float]:
    g = np.asarray(goal, dtype=float)
    return lambda p: float(np.linalg.norm(np.asarray(p) - g))


def make(
    trajectory,
    *,
    goal=(10.0, 0.0, 0.0),
    reference=None,
    stop=True,
    d0=10.0,
    geodesic=None,
    decisions=2,
    reasoned=None,
    atomic_steps=41,
    collisions=0,
) -> MetricInput:
    goal = np.asarray(goal, dtype=float)
    return MetricInput(
        trajectory=np.asarray(trajectory, dtype=float),
        reference_path=line(0.0, 10.0) if reference is None else np.asarray(reference),
        goal=goal,
        stop_called=stop,
        decisions=decisions,
        atomic_steps=atomic_steps,
        collisions=collisions,
        reasoned=(False,) * decisions if reasoned is None else tuple(reasoned),
        geodesic=euclid_to(goal) if geodesic is None else geodesic,
        d0=d0,
    )


# --- NE / PL / SPL on straight lines -------------------------------------------------------


def test_straight_line_to_goal():
    row = compute_all(make(line(0.0, 10.0)))
    assert row["ne"] == pytest.approx(0.0)
    assert row["pl"] == pytest.approx(10.0)
    assert row["success"] == 1.0
    assert row["oracle_success"] == 1.0
    assert row["spl"] == pytest.approx(1.0)
    assert row["ndtw"] == pytest.approx(1.0)
    assert row["sdtw"] == pytest.approx(1.0)


def test_overshoot_and_back_lowers_spl():
    traj = np.vstack([line(0.0, 12.0), line(12.0, 10.0)[1:]])
    row = compute_all(make(traj), names=["ne", "pl", "spl"])
    assert row["ne"] == pytest.approx(0.0)
    assert row["pl"] == pytest.approx(14.0)
    assert row["spl"] == pytest.approx(10.0 / 14.0)


def test_stop_short_inside_radius_clamps_spl_when_pl_below_d0():
    row = compute_all(make(line(0.0, 8.0)), names=["ne", "pl", "success", "spl"])
    assert row["ne"] == pytest.approx(2.0)
    assert row["pl"] == pytest.approx(8.0)
    assert row["success"] == 1.0
    assert row["spl"] == 1.0  # d0 / max(d0, PL) = 10 / 10, never 10 / 8


def test_spl_zero_length_success_is_one():
    inp = make([[10.0, 0.0, 0.0]], d0=0.0)
    assert compute_all(inp, names=["spl", "pl"]) == {"spl": 1.0, "pl": 0.0}


def test_pl_is_3d():
    assert path_length([[0, 0, 0], [3, 4, 0], [3, 4, 12]]) == pytest.approx(17.0)


# --- success boundary -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("distance", "stop", "expected"),
    [(2.999, True, 1.0), (3.0, True, 0.0), (2.999, False, 0.0), (0.0, False, 0.0)],
)
def test_success_boundary(distance, stop, expected):
    inp = make(line(0.0, 1.0), stop=stop, geodesic=lambda p: distance)
    row = compute_all(inp, names=["ne", "success", "spl", "sdtw"])
    assert row["ne"] == distance
    assert row["success"] == expected
    if not expected:
        assert row["spl"] == 0.0 and row["sdtw"] == 0.0
    assert SUCCESS_DISTANCE == 3.0


# --- oracle success -------------------------------------------------------------------------


def test_oracle_success_passing_near_goal_then_leaving():
    goal = (10.0, 2.5, 0.0)
    traj = np.vstack([line(0.0, 10.0), line(10.0, 0.0)[1:]])
    row = compute_all(make(traj, goal=goal), names=["success", "oracle_success", "ne"])
    assert row["ne"] > SUCCESS_DISTANCE
    assert row == {"success": 0.0, "oracle_success": 1.0, "ne": pytest.approx(math.hypot(10, 2.5))}


def test_oracle_success_needs_no_stop_and_strict_radius():
    traj = line(0.0, 10.0)
    assert compute_all(make(traj, stop=False), names=["oracle_success"])["oracle_success"] == 1.0
    far = make(traj, goal=(10.0, 3.0, 0.0))  # closest approach exactly 3.0 m
    assert compute_all(far, names=["oracle_success"])["oracle_success"] == 0.0


def test_oracle_success_densifies_sparse_trajectory():
    # Both recorded points are 10 m from the goal; the midpoint of the segment is 2.9 m away.
    inp = make([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0]], goal=(10.0, 2.9, 0.0))
    assert compute_all(inp, names=["oracle_success"])["oracle_success"] == 1.0


def test_unreachable_goal_gives_inf_ne_and_failure():
    inp = make(line(0.0, 10.0), geodesic=lambda p: math.inf)
    row = compute_all(inp, names=["ne", "success", "oracle_success", "spl"])
    assert row == {"ne": math.inf, "success": 0.0, "oracle_success": 0.0, "spl": 0.0}


def test_nan_geodesic_raises():
    inp = make(line(0.0, 1.0), geodesic=lambda p: math.nan)
    with pytest.raises(EpisodeError, match="NaN"):
        compute_all(inp, names=["ne"])


# --- nDTW -----------------------------------------------------------------------------------


def test_ndtw_identical_paths_is_one():
    ref = np.array([[0, 0, 0], [4, 0, 0], [4, 3, 0.5]], dtype=float)
    traj = densify(ref)
    traj = np.repeat(traj, 2, axis=0)  # consecutive duplicates are dropped first
    inp = make(traj, reference=densify(ref), goal=ref[-1])
    row = compute_all(inp, names=["ndtw", "ndtw_fastdtw"])
    assert row == {"ndtw": 1.0, "ndtw_fastdtw": 1.0}


@pytest.mark.parametrize("offset", [0.5, 1.0, 2.0])
def test_ndtw_parallel_offset_by_hand(offset):
    # R = densify(0→10 m) has 41 points; P is the same 41 x-positions shifted sideways. Every
    # warping path has >= 41 cells, each costing >= offset, and the diagonal costs exactly
    # 41·offset, so DTW = 41·offset and nDTW = exp(-41·offset / (41 · 3)) = exp(-offset / 3).
    inp = make(line(0.0, 10.0, y=offset), goal=(10.0, 0.0, 0.0))
    assert dtw(inp.trajectory, densify(inp.reference_path)) == pytest.approx(41 * offset)
    assert compute_all(inp, names=["ndtw"])["ndtw"] == pytest.approx(math.exp(-offset / 3.0))


def test_ndtw_uses_the_reference_as_stored():
    # VLN-CE compares with the _gt locations exactly as stored: a reference that is not
    # 0.25 m-spaced (here 3 points over 10 m) must not be resampled, so |R| = 3.
    ref = np.array([[0, 0, 0], [5, 0, 0], [10, 0, 0]], dtype=float)
    traj = line(0.0, 10.0, y=0.5)
    inp = make(traj, reference=ref)
    expected = math.exp(-dtw(traj, ref) / (len(ref) * 3.0))
    assert compute_all(inp, names=["ndtw"])["ndtw"] == pytest.approx(expected, rel=1e-12)
    resampled = math.exp(-dtw(traj, densify(ref)) / (len(densify(ref)) * 3.0))
    assert abs(expected - resampled) > 1e-3  # the pin would catch a second densification


def test_ndtw_decreases_with_offset():
    values = [
        compute_all(make(line(0.0, 10.0, y=off)), names=["ndtw"])["ndtw"]
        for off in (0.0, 0.3, 1.0, 2.5, 6.0)
    ]
    assert values[0] == pytest.approx(1.0)
    assert all(a > b for a, b in zip(values, values[1:]))


def test_sdtw_is_success_times_ndtw():
    inp = make(line(0.0, 9.0, y=1.0))
    row = compute_all(inp, names=["success", "ndtw", "sdtw"])
    assert row["success"] == 1.0
    assert row["sdtw"] == row["ndtw"] < 1.0


# --- DTW ------------------------------------------------------------------------------------


def brute_force_dtw(p: np.ndarray, r: np.ndarray) -> float:
    @cache
    def d(i: int, j: int) -> float:
        c = math.dist(p[i], r[j])
        if i == 0 and j == 0:
            return c
        options = []
        if i > 0:
            options.append(d(i - 1, j))
        if j > 0:
            options.append(d(i, j - 1))
        if i > 0 and j > 0:
            options.append(d(i - 1, j - 1))
        return c + min(options)

    return d(len(p) - 1, len(r) - 1)


def random_paths(seed: int, count: int, max_len: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n, m = rng.integers(1, max_len + 1, size=2)
        yield rng.normal(size=(n, 3)), rng.normal(size=(m, 3))


def test_exact_dtw_matches_brute_force():
    for p, r in random_paths(seed=0, count=60, max_len=12):
        expected = brute_force_dtw(p, r)
        assert dtw(p, r) == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert dtw(r, p) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_dtw_single_points():
    assert dtw([[0, 0, 0]], [[3, 4, 0]]) == pytest.approx(5.0)
    assert dtw([[0, 0, 0]], [[1, 0, 0], [2, 0, 0]]) == pytest.approx(3.0)


def test_dtw_is_fast_enough_for_long_episodes():
    rng = np.random.default_rng(1)
    p = np.cumsum(rng.normal(scale=0.1, size=(2000, 3)), axis=0)
    r = np.cumsum(rng.normal(scale=0.25, size=(200, 3)), axis=0)
    start = time.perf_counter()
    dtw(p, r)
    assert time.perf_counter() - start < 2.0


@pytest.mark.parametrize("variant", ["compiled", "python"])
def test_fastdtw_never_below_exact(variant):
    for p, r in random_paths(seed=1, count=80, max_len=40):
        for radius in (1, 2):
            assert fastdtw_approx(p, r, radius, variant) >= dtw(p, r)


@pytest.mark.parametrize("variant", ["compiled", "python"])
def test_fastdtw_with_full_radius_is_exact(variant):
    for p, r in random_paths(seed=2, count=20, max_len=20):
        assert fastdtw_approx(p, r, radius=20, variant=variant) == pytest.approx(dtw(p, r))


def on_x_axis(xs):
    return [[x, 0.0, 0.0] for x in xs]


@pytest.mark.parametrize(
    ("xs", "ys", "exact", "compiled", "python"),
    [
        # Values cross-checked against the fastdtw 0.3.4 package, both builds (radius 1).
        ([2, 3, 3, 3, 3, 0], [1, 0, 0, 0, 3], 10.0, 12.0, 11.0),
        ([2, 1, 0, 0, 0, 1], [2, 3, 3, 2, 0], 4.0, 6.0, 4.0),  # compiled: no late diagonal
        ([1, 3, 0, 0, 2], [0, 2, 2, 2, 2, 3], 5.0, 5.0, 7.0),  # python: narrower last rows
    ],
)
def test_fastdtw_pinned_values(xs, ys, exact, compiled, python):
    p, r = on_x_axis(xs), on_x_axis(ys)
    assert dtw(p, r) == exact
    assert fastdtw_approx(p, r) == compiled
    assert fastdtw_approx(p, r, variant="python") == python
    assert max(compiled, python) > exact


def test_fastdtw_rejects_bad_arguments():
    with pytest.raises(ValueError, match="radius"):
        fastdtw_approx([[0, 0, 0]], [[0, 0, 0]], radius=0)
    with pytest.raises(ValueError, match="variant"):
        fastdtw_approx([[0, 0, 0]], [[0, 0, 0]], variant="cython")  # type: ignore[arg-type]


# --- densify / subdivide --------------------------------------------------------------------


def test_densify_straight_line():
    out = densify([[0, 0, 0], [1, 0, 0]])
    np.testing.assert_allclose(out[:, 0], [0.0, 0.25, 0.5, 0.75, 1.0])
    out = densify([[0, 0, 0], [1.1, 0, 0]])
    np.testing.assert_allclose(out[:, 0], [0.0, 0.25, 0.5, 0.75, 1.0, 1.1])


def test_densify_spacing_and_endpoints_on_a_corner_path():
    path = np.array([[0, 0, 0], [1.1, 0, 0], [1.1, 0, 0], [1.1, 2.05, 0], [0, 2.05, 1.0]])
    out = densify(path)
    np.testing.assert_array_equal(out[0], path[0])
    np.testing.assert_array_equal(out[-1], path[-1])
    gaps = np.linalg.norm(np.diff(out, axis=0), axis=1)
    assert np.all(gaps <= 0.25 + 1e-12) and np.all(gaps > 0)
    total = path_length(path)
    assert len(out) == math.ceil(total / 0.25) + 1
    # Every point but the last is a multiple of 0.25 m along the polyline: the first leg's
    # points lie on y = 0 at x = 0, 0.25, ..., 1.0, then the next is 0.15 m up the second leg.
    np.testing.assert_allclose(out[:6], [[0.25 * k, 0, 0] for k in range(5)] + [[1.1, 0.15, 0]])


def test_densify_degenerate_and_invalid():
    np.testing.assert_array_equal(densify([[1, 2, 3]]), [[1, 2, 3]])
    np.testing.assert_array_equal(densify([[1, 2, 3], [1, 2, 3]]), [[1, 2, 3]])
    with pytest.raises(ValueError):
        densify([[0, 0, 0], [1, 0, 0]], step=0.0)
    with pytest.raises(ValueError):
        densify([[0, 0], [1, 0]])


def test_subdivide_keeps_recorded_points():
    path = np.array([[0, 0, 0], [0.1, 0, 0], [1.1, 0, 0], [1.1, 0.5, 0]])
    out = subdivide(path)
    for p in path:
        assert np.any(np.all(out == p, axis=1))
    assert np.max(np.linalg.norm(np.diff(out, axis=0), axis=1)) <= 0.25 + 1e-12
    assert len(out) == 1 + 4 + 2 + 1  # segment parts, plus the end point


def test_drop_consecutive_duplicates():
    path = [[0, 0, 0], [0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 0, 0]]
    np.testing.assert_array_equal(
        drop_consecutive_duplicates(path), [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
    )


# --- counts and CoT -------------------------------------------------------------------------


def test_counts_and_cot_ratio():
    inp = make(line(0, 1), decisions=4, reasoned=[True, False, True, True], collisions=2)
    row = compute_all(inp, names=["steps", "atomic_steps", "collisions", "cot_ratio"])
    assert row == {"steps": 4.0, "atomic_steps": 41.0, "collisions": 2.0, "cot_ratio": 0.75}


def test_cot_ratio_nan_without_decisions():
    inp = make(line(0, 1), decisions=0, reasoned=[])
    assert math.isnan(compute_all(inp, names=["cot_ratio"])["cot_ratio"])


def test_aggregate_cot_pooled_and_episode_mean():
    rows = [
        compute_all(make(line(0, 1), decisions=1, reasoned=[True])),
        compute_all(make(line(0, 1), decisions=3, reasoned=[True, False, False])),
        compute_all(make(line(0, 1), decisions=0, reasoned=[])),
    ]
    agg = aggregate(rows)
    assert agg["cot_ratio_mean"] == pytest.approx((1.0 + 1.0 / 3.0) / 2)
    assert agg["cot_ratio_n"] == 2
    assert agg["cot_ratio_pooled"] == pytest.approx(2.0 / 4.0)
    assert agg["cot_ratio_pooled_n"] == 3


# --- aggregate ------------------------------------------------------------------------------


def test_aggregate_counts_unreachable_and_failed_episodes():
    ok = {"episode_id": "a", **compute_all(make(line(0.0, 10.0)))}
    unreachable = {
        "episode_id": "b",
        **compute_all(make(line(0.0, 10.0), geodesic=lambda p: math.inf)),
    }
    partial = compute_all(make(line(0.0, 4.0), stop=False), names=["ne", "oracle_success", "pl"])
    failed_partial = {"episode_id": "c", "error": "policy crashed", **partial}
    failed_empty = {"episode_id": "d", "error": "scene failed to load"}
    agg = aggregate([ok, unreachable, failed_partial, failed_empty])

    assert agg["n_episodes"] == 4
    assert agg["n_failed"] == 2
    assert agg["n_unreachable"] == 1
    assert agg["ne_n"] == 2 and agg["ne_n_all"] == 3
    assert agg["ne_mean"] == pytest.approx((0.0 + 6.0) / 2)
    assert agg["ne_mean_all"] == math.inf
    # Failed episodes are failures in SR / OS / SPL, never dropped from the denominator.
    assert agg["success_n"] == 4 and agg["success_mean"] == pytest.approx(0.25)
    assert agg["spl_n"] == 4 and agg["spl_mean"] == pytest.approx(0.25)
    assert agg["oracle_success_n"] == 4 and agg["oracle_success_mean"] == pytest.approx(0.25)
    # Other means use the rows that recorded the metric, and say how many.
    assert agg["pl_n"] == 3 and agg["pl_mean"] == pytest.approx(24.0 / 3)
    assert agg["ndtw_n"] == 2


def test_aggregate_empty_and_bad_values():
    assert aggregate([]) == {"n_episodes": 0, "n_failed": 0}
    with pytest.raises(ValueError, match="row 0"):
        aggregate([{"ne": "far"}])


# --- registry and input validation ----------------------------------------------------------


def test_unknown_metric_suggests_close_name():
    with pytest.raises(RegistryError, match="did you mean 'ndtw'"):
        compute_all(make(line(0, 1)), names=["ndwt"])


def test_every_registered_metric_returns_a_float_and_has_a_version():
    inp = make(line(0.0, 10.0), decisions=3, reasoned=[True, False, True])
    row = compute_all(inp)
    assert list(row) == METRICS.names()
    assert all(isinstance(v, float) for v in row.values())
    assert set(versions()) == set(METRICS.names())
    for name in METRICS:
        metric = METRICS.get(name)
        assert isinstance(metric, Metric) and metric.name == name and metric.version


def test_duplicate_registration_fails():
    with pytest.raises(RegistryError, match="already registered"):
        METRICS.register("ne", METRICS.get("ne"))


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"trajectory": np.zeros((3, 2))}, "trajectory"),
        ({"trajectory": np.zeros((0, 3))}, "trajectory"),
        ({"trajectory": [[0, 0, math.nan]]}, "NaN"),
        ({"goal": (1.0, 2.0)}, "goal"),
        ({"decisions": 2, "reasoned": (True,)}, "reasoned"),
        ({"decisions": -1, "reasoned": ()}, "decisions"),
        ({"d0": math.inf}, "d0"),
    ],
)
def test_metric_input_validation(overrides, match):
    kwargs = dict(
        trajectory=line(0, 1),
        reference_path=line(0, 1),
        goal=(1.0, 0.0, 0.0),
        stop_called=True,
        decisions=1,
        atomic_steps=4,
        collisions=0,
        reasoned=(False,),
        geodesic=lambda p: 0.0,
        d0=1.0,
    )
    kwargs.update(overrides)
    with pytest.raises(EpisodeError, match=match):
        MetricInput(**kwargs)


def test_metric_input_arrays_are_read_only_copies():
    traj = line(0, 1)
    inp = make(traj)
    traj[0, 0] = 99.0
    assert inp.trajectory[0, 0] == 0.0
    with pytest.raises(ValueError):
        inp.trajectory[0, 0] = 1.0
