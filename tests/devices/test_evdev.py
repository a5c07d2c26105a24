"""The Linux input_event reader on recorded byte streams (this machine has no /dev/input), SYN_DROPPED included."""

from __future__ import annotations

import os
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import assert_one_line_error, run_cli

from usdretime.devices import evdev as ev
from usdretime.devices.evdev import AbsInfo, EvdevParser, EvdevSource
from usdretime.devices.samples import StrokeRecorder

AXES = {ev.ABS_X: AbsInfo(0, 0, 21600), ev.ABS_Y: AbsInfo(0, 0, 13500), ev.ABS_PRESSURE: AbsInfo(0, 0, 2047)}


def e(t: float, typ: int, code: int, value: int) -> bytes:
    """One struct input_event: timeval, u16 type, u16 code, s32 value."""
    sec = int(t)
    return ev.EVENT.pack(sec, int(round((t - sec) * 1e6)), typ, code, value)


def frame(t: float, x: int, y: int, p: int, keys: dict[int, int] | None = None) -> bytes:
    out = b"".join(e(t, ev.EV_KEY, k, v) for k, v in (keys or {}).items())
    out += e(t, ev.EV_ABS, ev.ABS_X, x) + e(t, ev.EV_ABS, ev.ABS_Y, y) + e(t, ev.EV_ABS, ev.ABS_PRESSURE, p)
    return out + e(t, ev.EV_SYN, ev.SYN_REPORT, 0)


def stroke_stream(n: int = 30) -> bytes:
    out = frame(10.0, 1000, 5000, 0, {ev.BTN_TOOL_PEN: 1})
    out += frame(10.005, 1000, 5000, 300, {ev.BTN_TOUCH: 1})
    for k in range(1, n):
        out += frame(10.005 + 0.005 * k, 1000 + 40 * k, 5000 - 10 * k, 300 + 20 * k)
    out += frame(10.005 + 0.005 * n, 1000 + 40 * n, 5000 - 10 * n, 0, {ev.BTN_TOUCH: 0})
    return out


def test_frames_become_samples_with_kernel_times_scaled_pressure_and_y_up() -> None:
    p = EvdevParser(AXES)
    samples = p.feed(stroke_stream())
    assert len(samples) == 32
    s = samples[1]
    assert (s.t, s.x, s.y, s.down, s.proximity) == (10.005, 1000.0, 13500.0 - 5000.0, True, True)
    assert s.pressure == pytest.approx(300 / 2047)
    assert not samples[0].down and not samples[-1].down
    assert p.extent == (21600.0, 13500.0)


def test_syn_dropped_discards_up_to_the_next_report_and_re_reads_state() -> None:
    calls = []

    def resync():
        calls.append(1)
        return {ev.ABS_X: 7000, ev.ABS_Y: 4000, ev.ABS_PRESSURE: 1000}, {ev.BTN_TOOL_PEN, ev.BTN_TOUCH}

    p = EvdevParser(AXES, resync=resync)
    stream = frame(1.0, 100, 100, 0, {ev.BTN_TOOL_PEN: 1})
    stream += e(1.01, ev.EV_ABS, ev.ABS_X, 5555) + e(1.01, ev.EV_SYN, ev.SYN_DROPPED, 0)
    stream += e(1.01, ev.EV_ABS, ev.ABS_X, 6666) + e(1.01, ev.EV_KEY, ev.BTN_TOUCH, 0)  # discarded
    stream += e(1.01, ev.EV_SYN, ev.SYN_REPORT, 0)
    stream += e(1.02, ev.EV_ABS, ev.ABS_Y, 4100) + e(1.02, ev.EV_SYN, ev.SYN_REPORT, 0)
    samples = p.feed(stream)
    assert calls == [1] and p.dropped == 1
    assert [s.t for s in samples] == [1.0, 1.02]
    last = samples[-1]
    assert (last.x, last.y, last.down) == (7000.0, 13500.0 - 4100.0, True)  # state from the re-read


@settings(derandomize=True, max_examples=60, deadline=None)
@given(cuts=st.lists(st.integers(0, 32 * 4 * 24), max_size=12))
def test_evdev_samples_do_not_depend_on_chunking(cuts: list[int]) -> None:
    data = stroke_stream()
    whole = EvdevParser(AXES).feed(data)
    p = EvdevParser(AXES)
    got, last = [], 0
    for c in sorted(set(min(c, len(data)) for c in cuts)) + [len(data)]:
        got += p.feed(data[last:c])
        last = c
    assert got == whole


