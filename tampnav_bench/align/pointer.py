"""A small torch pointer policy for the CPU demonstration of Two-Level GRPO.

Input: the four RGB-D views at 64 × 64 (:data:`.spec.ALIGN_RIG`; depth / 5 m as a fourth
channel), the instruction as a hashed bag of words (``VOCAB`` buckets, crc32 of each
lower-cased word: deterministic, no tokenizer download) and the step's odometry and index.
A shared CNN maps each view to an 8 × 8 feature grid (FiLM-conditioned on the instruction);
heads give four *tokens* per decision, sampled in order: ``think`` (2), ``stop`` (2), then —
unless stop — ``view`` (V) and ``cell`` (64 cells of the 8 × 8 grid of that view). Decision:
the stop head starts biased to P(stop) ≈ 0.12 (a stand-in for the paper's SFT cold start; at
0.5 half the untrained trajectories end at their first decision). The
chosen cell's centre pixel becomes a :class:`PointAction`. The token log-probs are the
π_θold of the token-level GRPO loss.

Sampling is reproducible: the tokens of decision t on sample stream j come from a generator
seeded by (episode seed, t, j), so a snapshot (seed, stream) replays a candidate exactly.
"""

from __future__ import annotations

import hashlib
import re
import zlib
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from tampnav_bench.align.spec import GRID, cell_to_pixel
from tampnav_bench.envs.actions import PointAction, StopAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation, PolicyOutput

POINTER_VERSION = "pointer-v1"
VOCAB = 512
MAX_WORDS = 64
TOKENS = ("think", "stop", "view", "cell")
_WORD = re.compile(r"[a-z]+")


def hash_words(text: str) -> list[int]:
    """Bucket ids (1..VOCAB−1; 0 pads) of the instruction's words."""
    words = _WORD.findall(text.lower())[:MAX_WORDS] or ["<empty>"]
    return [1 + zlib.crc32(w.encode()) % (VOCAB - 1) for w in words]


@dataclass(frozen=True)
class PointerInput:
    """One decision's tensors (batch of one)."""

    images: torch.Tensor
    """(1, V, 4, H, W) float: RGB / 255 and depth / 5 m."""
    words: torch.Tensor
    """(1, MAX_WORDS) long, 0-padded."""
    state: torch.Tensor
    """(1, 5): step / 24, x / 10, y / 10, sin yaw, cos yaw (odometry frame)."""


def make_input(obs: PolicyObservation, words: list[int]) -> PointerInput:
    """Tensors of one observation."""
    # torch.tensor copies: in-place ops must never touch the observation's arrays.
    rgb = torch.tensor(obs.rgb, dtype=torch.float32) / 255.0
    depth = (torch.tensor(obs.depth, dtype=torch.float32) / 5.0).clamp(0, 2)
    img = torch.cat([rgb.permute(0, 3, 1, 2), depth[:, None]], dim=1)[None]
    w = torch.zeros(1, MAX_WORDS, dtype=torch.long)
    w[0, : len(words)] = torch.tensor(words)
    x, y, yaw = (float(c) for c in obs.odometry)
    st = torch.tensor([[obs.step / 24.0, x / 10.0, y / 10.0, np.sin(yaw), np.cos(yaw)]],
                      dtype=torch.float32)
    return PointerInput(img, w, st)


def collate(inputs: list[PointerInput]) -> PointerInput:
    """Stack single-decision inputs into a batch."""
    return PointerInput(torch.cat([i.images for i in inputs]),
                        torch.cat([i.words for i in inputs]),
                        torch.cat([i.state for i in inputs]))


class PointerNet(nn.Module):
    """CNN over the views + instruction encoder → logits of the four tokens."""

    def __init__(self, n_views: int = 4, emb: int = 32, ch: int = 32) -> None:
        super().__init__()
        self.n_views = n_views
        self.conv = nn.Sequential(
            nn.Conv2d(4, 16, 5, 2, 2), nn.ReLU(),
            nn.Conv2d(16, ch, 3, 2, 1), nn.ReLU(),
            nn.Conv2d(ch, ch, 3, 2, 1), nn.ReLU(),
            nn.AdaptiveAvgPool2d(GRID),
        )
        self.words = nn.EmbeddingBag(VOCAB, emb, mode="mean", padding_idx=0)
        self.state = nn.Linear(5, emb)
        self.film = nn.Linear(2 * emb, 2 * ch)
        self.cell = nn.Conv2d(ch, 1, 1)
        self.view = nn.Linear(ch, 1)
        self.ctrl = nn.Sequential(nn.Linear(2 * emb + ch, 64), nn.ReLU(), nn.Linear(64, 4))
        with torch.no_grad():  # cold-start prior: P(stop) ≈ 0.12 per decision, not 0.5
            self.ctrl[-1].bias[2:] = torch.tensor([1.0, -1.0])

    def forward(self, x: PointerInput) -> dict[str, torch.Tensor]:
        """Logits: think (B, 2), stop (B, 2), view (B, V), cell (B, V, GRID²)."""
        b, v = x.images.shape[:2]
        f = self.conv(x.images.flatten(0, 1))                      # (B·V, C, 8, 8)
        ctx = torch.cat([self.words(x.words), torch.relu(self.state(x.state))], dim=1)
        gamma, beta = self.film(ctx).repeat_interleave(v, dim=0).chunk(2, dim=1)
        f = torch.relu(f * (1 + gamma[..., None, None]) + beta[..., None, None])
        cell = self.cell(f).reshape(b, v, -1)
        pooled = f.mean(dim=(2, 3)).reshape(b, v, -1)
        view = self.view(pooled).squeeze(-1)
        ctrl = self.ctrl(torch.cat([ctx, pooled.mean(dim=1)], dim=1))
        return {"think": ctrl[:, :2], "stop": ctrl[:, 2:], "view": view, "cell": cell}


