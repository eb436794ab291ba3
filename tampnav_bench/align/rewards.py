"""The Two-Level GRPO rewards (paper §3.3, appendix "Detailed Reward Formulations").

Pure functions of measured quantities, like the metrics. Local (per decision):

* ``r_app = 2 / (1 + exp(−Δd)) − 1`` with Δd = d_t − d_{t+1} (geodesic metres to the goal
  before and after the action): a signed sigmoid in (−1, 1);
* ``r_coll = max(0, min(c_t, 1))`` with c_t the distance to the nearest obstacle. Decision:
  c_t is the *minimum* navmap clearance (agent centre → obstacle, metres) over the executed
  trajectory of the action, so brushing a wall mid-way counts, not just the end pose;
* ``r_stop``: the paper's five cases, evaluated in order (first match wins):
  STOP and d_t < 1.5 → 1; STOP and d_t > 3 → −1; 1.5 ≤ d_t < 2.5 and (STOP or Δd ≥ 0) → 0.5;
  1.5 ≤ d_t < 2.5 and Δd < 0 → −0.5; otherwise 0 (d_t is the distance *at* the decision);
* ``r_rea = h_t · (r_app − mean_j r_app^(j))`` over the M candidates, h_t the CoT flag;
* ``r_fmt = I_valid · ρ_bounds``: valid JSON schema times the pixel lying in the image
  ([0, W−1] × [0, H−1]; the paper's [0, 279]² for 280-px views; STOP has no pixel: ρ = 1).

``R_local = Σ λ_i r_i`` with λ = (0.5, 0.2, 0.8, 0.5, 0.2). Global (per trajectory):
``r_suc`` 1 (success) / 0.5 (oracle success) / 0, ``r_spl`` = SPL, ``r_den`` from the share r
of reasoning steps: 1 − r up to 0.4, 0.6 − 3(r − 0.4) up to 0.6, else 0;
``R_global = 3 r_suc + r_spl + r_den``. All weights and thresholds are one versioned
:class:`RewardConfig`, written next to every rollout (:meth:`RewardConfig.write`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

#: Bump when a formula or default changes (it changes every reward).
REWARD_VERSION = "two-level-rewards-v1"
LOCAL_NAMES = ("app", "coll", "stop", "rea", "fmt")
GLOBAL_NAMES = ("suc", "spl", "den")


@dataclass(frozen=True)
class RewardConfig:
    """Weights and thresholds of the two reward levels (defaults: the paper's)."""

    version: str = REWARD_VERSION
    lambdas: tuple[float, float, float, float, float] = (0.5, 0.2, 0.8, 0.5, 0.2)
    """λ of (r_app, r_coll, r_stop, r_rea, r_fmt)."""
    omegas: tuple[float, float, float] = (3.0, 1.0, 1.0)
    """ω of (r_suc, r_spl, r_den)."""
    stop_near: float = 1.5
    stop_far: float = 3.0
    approach_band: tuple[float, float] = (1.5, 2.5)
    density_thresholds: tuple[float, float] = (0.4, 0.6)
    density_slope: float = 3.0
    """Slope of r_den between the thresholds (the paper's 3.0: continuous at both ends)."""
    clearance_cap: float = 1.0

    def __post_init__(self) -> None:
        if len(self.lambdas) != 5 or len(self.omegas) != 3:
            raise ValueError(f"RewardConfig needs 5 lambdas and 3 omegas, got "
                             f"{len(self.lambdas)} and {len(self.omegas)}")
        lo, hi = self.density_thresholds
        if not 0 <= lo < hi <= 1:
            raise ValueError(f"density_thresholds must satisfy 0 <= lo < hi <= 1, got "
                             f"{self.density_thresholds}")
        object.__setattr__(self, "lambdas", tuple(float(x) for x in self.lambdas))
        object.__setattr__(self, "omegas", tuple(float(x) for x in self.omegas))

    def to_json(self) -> dict[str, Any]:
        """JSON-ready fields."""
        d = asdict(self)
        for k in ("lambdas", "omegas", "approach_band", "density_thresholds"):
            d[k] = list(d[k])
        return d

    def write(self, folder: str | Path) -> Path:
        """Write ``reward_config.json`` into ``folder`` (next to a rollout)."""
        p = Path(folder) / "reward_config.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(self.to_json(), indent=1, sort_keys=True) + "\n")
        return p

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> RewardConfig:
        """Inverse of :meth:`to_json`."""
        d = dict(d)
        for k in ("lambdas", "omegas", "approach_band", "density_thresholds"):
            if k in d:
                d[k] = tuple(d[k])
        return cls(**d)


DEFAULT_REWARDS = RewardConfig()


# ---------------------------------------------------------------------------- local


def r_app(d_t: float, d_next: float) -> float:
    """Signed sigmoid of the geodesic reduction; 0 when either distance is not finite."""
    delta = d_t - d_next
    if not math.isfinite(delta):
        return 0.0
    return math.tanh(delta / 2.0)  # = 2 / (1 + exp(−Δd)) − 1, without overflow


def r_coll(clearance: float, cfg: RewardConfig = DEFAULT_REWARDS) -> float:
    """Clamped distance to the nearest obstacle, in [0, ``clearance_cap``]."""
    if math.isnan(clearance):
        return 0.0
    return max(0.0, min(float(clearance), cfg.clearance_cap))


def r_stop(is_stop: bool, d_t: float, delta_d: float, cfg: RewardConfig = DEFAULT_REWARDS
           ) -> float:
    """The five cases of the stop reward, in the paper's order (first match wins)."""
    lo, hi = cfg.approach_band
    if is_stop and d_t < cfg.stop_near:
        return 1.0
    if is_stop and d_t > cfg.stop_far:
        return -1.0
    if lo <= d_t < hi and (is_stop or delta_d >= 0):
        return 0.5
    if lo <= d_t < hi and delta_d < 0:
        return -0.5
    return 0.0


def r_rea(reasoned: bool, app: float, candidate_apps: Sequence[float]) -> float:
    """CoT flag × margin of this candidate's r_app over the mean of all candidates'."""
    if not reasoned or not candidate_apps:
        return 0.0
    return float(app - sum(candidate_apps) / len(candidate_apps))


def r_fmt(valid: bool, pixel: tuple[float, float] | None, width: int, height: int) -> float:
    """Valid schema × pixel inside [0, W−1] × [0, H−1] (no pixel, e.g. STOP: in range)."""
    if not valid:
        return 0.0
    if pixel is None:
        return 1.0
    u, v = pixel
    ok = (math.isfinite(u) and math.isfinite(v) and 0 <= u <= width - 1
          and 0 <= v <= height - 1)
    return 1.0 if ok else 0.0


@dataclass(frozen=True)
class LocalReward:
    """The five components of one candidate and their weighted sum."""

    app: float
    coll: float
    stop: float
    rea: float
    fmt: float
    total: float

    def to_json(self) -> dict[str, float]:
        """JSON-ready components."""
        return asdict(self)


def local_reward(app: float, coll: float, stop: float, rea: float, fmt: float,
                 cfg: RewardConfig = DEFAULT_REWARDS) -> LocalReward:
    """R_local = Σ λ_i r_i."""
    parts = (app, coll, stop, rea, fmt)
    total = sum(w * r for w, r in zip(cfg.lambdas, parts, strict=True))
    return LocalReward(*(float(x) for x in parts), total=float(total))


@dataclass(frozen=True)
class CandidateMeasure:
    """What one executed candidate measured (the inputs of its local reward)."""

    d_before: float
    d_after: float
    clearance: float
    is_stop: bool
    reasoned: bool
    format_valid: bool
    pixel: tuple[float, float] | None


def score_candidates(cands: Sequence[CandidateMeasure], width: int, height: int,
                     cfg: RewardConfig = DEFAULT_REWARDS) -> list[LocalReward]:
    """R_local of each of the M candidates of one decision (r_rea needs all of them)."""
    apps = [r_app(c.d_before, c.d_after) for c in cands]
    out = []
    for c, a in zip(cands, apps, strict=True):
        delta = c.d_before - c.d_after
        out.append(local_reward(
            a, r_coll(c.clearance, cfg),
            r_stop(c.is_stop, c.d_before, delta if math.isfinite(delta) else 0.0, cfg),
            r_rea(c.reasoned, a, apps), r_fmt(c.format_valid, c.pixel, width, height), cfg))
    return out


# ---------------------------------------------------------------------------- global


def r_suc(success: bool, oracle_success: bool) -> float:
    """1 for success, 0.5 for oracle success (passed within 3 m), else 0."""
    return 1.0 if success else 0.5 if oracle_success else 0.0


def r_spl(spl: float) -> float:
    """SPL as is (0 when not finite)."""
    return float(spl) if math.isfinite(spl) else 0.0


def r_den(ratio: float, cfg: RewardConfig = DEFAULT_REWARDS) -> float:
    """Reasoning-density bonus from the share of reasoning steps (continuous, ≥ 0)."""
    lo, hi = cfg.density_thresholds
    if not 0.0 <= ratio <= 1.0:
        raise ValueError(f"reasoning ratio must lie in [0, 1], got {ratio}")
    if ratio <= lo:
        return 1.0 - ratio
    if ratio <= hi:
        return max(0.0, (1.0 - lo) - cfg.density_slope * (ratio - lo))
    return 0.0


@dataclass(frozen=True)
class GlobalReward:
    """The three components of one trajectory and their weighted sum."""

    suc: float
    spl: float
    den: float
    total: float

    def to_json(self) -> dict[str, float]:
        """JSON-ready components."""
        return asdict(self)


def global_reward(success: bool, oracle_success: bool, spl: float, reasoning_ratio: float,
                  cfg: RewardConfig = DEFAULT_REWARDS) -> GlobalReward:
    """R_global = ω₁ r_suc + ω₂ r_spl + ω₃ r_den."""
    parts = (r_suc(success, oracle_success), r_spl(spl), r_den(reasoning_ratio, cfg))
    total = sum(w * r for w, r in zip(cfg.omegas, parts, strict=True))
    return GlobalReward(*parts, total=float(total))


def global_from_metrics(metrics: dict[str, Any], reasoned: Sequence[bool],
                        cfg: RewardConfig = DEFAULT_REWARDS) -> GlobalReward:
    """R_global from an env score's metrics and the per-decision CoT flags."""
    ratio = sum(bool(r) for r in reasoned) / len(reasoned) if reasoned else 0.0
    return global_reward(bool(metrics["success"]), bool(metrics["oracle_success"]),
                         float(metrics["spl"]), ratio, cfg)
