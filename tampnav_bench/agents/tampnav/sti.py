"""Space-Time Indicators (STI): the pose and time of one step, serialised in one place.

The paper embeds (t, x, y, yaw) with RoPE and an MLP into a single token. An HTTP backend
cannot take embeddings, so the default :class:`TextSTIEncoder` writes a compact text form,
``<sti t=12 x=3.41 y=-0.52 yaw=87>``: ``t`` is the decision index, ``x``/``y`` metres in the
odometry frame (x ahead of and y left of the start pose), ``yaw`` whole degrees
counter-clockwise from the start heading, in (−180, 180]. Anything implementing
:class:`STIEncoder` (e.g. an embedding encoder for a local model) can replace it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

from tampnav_bench.agents.tampnav.tokens import TokenCosts


@runtime_checkable
class STIEncoder(Protocol):
    """Encodes one step's pose and time; ``tokens`` prices the result in the context."""

    version: ClassVar[str]

    def encode(self, step: int, pose: Sequence[float]) -> str | object:
        """STI of decision ``step`` at odometry ``pose`` = (x, y, yaw radians)."""

    def tokens(self, encoded: str | object, costs: TokenCosts) -> int:
        """Context tokens of an encoded STI."""


def yaw_degrees(yaw: float) -> int:
    """Whole degrees in (−180, 180] of a yaw in radians."""
    d = round(math.degrees(yaw)) % 360
    return d - 360 if d > 180 else d


@dataclass(frozen=True)
class TextSTIEncoder:
    """``<sti t=12 x=3.41 y=-0.52 yaw=87>`` (see the module docstring)."""

    version: ClassVar[str] = "sti-text-v1"
    decimals: int = 2

    def encode(self, step: int, pose: Sequence[float]) -> str:
        """Text STI of decision ``step`` at ``pose`` = (x, y, yaw radians)."""
        x, y, yaw = (float(c) for c in pose[:3])
        n = self.decimals
        xs, ys = f"{round(x, n) + 0.0:.{n}f}", f"{round(y, n) + 0.0:.{n}f}"
        return f"<sti t={int(step)} x={xs} y={ys} yaw={yaw_degrees(yaw)}>"

    def tokens(self, encoded: str | object, costs: TokenCosts) -> int:
        """Priced as text."""
        return costs.text(str(encoded))


_STI = re.compile(r"<sti t=(-?\d+) x=(-?\d+(?:\.\d+)?) y=(-?\d+(?:\.\d+)?) yaw=(-?\d+)>")


def parse_sti(text: str) -> list[tuple[int, float, float, int]]:
    """Every text STI in ``text`` as (t, x, y, yaw degrees), in order of appearance."""
    return [(int(t), float(x), float(y), int(yaw)) for t, x, y, yaw in _STI.findall(text)]
