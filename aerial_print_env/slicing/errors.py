"""Errors of the slicing stage: a chunk that cannot be sliced, a G-code file that cannot be read."""

from __future__ import annotations


class SlicerError(ValueError):
    """A chunk cannot be sliced (empty, degenerate, open, or thinner than a bead)."""


class GCodeError(ValueError):
    """A G-code line cannot be parsed; the message names the line number."""

    def __init__(self, message: str, line_number: int | None = None) -> None:
        self.line_number = line_number
        super().__init__(message if line_number is None else f"G-code line {line_number}: {message}")


class CuraEngineError(RuntimeError):
    """CuraEngine is missing, misconfigured, or failed on a chunk."""
