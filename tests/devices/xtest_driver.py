"""Drive the real X pointer along a stroke with XTest, logging each event's send time (run as a script).

usage: python xtest_driver.py X0 Y0 N INTERVAL LOG [SNAP] — press at (X0, Y0), move N times one pixel
right (and a sine up and down), release; each line of LOG is "kind t x y t_sync t_pre" with t on
time.monotonic() when the event was flushed to the server, t_sync when a round trip after it
returned (the server had handled the event by then: t_sync - t says how late the X server itself was)
and t_pre just before the event was handed to Xlib (no client can have seen it earlier). The driver
keeps to its schedule as well as the machine lets it; when it falls behind it goes on, and the log
holds the real times, which are what the readers are judged against.
With SNAP, the screen is saved as SNAP.before.npy before the press and SNAP.held.npy while the button
is still held after the last move ((h, w, 3) uint8 RGB, what the X server shows).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from Xlib import X, display
from Xlib.ext import xtest


def snapshot(d: display.Display, path: str) -> None:
    """The whole screen as (h, w, 3) RGB, from the server's own picture (GetImage on the root window)."""
    root = d.screen().root
    g = root.get_geometry()
    img = root.get_image(0, 0, g.width, g.height, X.ZPixmap, 0xFFFFFFFF)
    px = np.frombuffer(img.data, dtype=np.uint8).reshape(g.height, g.width, 4)  # BGRX on a depth-24 screen
    np.save(path, px[:, :, 2::-1].copy())


def main() -> None:
    x0, y0, n, interval, log = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
    snap = sys.argv[6] if len(sys.argv) > 6 else None
    try:
        import os

        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))  # best effort: a punctual driver
    except (AttributeError, OSError):
        pass
    d = display.Display()
    rows = []

    def send(kind: str, x: int, y: int, detail: int = 0) -> None:
        t_pre = time.monotonic()
        if kind == "motion":
            xtest.fake_input(d, X.MotionNotify, x=x, y=y)
        else:
            xtest.fake_input(d, X.ButtonPress if kind == "press" else X.ButtonRelease, detail)
        d.flush()
        t = time.monotonic()
        d.sync()
        rows.append(f"{kind} {t:.9f} {x} {y} {time.monotonic():.9f} {t_pre:.9f}")

    xtest.fake_input(d, X.MotionNotify, x=x0 - 5, y=y0)
    d.sync()
    time.sleep(0.2)
    send("motion", x0, y0)
    if snap:
        time.sleep(0.1)  # a few frames with the pointer here
        snapshot(d, snap + ".before.npy")
    time.sleep(interval)
    send("press", x0, y0, 1)
    next_t = time.monotonic() + interval
    for k in range(1, n + 1):
        while time.monotonic() < next_t:
            time.sleep(0.0002)
        send("motion", x0 + k, y0 - int(round(40 * math.sin(k / 25.0))))
        next_t += interval
    time.sleep(interval)
    if snap:
        time.sleep(0.1)  # the frames that draw the last moves
        snapshot(d, snap + ".held.npy")
    send("release", x0 + n, y0 - int(round(40 * math.sin(n / 25.0))), 1)
    d.sync()
    with open(log, "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
