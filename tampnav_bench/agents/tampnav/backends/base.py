"""The backend contract: who answers one decision's prompt.

A backend receives a :class:`DecisionRequest` (the rendered messages, the memory context,
the reasoning rule and the raw observation) and returns a :class:`BackendReply` whose
``raw_text`` the policy parses with the strict schema (:mod:`..parsing`), whoever produced
it. Transport problems (timeouts, refused connections, server errors after the retries) are
raised as :class:`BackendError`; a reply the schema rejects is the policy's business.

Backends hold per-episode state only (``reset``) and no state shared between instances, so
each harness worker process (``--workers N``) builds its own and nothing is shared. A local
transformers backend fits the same contract (consume ``messages``, return text).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Protocol, runtime_checkable

from tampnav_bench.agents.tampnav.memory import MemoryContext
from tampnav_bench.agents.tampnav.prompts import Message, ThinkPolicy, correction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation


@dataclass(frozen=True, eq=False)
class DecisionRequest:
    """Everything a backend may use for one decision (no privileged information)."""

    episode_id: str
    step: int
    instruction: str
    think_policy: ThinkPolicy
    messages: tuple[Message, ...]
    memory: MemoryContext
    observation: PolicyObservation
    prompt_tokens: int
    width: int
    height: int
    attempt: int = 0
    """0 for the first request of a decision, 1… for format retries."""

    @property
    def view_names(self) -> tuple[str, ...]:
        """Names of the views, in the rig's order."""
        return tuple(self.observation.view_names)

    def retry(self, raw: str, error: str) -> DecisionRequest:
        """The format-retry request: the bad answer and a correction appended."""
        return replace(self, messages=correction(self.messages, raw, error),
                       attempt=self.attempt + 1)


@dataclass(frozen=True)
class BackendReply:
    """What came back: the answer text and how long it took."""

    raw_text: str
    latency_s: float
    attempts: int = 1
    """Transport attempts it took (1 = no retry)."""
    reasoning_text: str | None = None
    """Reasoning returned on a separate channel (e.g. vLLM ``reasoning_content``)."""
    info: Mapping[str, Any] = field(default_factory=dict)
    """JSON-serialisable details for the decision record (never secrets)."""


class BackendError(RuntimeError):
    """No usable reply: the message says why (already free of secrets)."""

    def __init__(self, message: str, *, kind: str, attempts: int, latency_s: float) -> None:
        super().__init__(message)
        self.kind = kind
        """``timeout``, ``connection``, ``http`` or ``protocol``."""
        self.attempts = attempts
        self.latency_s = latency_s


class BackendUnavailable(RuntimeError):
    """Raised by the policy after too many consecutive backend failures (fails the episode)."""


@runtime_checkable
class Backend(Protocol):
    """A model that answers decision requests."""

    name: ClassVar[str]
    requires: frozenset[str]
    """What the backend needs from the observation (narrows the policy's ``requires``)."""

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Start an episode."""

    def decide(self, request: DecisionRequest) -> BackendReply:
        """Answer one request; raise :class:`BackendError` when no answer comes."""

    def describe(self) -> dict[str, Any]:
        """JSON description for config.json (never secrets)."""

    def close(self) -> None:
        """Release resources."""
