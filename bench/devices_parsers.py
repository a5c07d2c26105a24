"""Parser throughput in packets/s against the serial line's own limit (a bench prints; it is not a test).

The limit: 9-byte ISDV4 packets at 38400 baud, 10 bits a byte, are at most 38400 / 90 = 427 packets/s
(7-byte Wacom IV packets at 9600 baud: 137/s; 5-byte Summagraphics MM packets at 9600 baud 8O1,
11 bits a byte: 174/s). The aim is 1000x headroom over the line.
"""

from __future__ import annotations

import os
import time

import numpy as np

from usdretime.devices.evdev import ABS_PRESSURE, ABS_X, ABS_Y, EVENT, AbsInfo, EvdevParser
from usdretime.devices import summa
from usdretime.devices.isdv4 import Isdv4Parser, encode_pen
from usdretime.devices.wacom4 import Wacom4Parser, encode_packet

N = 50_000
rng = np.random.default_rng(0)
xs, ys, ps = rng.integers(0, 20000, N), rng.integers(0, 15000, N), rng.integers(0, 255, N)


def _bench(name: str, make, stream: bytes, n: int, line_limit: float, chunk: int) -> None:
    """Best of 7 runs, by CPU time (this process's own, so other load on a shared machine counts less) and wall time."""
    cpu = wall = float("inf")
    for _ in range(7):
        p = make()
        c0, w0 = time.process_time(), time.perf_counter()
        got = 0
        for k in range(0, len(stream), chunk):
            got += len(p.feed(stream[k : k + chunk]))
        cpu, wall = min(cpu, time.process_time() - c0), min(wall, time.perf_counter() - w0)
        assert got == n, (name, got)
    rate = n / cpu
    print(f"{name:>8}: {rate:12,.0f} packets/s  (line limit {line_limit:6.0f}/s)  headroom {rate / line_limit:8,.0f}x"
          f"  (wall clock: {n / wall / line_limit:6,.0f}x)  [chunks of {chunk} B]")


def main() -> None:
    isdv4 = b"".join(encode_pen(int(x), int(y), int(p), tip=True) for x, y, p in zip(xs, ys, ps))
    wacom = b"".join(encode_packet(int(x), int(y), int(p), tip=True) for x, y, p in zip(xs, ys, ps))
    mm = b"".join(summa.encode_packet(int(x) % 9000, int(y) % 6000, tip=True) for x, y in zip(xs, ys))
    axes = {ABS_X: AbsInfo(0, 0, 20000), ABS_Y: AbsInfo(0, 0, 15000), ABS_PRESSURE: AbsInfo(0, 0, 255)}
    ev = b"".join(
        EVENT.pack(1, k, 3, ABS_X, int(x)) + EVENT.pack(1, k, 3, ABS_Y, int(y)) + EVENT.pack(1, k, 3, ABS_PRESSURE, int(p)) + EVENT.pack(1, k, 0, 0, 0)
        for k, (x, y, p) in enumerate(zip(xs, ys, ps))
    )
    isdv4_limit = 38400 / (9 * 10)
    print(f"line limit: 9-byte packets at 38400 baud = {isdv4_limit:.0f} packets/s; load average {os.getloadavg()[0]:.1f}")
    for chunk in (9 * 8, 4096):
        _bench("isdv4", Isdv4Parser, isdv4, N, isdv4_limit, chunk)
    _bench("wacom4", Wacom4Parser, wacom, N, 9600 / (7 * 10), 4096)
    mm_limit = 9600 / (summa.PACKET_LENGTH * summa.BITS_PER_BYTE)
    for chunk in (summa.PACKET_LENGTH * 8, 4096):
        _bench("summa", summa.SummaParser, mm, N, mm_limit, chunk)
    _bench("evdev", lambda: EvdevParser(axes), ev, N, isdv4_limit, 96 * 64)


if __name__ == "__main__":
    main()
