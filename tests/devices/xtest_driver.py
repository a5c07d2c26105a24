"""Drive the real X pointer along a stroke with XTest, logging each event's send time (run as a script).

usage: python xtest_driver.py X0 Y0 N INTERVAL LOG — press at (X0, Y0), move N times one pixel right
(and a sine up and down), release; each line of LOG is "kind t x y t_sync" with t on time.monotonic()
when the event was flushed to the server and t_sync when a round trip after it returned (the server
had handled the event by then: t_sync - t says how late the X server itself was).
"""

from __future__ import annotations

import math
import sys
import time

from Xlib import X, display
from Xlib.ext import xtest


def main() -> None:
    x0, y0, n, interval, log = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
    try:
        import os

        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))  # best effort: a punctual driver
    except (AttributeError, OSError):
        pass
    d = display.Display()
    rows = []

    def send(kind: str, x: int, y: int, detail: int = 0) -> None:
        if kind == "motion":
            xtest.fake_input(d, X.MotionNotify, x=x, y=y)
        else:
            xtest.fake_input(d, X.ButtonPress if kind == "press" else X.ButtonRelease, detail)
        d.flush()
        t = time.monotonic()
        d.sync()
        rows.append(f"{kind} {t:.9f} {x} {y} {time.monotonic():.9f}")

    xtest.fake_input(d, X.MotionNotify, x=x0 - 5, y=y0)
    d.sync()
    time.sleep(0.2)
    send("motion", x0, y0)
    time.sleep(interval)
    send("press", x0, y0, 1)
    next_t = time.monotonic() + interval
    for k in range(1, n + 1):
        while time.monotonic() < next_t:
            time.sleep(0.0002)
        send("motion", x0 + k, y0 - int(round(40 * math.sin(k / 25.0))))
        next_t += interval
    time.sleep(interval)
    send("release", x0 + n, y0 - int(round(40 * math.sin(n / 25.0))), 1)
    d.sync()
    with open(log, "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
