"""The token cost model of the context budget, defined once.

Costs approximate Qwen2.5-VL (the paper's base model) without needing its tokenizer:

* an image costs one token per 28×28 pixel cell (14-px patches merged 2×2), so a 280×280
  view costs (280/28)² = 100 tokens;
* text costs ⌈characters / 4⌉ tokens (the usual English rule of thumb), which also prices a
  text STI such as ``<sti t=12 x=3.41 y=-0.52 yaw=87>`` (≈ 8 tokens); an embedded STI (the
  paper's RoPE+MLP token) would cost 1.

The model only has to be consistent: the same function prices what the memory admits and
what the prompt finally contains, so the budget check is exact under this model.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

TOKEN_MODEL_VERSION = "tokens-qwen25vl-approx-v1"


@dataclass(frozen=True)
class TokenCosts:
    """Prices of images and text in context tokens."""

    patch: int = 28
    """Pixels per image token along each axis."""
    chars_per_token: float = 4.0

    def image(self, height: int, width: int) -> int:
        """Tokens of one image of ``height``×``width`` pixels."""
        return math.ceil(height / self.patch) * math.ceil(width / self.patch)

    def text(self, text: str) -> int:
        """Tokens of a text."""
        return math.ceil(len(text) / self.chars_per_token)

    def describe(self) -> dict[str, Any]:
        """JSON description for config.json."""
        return {"version": TOKEN_MODEL_VERSION, **asdict(self)}
