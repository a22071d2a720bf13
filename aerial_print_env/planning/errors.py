"""The planning stage's error type."""

from __future__ import annotations


class PlanningError(ValueError):
    """A plan cannot be scheduled: a cycle, a print order that breaks a dependency, an unsupported chunk."""
