"""Prompt templates of the TAMP-Nav agent, versioned in one place (``PROMPT_VERSION``).

The layout follows the paper's setup: a system prompt (the pointing action space with the
four views named front/left/back/right, the memory legend, the output schema), then one user
message: the instruction, the memory (oldest first: anchors with their views and progress
notes, STIs, recent frames), the current four views, and this step's reasoning rule.

Messages are backend-neutral (:class:`Message` with text and image parts holding arrays);
the OpenAI backend turns images into PNG data URLs, the reference backend only prices them.
Change any template → bump ``PROMPT_VERSION`` (it is recorded in every run's config.json).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from tampnav_bench.agents.tampnav.tokens import TokenCosts

if TYPE_CHECKING:
    from tampnav_bench.agents.tampnav.memory import MemoryContext

PROMPT_VERSION = "tampnav-prompt-v1"
REASONING_MODES = ("auto", "dense", "fixed", "never")
ThinkPolicy = Literal["required", "forbidden", "optional"]

SYSTEM_TEMPLATE = (
    "You are a navigation agent that moves by pointing. At every step you see four "
    "egocentric camera views named {views} ({width}x{height} pixels each, together covering "
    "360 degrees around you), a navigation instruction and your memory of this episode. "
    "Choose ONE view and ONE pixel (u, v) on the floor where you want to go next: u is the "
    "column (0 = left edge, {umax} = right edge), v is the row (0 = top, {vmax} = bottom). "
    "The pixel is lifted to 3D with depth and a controller drives you there. When you have "
    "reached the place the instruction describes, stop.\n"
    "{memory_legend}\n"
    "Answer with exactly one JSON object and nothing else, either\n"
    '{{"action": "point", "view": "<one of {views}>", "u": <integer 0-{umax}>, '
    '"v": <integer 0-{vmax}>}}\n'
    'or {{"action": "stop"}}.\n'
    'When you reason, add a "think" field (a string) with your step-by-step reasoning: what '
    "you see in the views, which part of the instruction you are on, and why this view and "
    "pixel (or stopping) follow."
)

MEMORY_LEGENDS = {
    "at-mem": (
        "Memory, oldest first: anchors (steps where you reasoned: their views and your "
        "reasoning then, as progress notes), space-time indicators <sti t=STEP x=M y=M "
        "yaw=DEG> for the steps in between (x metres ahead of and y metres left of your start "
        "pose, yaw degrees counter-clockwise from your start heading), and recent frames "
        "since the last anchor."
    ),
    "no-sti": (
        "Memory, oldest first: anchors (steps where you reasoned: their views and your "
        "reasoning then, as progress notes) and recent frames since the last anchor."
    ),
    "full": "Memory: past frames of this episode, oldest first.",
    "uniform": "Memory: past frames of this episode, oldest first.",
}

THINK_RULES: dict[str, str] = {
    "required": 'This step you MUST include a "think" field before deciding.',
    "forbidden": 'This step do NOT include a "think" field: answer with the action only.',
    "optional": (
        'Include a "think" field only if this step needs reasoning (a junction or doorway, a '
        "landmark of the instruction in sight, being lost, or deciding to stop); otherwise "
        "answer with the action only."
    ),
}

CORRECTION_TEMPLATE = (
    "Your previous answer was not valid ({error}). Answer again with exactly one JSON object "
    "that follows the schema, and nothing else."
)


@dataclass(frozen=True)
class TextPart:
    """A text segment of a message."""

    text: str


@dataclass(frozen=True, eq=False)
class ImagePart:
    """An image segment: an (H, W, 3) uint8 array and what it shows (``step 3 front``)."""

    image: np.ndarray
    label: str


Part = TextPart | ImagePart


@dataclass(frozen=True)
class Message:
    """One chat message."""

    role: Literal["system", "user", "assistant"]
    parts: tuple[Part, ...]

    @property
    def text(self) -> str:
        """The message's text parts joined by newlines (images left out)."""
        return "\n".join(p.text for p in self.parts if isinstance(p, TextPart))

    @property
    def images(self) -> tuple[ImagePart, ...]:
        """The message's images, in order."""
        return tuple(p for p in self.parts if isinstance(p, ImagePart))


