"""The progress bar ``retime`` and ``bake`` draw on a terminal while they write a large pass.

Terminal output is the CLI's: the USD layer takes a plain ``progress(n)`` callback
(``usdretime.usd.layers.Progress``) and knows nothing of how it is shown.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:
    from usdretime.usd.layers import Progress

PROGRESS_MIN = 100_000  # samples: smaller passes finish before a bar is worth drawing
BAR_CELLS = 25  # characters in the progress bar (4 % each)


def progress_bar(label: str = "writing", *, quiet: bool = False, stream: Any = None, minimum: int = PROGRESS_MIN) -> Callable[[int], Progress | None]:
    """A factory ``(total) -> tick or None`` drawing a bar on stderr for passes over ``minimum``
    samples; None when ``quiet``, the pass is small, or the stream is not a terminal."""

    out = stream if stream is not None else sys.stderr

    def start(total: int) -> Progress | None:
        if quiet or total <= minimum or not (hasattr(out, "isatty") and out.isatty()):
            return None
        state = {"done": 0, "shown": -1}

        def tick(n: int) -> None:
            state["done"] += n
            pct = min(100, int(100 * state["done"] / total))
            if pct == state["shown"]:
                return
            state["shown"] = pct
            done = pct * BAR_CELLS // 100
            bar = "#" * done + "." * (BAR_CELLS - done)
            out.write(f"\r{label} [{bar}] {pct:3d}%  {state['done']:,}/{total:,} samples")
            if state["done"] >= total:
                out.write("\n")
            out.flush()

        return tick

    return start
