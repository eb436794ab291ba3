"""The STI token of paper §3.2 in torch: E = MLP([RoPE2D(x, y); RoPE1D(t); RoPE2D(sin ψ, cos ψ)]).

RoPE of a scalar position p rotates each 2-D pair i of a vector by the angle p·ω_i, with
geometric frequencies ω_i = 2π / λ_i, λ_i from ``max_wavelength`` down to
``min_wavelength``. Applied to the fixed unit pairs (1, 0) — the encoder has no query vector
to rotate — it yields (cos p·ω_i, sin p·ω_i); RoPE-2D gives each coordinate its own half of
the pairs. The heading enters as (sin ψ, cos ψ), so the features, and the token, are
continuous across ψ = ±π. The MLP (Linear → GELU → Linear) maps the concatenation to a
fixed ``out_dim`` (the VLM's hidden size when the token is injected into a model).

Initialisation draws from a ``torch.Generator`` seeded with ``seed``: the same config gives
the same weights and the same outputs, byte for byte. The agent's text STIs
(:mod:`tampnav_bench.agents.tampnav.sti`) remain the default for HTTP backends;
:class:`EmbeddingSTI` adapts this module to the memory's encoder protocol (one token each).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

try:
    import torch
    from torch import nn
except ModuleNotFoundError as e:  # pragma: no cover - depends on the install
    raise ModuleNotFoundError(
        "tampnav_bench.nn.sti needs torch: pip install 'tampnav-bench[align]'", name=e.name
    ) from e

STI_ENCODER_VERSION = "sti-rope-mlp-v1"


@dataclass(frozen=True)
class STIConfig:
    """Sizes and frequency ranges of the encoder (every field changes its outputs)."""

    xy_pairs: int = 16
    """Rotary pairs per planar coordinate (x and y each)."""
    t_pairs: int = 16
    yaw_pairs: int = 8
    """Rotary pairs per heading component (sin ψ and cos ψ each)."""
    xy_wavelengths: tuple[float, float] = (0.5, 200.0)
    """Shortest and longest wavelength (m) of the x/y frequencies."""
    t_wavelengths: tuple[float, float] = (2.0, 1000.0)
    """Shortest and longest wavelength (decisions) of the time frequencies."""
    yaw_wavelengths: tuple[float, float] = (0.5, 8.0)
    """Shortest and longest wavelength of the sin/cos frequencies (their range is [−1, 1])."""
    hidden: int = 256
    out_dim: int = 256
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("xy_pairs", "t_pairs", "yaw_pairs", "hidden", "out_dim"):
            if getattr(self, name) < 1:
                raise ValueError(f"STIConfig.{name} must be >= 1, got {getattr(self, name)}")
        for name in ("xy_wavelengths", "t_wavelengths", "yaw_wavelengths"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"STIConfig.{name} needs 0 < min <= max, got {(lo, hi)}")

    @property
    def feature_dim(self) -> int:
        """Width of the concatenated rotary features (the MLP's input)."""
        return 4 * self.xy_pairs + 2 * self.t_pairs + 4 * self.yaw_pairs


def frequencies(pairs: int, wavelengths: tuple[float, float]) -> torch.Tensor:
    """Angular frequencies 2π/λ, λ geometric from the longest to the shortest wavelength."""
    lo, hi = wavelengths
    if pairs == 1:
        lam = torch.tensor([hi], dtype=torch.float64)
    else:
        lam = hi * (lo / hi) ** (torch.arange(pairs, dtype=torch.float64) / (pairs - 1))
    return (2 * math.pi / lam).to(torch.float32)


def rope_1d(p: torch.Tensor, omega: torch.Tensor) -> torch.Tensor:
    """RoPE of positions ``p`` (...,) applied to unit pairs: (..., 2·len(ω)) = [cos pω, sin pω]."""
    ang = p[..., None] * omega
    return torch.stack([ang.cos(), ang.sin()], dim=-1).flatten(-2)


def rope_2d(a: torch.Tensor, b: torch.Tensor, omega: torch.Tensor) -> torch.Tensor:
    """RoPE-2D: the first half of the pairs rotated by ``a``, the second by ``b``."""
    return torch.cat([rope_1d(a, omega), rope_1d(b, omega)], dim=-1)


class STIEncoder(nn.Module):
    """(t, x, y, yaw) → one STI embedding of size ``config.out_dim`` (see the module docstring)."""

    version: ClassVar[str] = STI_ENCODER_VERSION

    def __init__(self, config: STIConfig | None = None) -> None:
        super().__init__()
        self.config = cfg = config or STIConfig()
        self.register_buffer("omega_xy", frequencies(cfg.xy_pairs, cfg.xy_wavelengths))
        self.register_buffer("omega_t", frequencies(cfg.t_pairs, cfg.t_wavelengths))
        self.register_buffer("omega_yaw", frequencies(cfg.yaw_pairs, cfg.yaw_wavelengths))
        self.mlp = nn.Sequential(nn.Linear(cfg.feature_dim, cfg.hidden), nn.GELU(),
                                 nn.Linear(cfg.hidden, cfg.out_dim))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Deterministic init from ``config.seed`` (PyTorch's default Linear scheme)."""
        gen = torch.Generator().manual_seed(self.config.seed)
        with torch.no_grad():
            for layer in self.mlp:
                if isinstance(layer, nn.Linear):
                    bound = 1.0 / math.sqrt(layer.in_features)
                    layer.weight.copy_(torch.empty_like(layer.weight).uniform_(
                        -bound, bound, generator=gen))
                    layer.bias.copy_(torch.empty_like(layer.bias).uniform_(
                        -bound, bound, generator=gen))

    @property
    def out_dim(self) -> int:
        """Size of one STI token."""
        return self.config.out_dim

    def features(self, t: torch.Tensor, x: torch.Tensor, y: torch.Tensor,
                 yaw: torch.Tensor) -> torch.Tensor:
        """The concatenated rotary features (..., ``config.feature_dim``)."""
        return torch.cat([rope_2d(x, y, self.omega_xy), rope_1d(t, self.omega_t),
                          rope_2d(torch.sin(yaw), torch.cos(yaw), self.omega_yaw)], dim=-1)

    def forward(self, t: torch.Tensor, x: torch.Tensor, y: torch.Tensor,
                yaw: torch.Tensor) -> torch.Tensor:
        """STI tokens (..., ``out_dim``) of decision indices ``t`` at poses (x, y, yaw rad)."""
        t, x, y, yaw = (torch.as_tensor(v, dtype=torch.float32, device=self.omega_t.device)
                        for v in (t, x, y, yaw))
        return self.mlp(self.features(t, x, y, yaw))

    def encode_poses(self, steps: Sequence[int], poses: Sequence[Sequence[float]]
                     ) -> torch.Tensor:
        """(N, ``out_dim``) tokens of N decisions and their (x, y, yaw) poses."""
        p = torch.as_tensor([[float(c) for c in q[:3]] for q in poses], dtype=torch.float32)
        t = torch.as_tensor([float(s) for s in steps], dtype=torch.float32)
        return self(t, p[:, 0], p[:, 1], p[:, 2])

    def describe(self) -> dict[str, Any]:
        """Version, config and parameter count (for config.json)."""
        cfg = asdict(self.config)
        return {"version": self.version, **cfg,
                "parameters": sum(p.numel() for p in self.parameters())}


@dataclass(frozen=True, eq=False)
class EmbeddingSTI:
    """The agent-memory adapter: :meth:`encode` gives a token tensor priced as 1 token."""

    encoder: STIEncoder
    version: ClassVar[str] = STI_ENCODER_VERSION

    def encode(self, step: int, pose: Sequence[float]) -> torch.Tensor:
        """(out_dim,) token of decision ``step`` at ``pose`` = (x, y, yaw radians)."""
        with torch.no_grad():
            return self.encoder.encode_poses([step], [pose])[0]

    def tokens(self, encoded: Any, costs: Any) -> int:
        """One embedded token, as in the paper."""
        return 1
