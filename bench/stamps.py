"""Benchmark: how closely pen samples are stamped to the moment their event was sent, per input path.

The tests check that every sample arrives, in order, within a sanity bound of its send; the
millisecond figures live here, beside the machine's load, because on a loaded machine they measure
the machine as much as the code. Each path is driven for real and every event's send time logged:

- pointer: the devices' GLFW ``PointerSource`` in this process, driven by XTest (tests/devices/xtest_driver.py);
- record:  ``usdretime record --device mouse``, its own window, the same driver;
- viewer:  ``usdretime view --arm`` at 1280×720 on the ball and character shots, the same driver, and on
  the ball behind a ~1M-triangle backdrop (tests/viewer/test_stamps_xvfb.py's heavy shot), whose whole
  frames are printed against the plain ball's and the spec's 4 ms stroke-frame bound;
- serial:  ``usdretime devices simulate`` on a pty (isdv4, wacom4, summa) read by ``usdretime record``;
- rest:    a generic tablet's pen resting (its event stream silent, as the kernel keeps it), read by the devices'
  ``EvdevSource``: each sample of the resting pen against the HOLD_PERIOD it waits for (the test holds only its
  order, place and spacing; how densely a loaded machine schedules the reader is measured here).

The baseline, measured in the same run, is what the machine itself adds: for the X paths the X
server's own lag (a round trip right after each send: no client can learn of an event sooner), for
serial a bare pty read loop's lag (a thread blocked in os.read: the tty's worker and a wake-up). The
simulator's own lateness against its schedule is printed too (it goes on when it falls behind). The ratio
printed is the stamps' p99 error over the baseline's p99. Aims (the spec): pointer and viewer
median ≤ 1 ms and p99 ≤ 4 ms, record and serial max ≤ 2 ms to the send.

    python bench/stamps.py                 # every path; starts Xvfb itself when DISPLAY is unset
    python bench/stamps.py serial pointer  # some of them
"""

from __future__ import annotations

import argparse
import json
import os
import re
import selectors
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from display import private_xvfb  # bench/ is on sys.path when a bench script runs

ROOT = Path(__file__).resolve().parents[1]
DRIVER = ROOT / "tests" / "devices" / "xtest_driver.py"
N, INTERVAL = 300, 0.004  # the tests' stroke: 300 moves 4 ms apart


def _sent(log: Path, wx: int, wy: int) -> list[tuple[float, int, int, float]]:
    """The driver's held events (press and the moves after it) as (send, x, y window pixels, X server lag)."""
    rows = [line.split() for line in log.read_text().splitlines() if line]
    return [(float(t), int(x) - wx, int(y) - wy, float(ts) - float(t)) for kind, t, x, y, ts, _ in rows if kind in ("press", "motion")][1:]


def _drive(x0: int, y0: int, log: Path, n: int = N) -> None:
    subprocess.run([sys.executable, str(DRIVER), str(x0), str(y0), str(n), str(INTERVAL), str(log)], check=True, timeout=120)


def pointer(tmp: Path) -> dict:
    """PointerSource in this process: stamp minus send for every held move."""
    import glfw
    from Xlib import X, display

    from usdretime.devices.pointer import PointerSource

    src = PointerSource(size=(700, 300))
    src.start()
    try:
        d = display.Display()
        win = d.create_resource_object("window", glfw.get_x11_window(src.window))
        while win.get_attributes().map_state != X.IsViewable:
            src.pump(0.01)
        d.close()
        src.pump(0.01)
        wx, wy = glfw.get_window_pos(src.window)
        log = tmp / "pointer.txt"
        driver = subprocess.Popen([sys.executable, str(DRIVER), str(wx + 50), str(wy + 150), str(N), str(INTERVAL), str(log)])
        samples = []
        while driver.poll() is None:
            src.pump(0.05)
            samples += src.drain()
        while not (any(s.down for s in samples) and not samples[-1].down):
            src.pump(0.01)
            samples += src.drain()
        h = src.extent[1]
    finally:
        src.stop()
    by_pos = {(s.x, s.y): s.t for s in samples if s.down}
    held = _sent(log, wx, wy)[1:]  # the moves (the press shares the position before it)
    err = np.array([by_pos[(float(x), h - y)] - t for t, x, y, _ in held])
    return {"err": err, "base": np.array([lag for *_, lag in held])}