def test_source_reads_a_recorded_stream_through_a_pipe() -> None:
    r, w = os.pipe()
    src = EvdevSource(f"/dev/fd/{r}", absinfo=AXES)
    src.start()
    data = stroke_stream()
    for k in range(0, len(data), 100):  # arrives in pieces, as from a device
        os.write(w, data[k : k + 100])
    os.close(w)
    rec = StrokeRecorder()
    deadline = time.monotonic() + 5
    while not rec.strokes and time.monotonic() < deadline:
        src.pump(0.01)
        rec.add(src.drain())
    src.stop()
    os.close(r)
    assert len(rec.strokes) == 1 and len(rec.strokes[0]) == 30
    assert src.status == "lost" and "end of the event stream" in str(src.error)


def test_record_without_a_tablet_is_one_clear_line(tmp_path) -> None:
    run = run_cli("record", "--device", "tablet", "-o", tmp_path / "r.json")
    assert_one_line_error(run, 1, "no pen tablet found")


def test_record_from_a_path_that_is_not_an_event_device(tmp_path) -> None:
    f = tmp_path / "notdev"
    f.write_bytes(b"")
    run = run_cli("record", "--device", f"tablet:{f}", "-o", tmp_path / "r.json")
    assert_one_line_error(run, 1, "not an input event device")


def test_a_pen_resting_on_the_tablet_is_sampled_where_it_rests_until_the_lift() -> None:
    # the kernel sends nothing while a pen rests unchanged: the reader samples it on the same clock
    r, w = os.pipe()
    src = EvdevSource(f"/dev/fd/{r}", absinfo=AXES, monotonic=True)
    src.start()
    rec = StrokeRecorder()
    try:
        t = time.monotonic()
        os.write(w, frame(t, 1000, 5000, 0, {ev.BTN_TOOL_PEN: 1}) + frame(t, 1000, 5000, 300, {ev.BTN_TOUCH: 1})
                 + frame(t + 0.001, 1400, 4900, 400))
        rest = time.monotonic()
        while time.monotonic() - rest < 0.3:  # the pen rests: nothing is written for 0.3 s
            src.pump(0.01)
            rec.add(src.drain())
        lift = time.monotonic()
        os.write(w, frame(lift, 1400, 4900, 0, {ev.BTN_TOUCH: 0}))
        deadline = time.monotonic() + 5
        while not rec.strokes and time.monotonic() < deadline:
            src.pump(0.01)
            rec.add(src.drain())
    finally:
        src.stop()
        os.close(w)
        os.close(r)
    from usdretime.devices.samples import HOLD_AFTER, HOLD_PERIOD

    [stroke] = rec.strokes
    resting = [s for s in stroke if t + 0.0015 < s.t < lift]  # after the last report (stamped to the microsecond)
    # sampled where it rests, no sooner than HOLD_AFTER after the last report and then at most once a HOLD_PERIOD (how
    # densely the reader is scheduled is the machine's: `python bench/stamps.py rest` measures it, beside the load)
    assert len(resting) >= 2, f"{len(resting)} samples while the pen rested 0.3 s"
    assert all((s.x, s.y, s.down) == (1400.0, 13500.0 - 4900.0, True) for s in resting)
    assert resting[0].t >= t + 0.001 + HOLD_AFTER - 1e-3
    assert all(b.t - a.t >= HOLD_PERIOD - 1e-3 for a, b in zip(resting, resting[1:]))
    assert all(b.t >= a.t for a, b in zip(stroke, stroke[1:]))
    assert lift - stroke[-1].t <= 0.05  # the take lasts to the lift


def test_a_lift_after_a_quiet_rest_is_the_strokes_last_sample() -> None:
    from usdretime.devices.samples import HOLD_PERIOD, PenSample

    rec = StrokeRecorder()
    down = [PenSample(0.0, 1.0, 1.0, 0.5, True), PenSample(0.01, 2.0, 1.0, 0.6, True)]
    [stroke] = rec.add([*down, PenSample(0.5, 2.0, 1.0, 0.0, False)])
    assert [(s.t, s.x, s.down) for s in stroke] == [(0.0, 1.0, True), (0.01, 2.0, True), (0.5, 2.0, True)]
    [streamed] = rec.add([*down, PenSample(0.01 + HOLD_PERIOD / 2, 2.0, 1.0, 0.0, False)])
    assert len(streamed) == 2  # a streaming device's lift a packet later adds nothing
