"""Anchor-Trajectory Memory (paper §3.2) and the memory ablations, as a pure data structure.

Every decision adds a :class:`StepRecord` (pose, views, reasoning or None). A step that
reasoned is an explicit anchor A_k = ⟨STI(t_k, x_k, y_k, yaw_k), its views, its reasoning as
the progress note⟩; steps between anchors keep only their STI (the trajectory stream T_k);
the working memory holds ``working_frames`` (2) frames sampled uniformly between the latest
anchor and the current step. :meth:`AnchorTrajectoryMemory.context` assembles what enters
the prompt under a token budget (priced by :mod:`.tokens`).

Modes (the paper's Table "memory" ablations):

* ``at-mem`` — anchors + STI stream + working memory (the full method);
* ``no-sti`` — AT-Mem without STIs: anchors (no STI) + working memory (no STI), no stream;
* ``full`` — raw past frames only, the most recent ones that fit the budget;
* ``uniform`` — raw past frames only, sampled uniformly over the whole history to fit.

Over budget, AT-Mem drops in :data:`DROP_ORDER`: oldest anchors' images first, then the
oldest STIs, then working frames, then anchors' progress notes, then whole anchors. The
current views and the instruction are not memory and are never dropped.

Uniform sampling of k out of n candidates takes the centres of k equal strata,
``⌊(i + ½)·n/k⌋`` for i = 0…k−1 (e.g. 2 of steps 4…8 → steps 5 and 7).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from tampnav_bench.agents.tampnav.prompts import anchor_text, frame_text
from tampnav_bench.agents.tampnav.sti import STIEncoder, TextSTIEncoder
from tampnav_bench.agents.tampnav.tokens import TokenCosts

MEMORY_MODES = ("at-mem", "no-sti", "full", "uniform")
#: What AT-Mem gives up first when the context is over budget.
DROP_ORDER = ("anchor_images", "sti", "working", "anchor_progress", "anchor")

ItemKind = Literal["anchor", "sti", "working", "frame"]


@dataclass(frozen=True, eq=False)
class StepRecord:
    """One decision as the memory keeps it."""

    step: int
    pose: tuple[float, float, float]
    """Odometry (x, y, yaw radians) at the decision."""
    views: tuple[np.ndarray, ...] = ()
    """The kept view images ((H, W, 3) each); emptied once no mode can use them."""
    view_names: tuple[str, ...] = ()
    reasoning: str | None = None

    @property
    def is_anchor(self) -> bool:
        """Whether the step reasoned (an explicit anchor)."""
        return self.reasoning is not None


@dataclass(frozen=True, eq=False)
class MemoryItem:
    """One entry of the context, in chronological order with the others."""

    kind: ItemKind
    step: int
    text: str
    images: tuple[np.ndarray, ...] = ()
    view_names: tuple[str, ...] = ()
    sti: str | object | None = None
    reasoning: str | None = None
    tokens: int = 0


@dataclass(frozen=True)
class MemoryContext:
    """What enters one decision's prompt from memory."""

    mode: str
    step: int
    items: tuple[MemoryItem, ...]
    tokens: int
    budget: int
    dropped: dict[str, int] = field(default_factory=dict)

    def steps(self, kind: ItemKind | None = None) -> tuple[int, ...]:
        """Steps of the items (of one kind)."""
        return tuple(i.step for i in self.items if kind is None or i.kind == kind)

    @property
    def image_steps(self) -> tuple[int, ...]:
        """Steps whose images are in the context."""
        return tuple(i.step for i in self.items if i.images)

    @property
    def sti_steps(self) -> tuple[int, ...]:
        """Steps whose STI is in the context."""
        return tuple(i.step for i in self.items if i.sti is not None)

    @property
    def n_images(self) -> int:
        """Number of memory images in the context."""
        return sum(len(i.images) for i in self.items)

    def summary(self) -> dict[str, Any]:
        """Compact JSON description (kept per decision in ``extra``)."""
        return {"mode": self.mode, "tokens": self.tokens, "budget": self.budget,
                "anchors": list(self.steps("anchor")), "working": list(self.steps("working")),
                "frames": list(self.steps("frame")), "stis": len(self.sti_steps),
                "images": self.n_images,
                "dropped": {k: v for k, v in self.dropped.items() if v}}


