"""Read an English navigation instruction into ordered sub-goals (for the reference backend).

A deliberately small, robust reader for R2R/RxR-style text: it splits sentences and clauses
(commas, "and", "then") and recognises, per clause, landmarks (``[colour] <category noun>``
with the benchmark's categories and palette, ``plant in the <colour> pot``), rooms (common
names and synonyms), doorways (with side and ordinal), turns (left, right, around) and the
stop condition. Start descriptions ("You begin in the kitchen", "You are facing the TV")
are context, not sub-goals. A turn attaches to the next sub-goal as a direction hint.
Unrecognised clauses are ignored, so paraphrases degrade gracefully.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

from tampnav_bench.scenes.categories import OBJECT_CLASSES
from tampnav_bench.scenes.procgen.furniture import PALETTE

#: Room words → room type (longest phrases are matched first).
ROOM_WORDS: dict[str, str] = {
    "bedroom": "bedroom", "bathroom": "bathroom", "restroom": "bathroom",
    "kitchen": "kitchen", "living room": "living_room", "lounge": "living_room",
    "family room": "living_room", "dining room": "dining_room", "dining area": "dining_room",
    "office": "office", "study": "office", "hallway": "hallway", "corridor": "hallway",
    "hall": "hallway", "laundry room": "laundry", "laundry": "laundry",
    "walk-in closet": "closet", "closet": "closet", "entryway": "entryway",
    "entrance hall": "entryway", "foyer": "entryway", "entrance": "entryway",
}
#: Extra names of object categories (the category's own name, spaces for underscores, too).
ALIASES: dict[str, str] = {
    "tv": "tv", "television": "tv", "tv stand": "tv_stand", "potted plant": "plant",
    "counter": "kitchen_counter", "washer": "washing_machine", "bin": "trash_can",
    "bookcase": "bookshelf", "couch": "sofa", "fridge": "fridge", "refrigerator": "fridge",
}
COLOUR_WORDS: dict[str, str] = {**{c: c for c in PALETTE}, "gray": "grey"}
ORDINALS = {"first": 1, "second": 2, "third": 3, "fourth": 4, "fifth": 5}

SubGoalKind = Literal["landmark", "room", "exit"]


def _alternation(words: list[str]) -> str:
    return "|".join(re.escape(w) for w in sorted(words, key=len, reverse=True))


_NOUNS: dict[str, str] = {c.replace("_", " "): c for c in OBJECT_CLASSES} | ALIASES
_COLOURS = _alternation(list(COLOUR_WORDS))
_LANDMARK = re.compile(
    rf"\b(?:plant in the (?P<pot>{_COLOURS}) pot|(?:(?P<colour>{_COLOURS})\s+)?"
    rf"(?P<noun>{_alternation(list(_NOUNS))}))s?\b")
_ROOM = re.compile(rf"\b(?P<room>{_alternation(list(ROOM_WORDS))})\b")
_SIDE = re.compile(r"\b(?:on|to)\s+(?:your|the)\s+(?P<side>left|right)\b")
_TURN = re.compile(
    r"\b(?:turn|make|take|hang|face|bear|veer|go|keep|head)\b(?:\s+\w+){0,3}?\s+"
    r"(?P<dir>left|right|around)\b|\b(?P<uturn>u-turn|double back|the other way|spin around)\b")
_STOP = re.compile(r"\b(?:stop|wait|stand|halt)\b")
_EXIT = re.compile(r"\b(?:exit|leave|out of)\b")
_DOOR = re.compile(r"\b(?:door|doorway|doors|doorways)\b")
_START = re.compile(r"^(?:you are (?:standing|starting)|you (?:begin|start) in|you are in)\b")
_FACING = re.compile(r"\b(?:facing|in front of you)\b")
_SPLIT = re.compile(r"\s*(?:,\s*and then\s+|,\s*then\s+|\s+and then\s+|\s+then\s+|,\s*and\s+"
                    r"|\s+and\s+|,\s*|;\s*)")
_NOISE = re.compile(r"^(?:now|next|after that|from there|once there|finally)\b\s*,?\s*")


@dataclass(frozen=True)
class SubGoal:
    """One step of the plan, in instruction order."""

    kind: SubGoalKind
    text: str
    """The clause it came from."""
    category: str | None = None
    colour: str | None = None
    room: str | None = None
    """Room type (``kitchen``, ``living_room``…) of a room or exit sub-goal."""
    turn: str | None = None
    """Direction hint on starting this sub-goal: ``left``, ``right`` or ``around``."""
    side: str | None = None
    """Side the landmark or door is on (``left``/``right``), when the text says."""
    ordinal: int | None = None
    final: bool = False
    """Reaching it means stopping."""

    def describe(self) -> str:
        """A short noun phrase for reasoning text."""
        if self.kind == "landmark":
            noun = (self.category or "object").replace("_", " ")
            return f"the {self.colour} {noun}" if self.colour else f"the {noun}"
        room = (self.room or "room").replace("_", " ")
        if self.kind == "exit":
            return f"the way out of the {room}" if self.room else "the way out (a doorway)"
        return f"the {room}" if self.room else "the destination"


@dataclass(frozen=True)
class Plan:
    """The instruction read as sub-goals plus the start context."""

    subgoals: tuple[SubGoal, ...]
    start_room: str | None = None
    facing: tuple[str, str | None] | None = None
    """(category, colour) the instruction says the agent faces at the start."""


def find_landmark(text: str) -> tuple[str, str | None] | None:
    """The first landmark of a text as (category, colour or None)."""
    m = _LANDMARK.search(text)
    if not m:
        return None
    if m.group("pot"):
        return "plant", COLOUR_WORDS[m.group("pot")]
    colour = m.group("colour")
    return _NOUNS[m.group("noun")], COLOUR_WORDS[colour] if colour else None


def find_room(text: str) -> str | None:
    """The first room type named in a text."""
    m = _ROOM.search(text)
    return ROOM_WORDS[m.group("room")] if m else None


def find_turn(text: str) -> str | None:
    """``left``, ``right`` or ``around`` when the text turns."""
    m = _TURN.search(text)
    if not m:
        return None
    return "around" if m.group("uturn") else m.group("dir")


def clauses(text: str) -> list[str]:
    """Lower-case clauses in order."""
    out: list[str] = []
    for sentence in re.split(r"[.!?]+", text.lower()):
        for c in _SPLIT.split(sentence.strip()):
            c = _NOISE.sub("", c.strip())
            if c:
                out.append(c)
    return out


def parse_instruction(text: str) -> Plan:
    """Sub-goals of an instruction (see the module docstring)."""
    goals: list[SubGoal] = []
    turn: str | None = None
    start_room: str | None = None
    facing: tuple[str, str | None] | None = None

    def add(goal: SubGoal) -> None:
        nonlocal turn
        goals.append(SubGoal(**{**goal.__dict__, "turn": goal.turn or turn}))
        turn = None

    for c in clauses(text):
        lm = find_landmark(c)
        room = find_room(c)
        side_m = _SIDE.search(c)
        side = side_m.group("side") if side_m else None
        if _START.search(c):
            start_room = room or start_room
            if lm and _FACING.search(c):
                facing = lm
            continue
        if _FACING.search(c) and lm and not _STOP.search(c) and not goals:
            facing = lm
            continue
        if _STOP.search(c):
            if lm:
                if goals and goals[-1].kind == "landmark" and (goals[-1].category,
                                                               goals[-1].colour) == lm:
                    goals[-1] = SubGoal(**{**goals[-1].__dict__, "final": True})
                else:
                    add(SubGoal("landmark", c, category=lm[0], colour=lm[1], side=side,
                                final=True))
            elif room:
                add(SubGoal("room", c, room=room, final=True))
            elif goals:
                goals[-1] = SubGoal(**{**goals[-1].__dict__, "final": True})
            continue
        if lm:
            add(SubGoal("landmark", c, category=lm[0], colour=lm[1], side=side))
            continue
        if _DOOR.search(c) and re.search(r"\b(?:pass|past)\b", c):
            continue
        if _DOOR.search(c) or (_EXIT.search(c) and room):
            ordinal = next((n for w, n in ORDINALS.items() if re.search(rf"\b{w}\b", c)), None)
            add(SubGoal("exit", c, room=room if _EXIT.search(c) else None, side=side,
                        ordinal=ordinal, turn=find_turn(c)))
            continue
        if room:
            add(SubGoal("room", c, room=room, turn=find_turn(c)))
            continue
        t = find_turn(c)
        if t:
            turn = t
    if goals and not any(g.final for g in goals):
        goals[-1] = SubGoal(**{**goals[-1].__dict__, "final": True})
    if not goals:
        goals.append(SubGoal("room", text.strip().lower(), turn=turn, final=True))
    return Plan(tuple(goals), start_room, facing)
