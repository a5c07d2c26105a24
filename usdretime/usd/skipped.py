"""What a group had to leave out: one record type that group collection and instance planning both return."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Skipped:
    """An attribute or prim in the group that cannot take an over, and why."""

    path: str
    reason: str
