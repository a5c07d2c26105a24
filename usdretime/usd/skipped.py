"""What a group had to leave out: one record type that group collection and instance planning both return."""

from __future__ import annotations

from usdretime.frozen import frozen_dataclass


@frozen_dataclass
class Skipped:
    """An attribute or prim in the group that cannot take an over, and why."""

    path: str
    reason: str
