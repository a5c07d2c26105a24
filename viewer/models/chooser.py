"""The shot chooser `usdretime view` opens with no SHOT: the built-in shots as a list, one highlighted, one picked.

Plain data, no GL: the window (``viewer/chooser.py``) draws it, feeds it clicks and keys, and opens the shot
picked as ``usdretime view NAME`` would.
"""

from __future__ import annotations

from usdretime.frozen import frozen_dataclass


@frozen_dataclass
class ShotChoice:
    """One built-in shot as the chooser lists it: its name (what ``view NAME`` takes), target, view and one line on it."""

    name: str
    target: str
    joint: str | None
    view: str
    about: str


def builtin_choices() -> tuple[ShotChoice, ...]:
    """Every built-in shot, in the order ``usdretime shots`` lists them."""
    from usdretime import shots  # the registry imports no pxr

    out = []
    for name in shots.all_names():
        m = shots.SHOTS.get(name) or shots.CHARACTERS[name]
        out.append(ShotChoice(name, m.TARGET, getattr(m, "JOINT", None), m.VIEW, (m.__doc__ or "").strip().splitlines()[0]))
    return tuple(out)


class Chooser:
    """The list's state: which entry is highlighted, and the one picked (or that the window was closed unpicked)."""

    def __init__(self, choices: tuple[ShotChoice, ...]) -> None:
        if not choices:
            raise ValueError("a chooser needs at least one shot")
        self.choices = choices
        self.index = 0
        self.picked: ShotChoice | None = None
        self.cancelled = False

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.choices]

    @property
    def done(self) -> bool:
        """A shot was picked, or the chooser was closed: the window stops drawing it."""
        return self.picked is not None or self.cancelled

    def move(self, step: int) -> None:
        """Move the highlight by ``step`` entries (the arrow keys), stopping at either end."""
        self.index = min(max(self.index + step, 0), len(self.choices) - 1)

    def pick(self, name: str | None = None) -> ShotChoice:
        """Pick the shot named ``name`` (a click), else the highlighted one (Enter)."""
        if name is not None:
            if name not in self.names:
                raise KeyError(f"no built-in shot {name!r}; the chooser lists {', '.join(self.names)}")
            self.index = self.names.index(name)
        self.picked = self.choices[self.index]
        return self.picked

    def cancel(self) -> None:
        """Close the chooser with nothing picked (Esc, Q, the window's close)."""
        self.cancelled = True