def think_policy(reasoning: str, step: int, fixed_interval: int = 3) -> ThinkPolicy:
    """The reasoning rule of a step under a reasoning mode (see ``REASONING_MODES``).

    ``auto``: the model decides; ``dense``: every step; ``fixed``: steps 0, k, 2k, … must
    reason and the others must not; ``never``: no step may reason.
    """
    if reasoning == "auto":
        return "optional"
    if reasoning == "dense":
        return "required"
    if reasoning == "never":
        return "forbidden"
    if reasoning == "fixed":
        return "required" if step % fixed_interval == 0 else "forbidden"
    raise ValueError(f"unknown reasoning mode {reasoning!r}; expected one of {REASONING_MODES}")


def system_prompt(view_names: Sequence[str], width: int, height: int, memory_mode: str) -> str:
    """The system prompt for a rig and memory mode."""
    return SYSTEM_TEMPLATE.format(views=", ".join(view_names), width=width, height=height,
                                  umax=width - 1, vmax=height - 1,
                                  memory_legend=MEMORY_LEGENDS[memory_mode])


def views_text(names: Sequence[str]) -> str:
    """The legend of a frame's images, ``views: front, left, back, right``."""
    return f"views: {', '.join(names)}" if names else "views: none"


def anchor_text(label: str, sti: str | None, views: Sequence[str], reasoning: str | None) -> str:
    """Text of an explicit anchor (label, STI, view legend, progress note)."""
    parts = [f"[{label}]"]
    if sti:
        parts.append(sti)
    parts.append(views_text(views) + ".")
    if reasoning:
        parts.append(f"Progress: {reasoning}")
    return " ".join(parts)


def frame_text(label: str, sti: str | None, views: Sequence[str]) -> str:
    """Text of a memory frame (recent or past)."""
    return " ".join([f"[{label}]", *([sti] if sti else []), views_text(views) + "."])


def current_text(step: int, sti: str | None, views: Sequence[str]) -> str:
    """Header of the current observation."""
    head = f"Current observation (step {step})" if sti is None else f"Current observation {sti}"
    return f"{head}, {views_text(views)}:"


def render_messages(
    *,
    instruction: str,
    step: int,
    views: np.ndarray | None,
    view_names: Sequence[str],
    width: int,
    height: int,
    memory: MemoryContext,
    memory_mode: str,
    policy: ThinkPolicy,
    current_sti: str | None,
) -> tuple[Message, ...]:
    """System and user messages of one decision (images as arrays)."""
    parts: list[Part] = [TextPart(f"Instruction: {instruction}")]
    if memory.items:
        parts.append(TextPart("Memory:"))
        for item in memory.items:
            parts.append(TextPart(item.text))
            parts += [ImagePart(img, f"step {item.step} {name}")
                      for name, img in zip(item.view_names, item.images)]
    names = tuple(view_names) if views is not None else ()
    parts.append(TextPart(current_text(step, current_sti, names)))
    if views is not None:
        parts += [ImagePart(views[i], f"current {n}") for i, n in enumerate(view_names)]
    parts.append(TextPart(THINK_RULES[policy] + " Answer with the JSON object only."))
    system = Message("system", (TextPart(system_prompt(view_names, width, height,
                                                       memory_mode)),))
    return system, Message("user", tuple(parts))


def correction(messages: Sequence[Message], raw: str, error: str) -> tuple[Message, ...]:
    """The messages of a format retry: the bad answer and a request to fix it appended."""
    return (*messages, Message("assistant", (TextPart(raw[:2000]),)),
            Message("user", (TextPart(CORRECTION_TEMPLATE.format(error=error)),)))


def count_tokens(messages: Sequence[Message], costs: TokenCosts) -> int:
    """Context tokens of messages under the cost model (each part priced separately)."""
    total = 0
    for m in messages:
        for p in m.parts:
            if isinstance(p, TextPart):
                total += costs.text(p.text)
            else:
                total += costs.image(p.image.shape[0], p.image.shape[1])
    return total


def describe_prompts() -> dict[str, Any]:
    """Version and content hash of every template (for config.json)."""
    blob = "\n".join([SYSTEM_TEMPLATE, *MEMORY_LEGENDS.values(), *THINK_RULES.values(),
                      CORRECTION_TEMPLATE])
    return {"version": PROMPT_VERSION,
            "sha256": hashlib.sha256(blob.encode()).hexdigest()[:16]}
