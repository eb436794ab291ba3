"""The token-level clipped GRPO objective with its KL term (paper appendix, "Loss Formulas").

    L(θ) = 1/G Σ_g Σ_t 1/K_{g,t} Σ_k [ min(ρ A_S, clip(ρ, 1−ε, 1+ε) A_S) − β D_KL ]

with ρ = π_θ(y_k | ·) / π_θold(y_k | ·) per token and the step advantage A_S broadcast to
the K tokens of its step. The loss returned is −L (minimise it). D_KL(π_θ ‖ π_ref) per token
is the unbiased, non-negative estimator of DeepSeekMath's GRPO,
``π_ref/π_θ − log(π_ref/π_θ) − 1``, on the sampled token. The paper trains with β = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class GRPOStats:
    """Diagnostics of one loss evaluation."""

    loss: float
    clip_fraction: float
    kl: float
    ratio_mean: float


def grpo_loss(logp: torch.Tensor, logp_old: torch.Tensor, advantages: torch.Tensor,
              mask: torch.Tensor | None = None, *, n_trajectories: int | None = None,
              epsilon: float = 0.2, beta: float = 0.0,
              logp_ref: torch.Tensor | None = None) -> tuple[torch.Tensor, GRPOStats]:
    """−L(θ) over S steps of K (padded) tokens.

    ``logp``, ``logp_old``, ``logp_ref``, ``mask``: (S, K) log-probs of the sampled tokens
    (``mask`` 1 for real tokens); ``advantages``: (S,) A_S; ``n_trajectories``: G, the
    steps being those of G trajectories (default S: the loss is the mean over steps).
    """
    if logp.shape != logp_old.shape or logp.dim() != 2:
        raise ValueError(f"logp {tuple(logp.shape)} and logp_old {tuple(logp_old.shape)} "
                         f"must both be (S, K)")
    s = logp.shape[0]
    if advantages.shape != (s,):
        raise ValueError(f"advantages must be ({s},), got {tuple(advantages.shape)}")
    mask = torch.ones_like(logp) if mask is None else mask.to(logp.dtype)
    k = mask.sum(dim=1).clamp_min(1.0)
    ratio = torch.exp(logp - logp_old.detach())
    adv = advantages.detach().to(logp.dtype)[:, None]
    surr = torch.minimum(ratio * adv, torch.clamp(ratio, 1 - epsilon, 1 + epsilon) * adv)
    kl = torch.zeros_like(logp)
    if beta != 0.0:
        if logp_ref is None:
            raise ValueError("beta != 0 needs logp_ref")
        d = logp_ref.detach() - logp
        kl = torch.exp(d) - d - 1.0
    per_token = surr - beta * kl
    per_step = (per_token * mask).sum(dim=1) / k
    g = s if n_trajectories is None else int(n_trajectories)
    objective = per_step.sum() / g
    loss = -objective
    with torch.no_grad():
        real = mask > 0
        clipped = ((ratio - 1).abs() > epsilon) & real
        stats = GRPOStats(loss=float(loss), clip_fraction=float(clipped.sum() / real.sum()),
                          kl=float((kl * mask).sum() / mask.sum()),
                          ratio_mean=float((ratio * mask).sum() / mask.sum()))
    return loss, stats
