"""Errors that carry a message for the user: which file, which row or key, what is wrong."""

from __future__ import annotations

ECHO_LIMIT = 60  # characters of a user's value that a message repeats


class InputError(Exception):
    """Bad input (data file, config value). Stage scripts turn it into one log line and exit 1."""

    def __init__(self, source: str, message: str):
        self.source = str(source)
        super().__init__(f"{self.source}: {message}")


def shown(value: object, limit: int = ECHO_LIMIT) -> str:
    """``repr(value)`` cut to ``limit`` characters, so that no message echoes an unbounded value."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"