def uniform_sample(n: int, k: int) -> list[int]:
    """Indices of k of n items at the centres of k equal strata (all when k ≥ n)."""
    if k >= n:
        return list(range(n))
    return sorted({math.floor((i + 0.5) * n / k) for i in range(max(k, 0))})


class AnchorTrajectoryMemory:
    """The memory of one episode; see the module docstring for the modes and the budget."""

    def __init__(
        self,
        mode: str = "at-mem",
        *,
        encoder: STIEncoder | None = None,
        costs: TokenCosts | None = None,
        working_frames: int = 2,
        memory_views: Sequence[str] | None = None,
    ) -> None:
        if mode not in MEMORY_MODES:
            raise ValueError(f"unknown memory mode {mode!r}; expected one of {MEMORY_MODES}")
        self.mode = mode
        self.encoder: STIEncoder = encoder or TextSTIEncoder()
        self.costs = costs or TokenCosts()
        self.working_frames = working_frames
        self.memory_views = None if memory_views is None else tuple(memory_views)
        self._records: list[StepRecord] = []

    def reset(self) -> None:
        """Forget everything (new episode)."""
        self._records = []

    def get_state(self) -> tuple[StepRecord, ...]:
        """Snapshot (records are immutable, so a tuple of them is one)."""
        return tuple(self._records)

    def set_state(self, state: tuple[StepRecord, ...]) -> None:
        """Restore a snapshot from :meth:`get_state`."""
        self._records = list(state)

    @property
    def records(self) -> tuple[StepRecord, ...]:
        """Everything remembered, oldest first."""
        return tuple(self._records)

    @property
    def anchor_steps(self) -> tuple[int, ...]:
        """Steps that are explicit anchors."""
        return tuple(r.step for r in self._records if r.is_anchor)

    def add(
        self,
        step: int,
        pose: Sequence[float],
        views: np.ndarray | Sequence[np.ndarray] | None,
        view_names: Sequence[str],
        reasoning: str | None = None,
    ) -> None:
        """Remember decision ``step`` (its views are copied; ``reasoning`` makes an anchor)."""
        if self._records and step <= self._records[-1].step:
            raise ValueError(f"step {step} is not after {self._records[-1].step}")
        names = tuple(view_names)
        keep = names if self.memory_views is None else tuple(
            n for n in names if n in self.memory_views)
        imgs: tuple[np.ndarray, ...] = ()
        if views is not None:
            imgs = tuple(np.array(views[names.index(n)], copy=True) for n in keep)
        else:
            keep = ()
        rec = StepRecord(step, (float(pose[0]), float(pose[1]), float(pose[2])), imgs, keep,
                         reasoning if reasoning else None)
        if rec.is_anchor and self.mode in ("at-mem", "no-sti"):
            # Frames before the new anchor can never be working memory again: drop them.
            self._records = [r if r.is_anchor else replace(r, views=(), view_names=())
                             for r in self._records]
        self._records.append(rec)

    # ------------------------------------------------------------------ items

    def _sti(self, r: StepRecord) -> str | object:
        return self.encoder.encode(r.step, r.pose)

    def _item(self, kind: ItemKind, r: StepRecord, *, sti: bool, images: bool,
              progress: bool = True) -> MemoryItem:
        s = self._sti(r) if sti else None
        s_text = s if isinstance(s, str) else None
        imgs = r.views if images else ()
        names = r.view_names if images else ()
        reasoning = r.reasoning if progress and kind == "anchor" else None
        if kind == "anchor":
            text = anchor_text("anchor", s_text, names, reasoning)
        elif kind == "sti":
            text = str(s_text)
        else:
            text = frame_text("recent frame" if kind == "working" else "past frame", s_text,
                              names)
        tokens = self.costs.text(text) + sum(self.costs.image(*im.shape[:2]) for im in imgs)
        if s is not None and s_text is None:
            tokens += self.encoder.tokens(s, self.costs)
        return MemoryItem(kind, r.step, text, imgs, names, s, reasoning, tokens)

    # ---------------------------------------------------------------- context

    def context(self, step: int, budget: int) -> MemoryContext:
        """The memory part of decision ``step``'s prompt within ``budget`` tokens."""
        past = [r for r in self._records if r.step < step]
        budget = max(int(budget), 0)
        if self.mode in ("full", "uniform"):
            items, dropped = self._frames(past, budget)
        else:
            items, dropped = self._at_mem(past, budget, with_sti=self.mode == "at-mem")
        items.sort(key=lambda i: (i.step, i.kind != "anchor"))
        return MemoryContext(self.mode, step, tuple(items), sum(i.tokens for i in items),
                             budget, dropped)

    def _frames(self, past: list[StepRecord], budget: int) -> tuple[list[MemoryItem],
                                                                     dict[str, int]]:
        frames = [self._item("frame", r, sti=False, images=True) for r in past if r.views]
        if self.mode == "full":
            kept: list[MemoryItem] = []
            total = 0
            for it in reversed(frames):
                if total + it.tokens > budget:
                    break
                kept.append(it)
                total += it.tokens
        else:
            kept = []
            for k in range(len(frames), -1, -1):
                pick = [frames[i] for i in uniform_sample(len(frames), k)]
                if sum(i.tokens for i in pick) <= budget:
                    kept = pick
                    break
        return kept, {"frames": len(frames) - len(kept)}

    def _at_mem(self, past: list[StepRecord], budget: int, *, with_sti: bool
                ) -> tuple[list[MemoryItem], dict[str, int]]:
        last_anchor = max((r.step for r in past if r.is_anchor), default=-1)
        recent = [r for r in past if r.step > last_anchor and r.views]
        working = [recent[i] for i in uniform_sample(len(recent), self.working_frames)]
        working_steps = {r.step for r in working}
        items: list[MemoryItem] = []
        for r in past:
            if r.is_anchor:
                items.append(self._item("anchor", r, sti=with_sti, images=True))
            elif r.step in working_steps:
                items.append(self._item("working", r, sti=with_sti, images=True))
            elif with_sti:
                items.append(self._item("sti", r, sti=True, images=False))
        dropped = dict.fromkeys(DROP_ORDER, 0)
        total = sum(i.tokens for i in items)
        while total > budget and items:
            j, new, what = self._next_drop(items)
            total -= items[j].tokens
            if new is None:
                del items[j]
            else:
                items[j] = new
                total += new.tokens
            dropped[what] += 1
        return items, dropped

    def _next_drop(self, items: list[MemoryItem]) -> tuple[int, MemoryItem | None, str]:
        """The next reduction in DROP_ORDER: (index, replacement or None to delete, name)."""
        records = {r.step: r for r in self._records}
        for j, it in enumerate(items):
            if it.kind == "anchor" and it.images:
                r = records[it.step]
                return j, self._item("anchor", r, sti=it.sti is not None, images=False,
                                     progress=it.reasoning is not None), "anchor_images"
        for kind, what in (("sti", "sti"), ("working", "working")):
            for j, it in enumerate(items):
                if it.kind == kind:
                    return j, None, what
        for j, it in enumerate(items):
            if it.kind == "anchor" and it.reasoning is not None:
                r = records[it.step]
                return j, self._item("anchor", r, sti=it.sti is not None, images=False,
                                     progress=False), "anchor_progress"
        return 0, None, "anchor"
