"""Secrets never reach a run folder: the API key and URL credentials are scrubbed on write.

Secrets are collected once per run (``$OPENAI_API_KEY``, the user, password and query values
of any URL among the policy arguments) and every string the harness writes (config, records,
summary, the recorded command line) goes through :meth:`Redactor.scrub`. Besides exact
occurrences it removes a secret cut short at either end of a string (an error text cut at
N characters mid-key), down to 6 characters. The backends redact too; this is the backstop.
"""

from __future__ import annotations

import os
from typing import Any
from urllib.parse import parse_qsl, urlsplit, urlunsplit

MASK = "***"
MIN_SECRET = 6
SECRET_ENV = ("OPENAI_API_KEY",)


def url_secrets(url: str) -> list[str]:
    """The user, password and query values of ``url`` (empty when it is not a URL)."""
    try:
        p = urlsplit(url)
    except ValueError:
        return []
    if not p.scheme or not p.netloc:
        return []
    out = [s for s in (p.username, p.password) if s]
    out += [v for _, v in parse_qsl(p.query, keep_blank_values=False)]
    return out


def redact_url(url: str) -> str:
    """``url`` with credentials and query values masked (stable, so resumes still match)."""
    p = urlsplit(url)
    host = p.hostname or ""
    netloc = f"{host}:{p.port}" if p.port else host
    if p.username or p.password:
        netloc = f"{MASK}@{netloc}"
    query = "&".join(f"{k}={MASK}" for k, _ in parse_qsl(p.query, keep_blank_values=True))
    return urlunsplit((p.scheme, netloc, p.path, query, ""))


class Redactor:
    """Scrubs known secrets from strings and nested JSON values."""

    def __init__(self, secrets: list[str] | tuple[str, ...] = ()) -> None:
        self.secrets = sorted({s for s in secrets if s and len(s) >= MIN_SECRET},
                              key=len, reverse=True)

    @classmethod
    def for_run(cls, policy_kwargs: dict[str, Any]) -> Redactor:
        """Secrets of a run: the key variables and anything secret in URL-valued arguments."""
        found = [os.environ.get(v, "") for v in SECRET_ENV]
        for v in policy_kwargs.values():
            if isinstance(v, str):
                found += url_secrets(v)
        return cls(found)

    def text(self, s: str) -> str:
        """``s`` without any secret, whole or cut at either end."""
        for secret in self.secrets:
            if secret in s:
                s = s.replace(secret, MASK)
            for n in range(len(secret) - 1, MIN_SECRET - 1, -1):
                if s.endswith(secret[:n]):
                    s = s[: len(s) - n] + MASK
                    break
            for n in range(len(secret) - 1, MIN_SECRET - 1, -1):
                if s.startswith(secret[-n:]):
                    s = MASK + s[n:]
                    break
        return s

    def scrub(self, value: Any) -> Any:
        """A copy of a JSON value with every string scrubbed."""
        if not self.secrets:
            return value
        if isinstance(value, str):
            return self.text(value)
        if isinstance(value, dict):
            return {self.text(str(k)): self.scrub(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [self.scrub(v) for v in value]
        return value


def public_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """Policy arguments as recorded: URL-valued strings with their secrets masked."""
    return {k: redact_url(v) if isinstance(v, str) and url_secrets(v) else v
            for k, v in kwargs.items()}
