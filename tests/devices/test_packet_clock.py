"""Serial time stamps: packets of one read get distinct times at the measured rate, and the clock does not drift."""

from __future__ import annotations

import numpy as np

from usdretime.devices.serialport import PacketClock


def test_packets_sharing_a_read_are_spread_at_the_measured_period() -> None:
    c = PacketClock(min_period=9 * 10 / 38400)
    t = 100.0
    for k in range(20):  # a device streaming at 100 Hz, read promptly
        assert c.stamp(t + k * 0.01, 1) == [t + k * 0.01]
    times = c.stamp(t + 22 * 0.01 + 0.004, 3)  # sent at .20 .21 .22, read 4 ms late in one chunk
    assert np.all(np.diff(times) > 0) and times[-1] <= t + 0.224
    assert np.allclose(times, [t + 0.20, t + 0.21, t + 0.22], atol=4e-4)
    assert abs(c.period - 0.01) < 1e-3


def test_a_late_read_is_stamped_one_period_after_the_last_packet() -> None:
    c = PacketClock(min_period=0.001)
    for k in range(20):
        c.stamp(k * 0.01, 1)
    [late] = c.stamp(20 * 0.01 + 0.003, 1)  # sent at 0.200, read 3 ms late
    assert abs(late - 0.200) <= 0.0002


def test_the_clock_never_drifts_from_the_read_times() -> None:
    rng = np.random.default_rng(1)
    c = PacketClock(min_period=0.001)
    send = np.arange(2000) * 0.005
    reads = send + rng.exponential(0.0003, send.size)  # delays are positive, mostly small
    got = np.array([c.stamp(r, 1)[0] for r in reads])
    assert np.all(np.diff(got) > 0) and np.all(got <= reads)
    assert np.abs(got - send).max() < 0.0025 and np.median(np.abs(got - send)) < 0.0003
