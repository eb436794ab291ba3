"""Exception types of tampnav-bench. Each names the file, field or value that is wrong."""

from __future__ import annotations


class TampNavError(Exception):
    """Base class for every error raised on purpose by tampnav-bench."""


class SceneError(TampNavError):
    """A scene folder is missing, corrupted or inconsistent (the message names the file)."""


class InvalidActionError(TampNavError, ValueError):
    """An action cannot be executed: pixel outside the image, NaN, unknown view, bad type."""


class RegistryError(TampNavError, KeyError):
    """Unknown or duplicate name in a registry (the message suggests close names)."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly.
        return str(self.args[0]) if self.args else ""


class EpisodeError(TampNavError, ValueError):
    """A malformed episode file or record (the message names file, episode id and field)."""