def token_logps(logits: dict[str, torch.Tensor], tokens: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, 4) log-probs of sampled tokens (think, stop, view, cell) and their (B, 4) mask.

    ``tokens`` (B, 4) long; view and cell are masked (and may hold anything) after a stop.
    """
    lp_t = torch.log_softmax(logits["think"], -1).gather(1, tokens[:, :1])
    lp_s = torch.log_softmax(logits["stop"], -1).gather(1, tokens[:, 1:2])
    view = tokens[:, 2].clamp(0, logits["view"].shape[1] - 1)
    lp_v = torch.log_softmax(logits["view"], -1).gather(1, view[:, None])
    cells = logits["cell"][torch.arange(len(view)), view]
    lp_c = torch.log_softmax(cells, -1).gather(1, tokens[:, 3:4].clamp(0, cells.shape[1] - 1))
    moving = (tokens[:, 1:2] == 0).float()
    mask = torch.cat([torch.ones_like(moving), torch.ones_like(moving), moving, moving], 1)
    return torch.cat([lp_t, lp_s, lp_v, lp_c], dim=1), mask


class PointerPolicy:
    """The pointer policy as a benchmark :class:`~tampnav_bench.policies.base.Policy`.

    Also a SnapshotPolicy (seed, step stream) for branching rollouts.
    """

    version: ClassVar[str] = POINTER_VERSION
    requires: ClassVar[frozenset[str]] = frozenset({"rgb", "depth"})

    def __init__(self, net: PointerNet | None = None, *, checkpoint: str | None = None,
                 greedy: bool = False, init_seed: int = 0) -> None:
        if net is None:
            torch.manual_seed(init_seed)
            net = PointerNet()
            if checkpoint is not None:
                net.load_state_dict(torch.load(checkpoint, weights_only=True)["model"])
        self.net = net
        self.greedy = greedy
        self._seed, self._stream = 0, 0
        self._words: list[int] = []
        self.last_input: PointerInput | None = None

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Hash the instruction; seed the sampling streams."""
        self._words = hash_words(episode.instruction)
        self._seed, self._stream = int(seed), 0

    def get_state(self) -> tuple[int, int, tuple[int, ...]]:
        """(seed, stream, words): everything the next decision depends on."""
        return self._seed, self._stream, tuple(self._words)

    def set_state(self, state: tuple[int, int, tuple[int, ...]]) -> None:
        """Restore a snapshot from :meth:`get_state`."""
        self._seed, self._stream, words = state
        self._words = list(words)

    def set_sample_stream(self, stream: int) -> None:
        """Candidates of one decision sample on distinct streams."""
        self._stream = int(stream)

    def _generator(self, step: int) -> torch.Generator:
        h = hashlib.sha256(f"{self._seed}:{step}:{self._stream}".encode()).digest()
        return torch.Generator().manual_seed(int.from_bytes(h[:8], "little") & (2**62 - 1))

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """Sample (or, greedy, take the mode of) think, stop, view and cell."""
        x = make_input(obs, self._words)
        self.last_input = x
        with torch.no_grad():
            logits = self.net(x)
        gen = self._generator(obs.step)

        def pick(lg: torch.Tensor) -> int:
            if self.greedy:
                return int(lg.argmax())
            return int(torch.multinomial(torch.softmax(lg, -1), 1, generator=gen))

        think = pick(logits["think"][0])
        stop = pick(logits["stop"][0])
        view = pick(logits["view"][0]) if not stop else 0
        cell = pick(logits["cell"][0, view]) if not stop else 0
        tokens = [think, stop, view, cell]
        with torch.no_grad():
            lp, mask = token_logps(logits, torch.tensor([tokens]))
        extra: dict[str, Any] = {"tokens": tokens,
                                 "logp": [round(float(v), 6) for v in lp[0] * mask[0]],
                                 "format_ok": True}
        reasoning = "think" if think else None
        if stop:
            return PolicyOutput(StopAction(), reasoning=reasoning, reasoned=bool(think),
                                extra=extra)
        h, w = obs.rgb.shape[1], obs.rgb.shape[2]
        u, v = cell_to_pixel(cell, w, h)
        return PolicyOutput(PointAction(obs.view_names[view], u, v), reasoning=reasoning,
                            reasoned=bool(think), extra=extra)