def record(tmp: Path) -> dict:
    """``usdretime record --device mouse``: recorded time minus send."""
    from usdretime.sketch import read_sketch

    out, log = tmp / "mouse.json", tmp / "record.txt"
    proc = subprocess.Popen([sys.executable, "-m", "usdretime.cli", "record", "--device", "mouse", "-o", str(out), "--wait", "30",
                             "--pos", "120,90", "--size", "640x360"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    sel = selectors.DefaultSelector()
    sel.register(proc.stderr, selectors.EVENT_READ)
    if not sel.select(60):
        proc.kill()
        raise SystemExit("usdretime record said nothing within 60 s")
    wx, wy = map(int, re.search(r"at (-?\d+),(-?\d+)", proc.stderr.readline().decode()).groups())
    _drive(wx + 40, wy + 200, log)
    proc.communicate(timeout=60)
    sk = read_sketch(out)
    held = _sent(log, wx, wy)
    moved = np.r_[True, np.any(np.diff(sk.xy, axis=0) != 0, axis=1)]  # a sample of the pointer at rest repeats its place
    err = (np.asarray(sk.t) + sk.info["t0_monotonic"])[moved] - np.array([t for t, *_ in held])
    return {"err": err, "base": np.array([lag for *_, lag in held])}


def _events(log: Path) -> list[dict]:
    out = []
    for line in log.read_text().splitlines() if log.exists() else []:
        try:
            out.append(json.loads(line))
        except ValueError:  # a line being written
            break
    return out


def _wait_event(log: Path, event: str, proc: subprocess.Popen, timeout: float) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for e in _events(log):
            if e["event"] == event:
                return e
        if proc.poll() is not None:
            raise SystemExit(f"the viewer exited early ({proc.returncode}): {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.05)  # the poll's interval
    raise SystemExit(f"no {event!r} event from the viewer within {timeout} s")


def _heavy_backdrop(shot_file: Path) -> None:
    """The stamps test's static backdrop behind the shot (its module, imported by path: tests/ is no package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("stamps_test", ROOT / "tests" / "viewer" / "test_stamps_xvfb.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod._add_backdrop(shot_file, mod.HEAVY)


def viewer(tmp: Path, shot: str, backdrop: bool = False) -> dict:
    """``usdretime view --arm`` on a built-in shot: the take's stamps minus the sends, and its whole frames' seconds."""
    from usdretime import shots

    info, _ = shots.build(shot, tmp / shot)
    if backdrop:
        _heavy_backdrop(info.file)
    log, out = tmp / f"{shot}.jsonl", tmp / f"{shot}.pass.usda"
    proc = subprocess.Popen([sys.executable, "-m", "usdretime.cli", "view", str(info.file), "--target", info.target, "--arm",
                             "--save-on-pen-up", str(out), "--pos", "20,30", "--size", "1280x720", "--log", str(log)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        wx, wy = _wait_event(log, "ready", proc, 120)["window_pos"]
        _wait_event(log, "back_buffer", proc, 60)
        sent_log = tmp / f"{shot}.txt"
        _drive(wx + 300, wy + 380, sent_log)
        take = _wait_event(log, "take", proc, 60)
        frames = _wait_event(log, "stroke_frames", proc, 60)
        proc.wait(60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    by_pos: dict = {}
    for t, x, y in take["stroke"]:
        by_pos.setdefault((x, y), t)
    held = _sent(sent_log, wx, wy)
    err = np.array([by_pos[(float(x), float(720 - y))] - t for t, x, y, _ in held])
    return {"err": err, "base": np.array([lag for *_, lag in held]), "whole": np.array(frames["whole_before"])}


def pty_floor(n: int = 300, period: float = 0.005) -> np.ndarray:
    """A bare pty read loop's lag: a thread blocked in ``os.read`` on the slave, packets written to the master.

    What any serial reader on this machine pays at least (the tty's flip-buffer worker and a thread's
    wake-up), measured beside the real reader: arrival minus write, in seconds.
    """
    import threading
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    got: list[float] = []

    def read() -> None:
        from usdretime.devices.samples import realtime_priority

        realtime_priority()  # as the real reader thread asks
        while len(got) < n:
            data = os.read(slave, 4096)
            t = time.monotonic()
            got.extend([t] * (len(data) // 5))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    sent = []
    due = time.monotonic() + 0.05
    for _ in range(n):
        while time.monotonic() < due:
            time.sleep(0.0002)
        os.write(master, b"\x80abcd")
        sent.append(time.monotonic())
        due += period
    reader.join(10)
    os.close(master)
    os.close(slave)
    return np.array(got[:n]) - np.array(sent)


def serial(tmp: Path, protocol: str) -> dict:
    """The simulator on a pty read by ``usdretime record``: recorded time minus the packet's real send."""
    from usdretime.sketch import read_sketch

    log, out = tmp / f"{protocol}.jsonl", tmp / f"{protocol}.json"
    sim = subprocess.Popen([sys.executable, "-m", "usdretime.cli", "devices", "simulate", "--protocol", protocol, "--log", str(log)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = sim.stdout.readline().strip()
        subprocess.run([sys.executable, "-m", "usdretime.cli", "record", "--device", f"serial:{port},protocol={protocol}", "-o", str(out)],
                       check=True, capture_output=True, timeout=120)
    finally:
        sim.kill()
        sim.wait(10)
    down = [json.loads(line) for line in log.read_text().splitlines()]
    down = [p for p in down if p["down"]]
    rec = read_sketch(out)
    err = rec.t + rec.info["t0_monotonic"] - np.array([p["t"] for p in down])
    return {"err": err, "base": pty_floor(), "behind": np.array([p["t"] - p["due"] for p in down])}


def _select_floor(n: int, period: float) -> np.ndarray:
    """How late a bare select() wakes after ``period`` seconds, n times: what the machine adds to any timed wait."""
    import select

    r, w = os.pipe()
    late = []
    try:
        for _ in range(n):
            t0 = time.monotonic()
            select.select([r], [], [], period)
            late.append(time.monotonic() - t0 - period)
    finally:
        os.close(r)
        os.close(w)
    return np.array(late)


def rest(tmp: Path, seconds: float = 1.0) -> dict:
    """A pen put down, moved once, then resting ``seconds`` with nothing on its event stream, and lifted: how late each
    sample of the resting pen comes after the HOLD_PERIOD before it (the first after HOLD_AFTER)."""
    from usdretime.devices import evdev as ev
    from usdretime.devices.evdev import AbsInfo, EvdevSource
    from usdretime.devices.samples import HOLD_AFTER, HOLD_PERIOD, StrokeRecorder

    axes = {ev.ABS_X: AbsInfo(0, 0, 21600), ev.ABS_Y: AbsInfo(0, 0, 13500), ev.ABS_PRESSURE: AbsInfo(0, 0, 2047)}

    def frame(t: float, x: int, p: int, keys: dict[int, int]) -> bytes:
        sec = int(t)
        usec = int(round((t - sec) * 1e6))
        out = b"".join(ev.EVENT.pack(sec, usec, ev.EV_KEY, k, v) for k, v in keys.items())
        out += b"".join(ev.EVENT.pack(sec, usec, ev.EV_ABS, c, v) for c, v in ((ev.ABS_X, x), (ev.ABS_Y, 5000), (ev.ABS_PRESSURE, p)))
        return out + ev.EVENT.pack(sec, usec, ev.EV_SYN, ev.SYN_REPORT, 0)

    r, w = os.pipe()
    src = EvdevSource(f"/dev/fd/{r}", absinfo=axes, monotonic=True)
    src.start()
    rec = StrokeRecorder()
    try:
        t = time.monotonic()
        os.write(w, frame(t, 1000, 300, {ev.BTN_TOOL_PEN: 1, ev.BTN_TOUCH: 1}) + frame(t + 0.001, 1400, 400, {}))
        while time.monotonic() - t < seconds:
            src.pump(0.01)
            rec.add(src.drain())
        os.write(w, frame(time.monotonic(), 1400, 0, {ev.BTN_TOUCH: 0}))
        deadline = time.monotonic() + 5
        while not rec.strokes and time.monotonic() < deadline:
            src.pump(0.01)
            rec.add(src.drain())
    finally:
        src.stop()
        os.close(w)
        os.close(r)
    stamps = np.array([s.t for s in rec.strokes[0]])
    resting = stamps[(stamps > t + 0.0015)][:-1]  # after the last report, before the lift
    waits = np.r_[HOLD_AFTER, np.full(len(resting) - 1, HOLD_PERIOD)]
    return {"err": np.diff(np.r_[t + 0.001, resting]) - waits, "base": _select_floor(len(resting), HOLD_PERIOD)}


def main() -> None:
    paths = ["pointer", "record", "viewer", "serial", "rest"]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("paths", nargs="*", help=f"which of {', '.join(paths)} (default: all)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each path (default 1)")
    a = ap.parse_args()
    chosen = a.paths or paths
    if set(chosen) - set(paths):
        ap.error(f"unknown path {sorted(set(chosen) - set(paths))[0]!r}: choose from {', '.join(paths)}")
    xvfb = private_xvfb() if set(chosen) - {"serial", "rest"} else None
    rows = []
    try:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            runs = []
            for p in chosen:
                if p == "viewer":
                    runs += [(f"viewer {s}", lambda t, s=s: viewer(t, s)) for s in ("ball", "character")]
                    runs.append(("viewer ball+heavy", lambda t: viewer(t, "ball", backdrop=True)))
                elif p == "serial":
                    runs += [(f"serial {q}", lambda t, q=q: serial(t, q)) for q in ("isdv4", "wacom4", "summa")]
                else:
                    runs.append((p, globals()[p]))
            for k in range(a.repeat):
                for name, fn in runs:
                    load = os.getloadavg()[0]
                    sub = tmp / f"{name.replace(' ', '-')}-{k}"
                    sub.mkdir()
                    r = fn(sub)
                    rows.append((name, load, r))
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait(5)
    print(f"stamp error = stamp - send (ms); baseline = the X server's own lag after each send (X paths) "
          f"or a bare pty read loop's lag (serial) or a bare select()'s lateness (rest); ratio = p99 |error| / p99 baseline; cpus {os.cpu_count()}")
    print(f"{'path':<18} {'n':>4} {'load':>5} {'med |err|':>9} {'p99 |err|':>9} {'max |err|':>9} {'base med':>8} {'base p99':>8} {'ratio':>6}")
    for name, load, r in rows:
        e, b = np.abs(r["err"]) * 1e3, np.abs(r["base"]) * 1e3
        ratio = np.percentile(e, 99) / max(np.percentile(b, 99), 1e-3)
        print(f"{name:<18} {len(e):>4} {load:>5.2f} {np.median(e):>9.3f} {np.percentile(e, 99):>9.3f} {e.max():>9.3f} "
              f"{np.median(b):>8.3f} {np.percentile(b, 99):>8.3f} {ratio:>6.2f}"
              + (f"   simulator behind schedule: p99 {np.percentile(r['behind'], 99) * 1e3:.3f} ms" if "behind" in r else ""))
    print("aims: pointer and viewer median <= 1 ms, p99 <= 4 ms; record and serial max <= 2 ms "
          "(load: os.getloadavg() 1-minute average at the start of each run)")
    whole = {name: float(np.median(r["whole"])) * 1e3 for name, _, r in rows if len(r.get("whole", ()))}
    if "viewer ball+heavy" in whole and "viewer ball" in whole:
        heavy, plain = whole["viewer ball+heavy"], whole["viewer ball"]
        print(f"whole frames before the stroke, median: ball {plain:.2f} ms, ball+heavy {heavy:.2f} ms (ratio {heavy / plain:.1f}); "
              f"the heavy shot exercises stroke frames that draw only what is new when its whole frames exceed 4 ms: "
              f"{'yes' if heavy > 4.0 else 'no, this machine draws it faster'}")


if __name__ == "__main__":
    main()
