"""The serial path end to end: the simulator on a real pty (or TCP port), real pyserial, ``usdretime record``."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from support import assert_one_line_error, run_cli

from usdretime.devices.simulate import Simulator, device_area
from usdretime.devices.summa import SIMULATED_FIRMWARE as SUMMA_FIRMWARE
from usdretime.sketch import make_sketch, read_sketch, write_sketch


class Sim:
    """A running ``usdretime devices simulate``; ``port`` is its first line of output."""

    def __init__(self, tmp: Path, *args: str) -> None:
        self.log = tmp / f"send-{time.monotonic_ns()}.jsonl"
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "usdretime.cli", "devices", "simulate", "--log", str(self.log), *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stdout is not None
        self.port = self.proc.stdout.readline().strip()
        assert self.port, self.proc.stderr.read() if self.proc.stderr else ""

    def sent(self) -> list[dict]:
        return [json.loads(l) for l in self.log.read_text().splitlines()] if self.log.exists() else []

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)
        for f in (self.proc.stdout, self.proc.stderr):
            if f is not None:
                f.close()


@pytest.fixture
def sim(tmp_path: Path) -> Iterator:
    started: list[Sim] = []

    def start(*args: str) -> Sim:
        s = Sim(tmp_path, *args)
        started.append(s)
        return s

    yield start
    for s in started:
        s.close()


@pytest.fixture
def stroke(tmp_path: Path) -> Path:
    """A known stroke in sketch units (0..1 of the longer side), 120 samples at 100 Hz with a dwell."""
    t = np.arange(120) / 100.0
    x = 0.1 + 0.5 * t
    y = 0.1 + 0.3 * np.sin(2.5 * t) ** 2
    y[60:70] = y[60]  # the pen dwells: equal positions at distinct times
    p = np.linspace(0.2, 0.9, 120)
    path = tmp_path / "stroke.json"
    write_sketch(path, make_sketch(t, x, y, pressure=p))
    return path


def _expected(protocol: str, path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = read_sketch(path)
    max_x, max_y, max_p = device_area(protocol)
    scale = max(max_x, max_y)
    p = np.ones(len(s)) if protocol == "summa" else np.rint(s.pressure * max_p) / max_p  # MM: no pressure
    return np.rint(s.x * scale) / scale, np.rint(s.y * scale) / scale, p


# Seconds a recorded time may stray from the packet's real send (the simulator's log). The reader
# stamps a packet at its read or, at the device's measured rate, a little before it. How many ms a recorded
# time is from its send is bench/stamps.py's, with the load beside it; here the times are checked on the
# simulator's clock by order only, which still catches a wrong clock, epoch or t0, or packets out of order.


def _check_times(rec, sent: list[dict]) -> np.ndarray:
    """Recorded times against the simulator's logged send times: one per packet, increasing, on the sends' clock.

    The reader is judged on what the simulator actually sent and when (``t``), not on the schedule it
    aimed at (``due``): a simulator that lost the CPU sends late, and that is the machine's doing.
    """
    down = [p for p in sent if p["down"]]
    assert len(down) == len(rec)
    assert np.all(np.diff(rec.t) > 0), "recorded times are not strictly increasing"
    sends = np.array([p["t"] for p in down])
    stamps = rec.t + rec.info["t0_monotonic"]
    # packets spread back from a read at the line's fastest period start no earlier than the first send, and
    # every packet was recorded before this check ran
    assert stamps[0] >= sends[0], (stamps[0], sends[0])
    assert stamps.max() <= time.monotonic(), (stamps.max(), time.monotonic())
    return stamps - sends


def _tty_drained(port: str, timeout: float = 20.0) -> None:
    """Wait until the pty holds no byte the recorder has not read (FIONREAD on a second open of its slave).

    The kernel discards unread input when the master closes, and that loss is not the reader's: so the
    simulator is killed only once what it sent has been read. A byte can still be on its way from the
    master into the slave's queue (the tty's flip-buffer worker), so the queue must read empty on
    three polls in a row after the simulator stopped writing.
    """
    import fcntl
    import os
    import struct
    import termios

    fd = os.open(port, os.O_RDONLY | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        deadline, empty = time.monotonic() + timeout, 0
        while empty < 3:
            assert time.monotonic() < deadline, f"the recorder did not read {port} within {timeout} s"
            queued = struct.unpack("i", fcntl.ioctl(fd, termios.FIONREAD, b"\0\0\0\0"))[0]
            empty = empty + 1 if queued == 0 else 0
            time.sleep(0.01)  # the poll's interval, not a wait for the state
    finally:
        os.close(fd)


@pytest.mark.parametrize("protocol", ["isdv4", "wacom4", "summa"])
@pytest.mark.slow
def test_record_captures_the_simulated_stroke_exactly(protocol: str, sim, stroke: Path, tmp_path: Path) -> None:
    s = sim("--protocol", protocol, "--sketch", str(stroke))
    out = tmp_path / "rec.json"
    run = run_cli("record", "--device", f"serial:{s.port},protocol={protocol}", "-o", out)
    assert run.code == 0, run.err
    assert "recorded 120 samples" in run.out and f"protocol {protocol}" in run.out
    rec = read_sketch(out)
    x, y, p = _expected(protocol, stroke)
    assert np.array_equal(rec.x, x) and np.array_equal(rec.y, y)
    assert np.allclose(rec.pressure, p, atol=1e-12)
    assert np.all(rec.down == 1)
    _check_times(rec, s.sent())


@pytest.mark.slow
def test_isdv4_falls_back_to_19200_baud(sim, tmp_path: Path) -> None:
    s = sim("--protocol", "isdv4", "--baud", "19200")
    out = tmp_path / "rec.json"
    run = run_cli("record", "--device", f"serial:{s.port}", "-o", out)
    assert run.code == 0, run.err
    assert "baud 19200" in run.out
    assert read_sketch(out).info["baud"] == 19200


@pytest.mark.slow
def test_given_baud_turns_the_fallback_off(sim, tmp_path: Path) -> None:
    s = sim("--protocol", "isdv4", "--baud", "19200")
    run = run_cli("record", "--device", f"serial:{s.port},baud=38400", "-o", tmp_path / "rec.json")
    assert_one_line_error(run, 1, "no answer", "'*' query", "38400 baud")
    assert "19200" not in run.err
    assert not (tmp_path / "rec.json").exists()


@pytest.mark.parametrize("protocol", ["isdv4", "summa"])
@pytest.mark.slow
def test_killing_the_simulator_mid_stroke_keeps_every_sample(protocol: str, sim, stroke: Path, tmp_path: Path) -> None:
    s = sim("--protocol", protocol, "--sketch", str(stroke), "--hang-after", "50")
    out = tmp_path / "rec.json"
    rec_proc = subprocess.Popen(
        [sys.executable, "-m", "usdretime.cli", "record", "--device", f"serial:{s.port},protocol={protocol}", "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 20
    while sum(1 for p in s.sent() if p["down"]) < 50:  # the simulator hangs after 50 pen-down packets
        assert time.monotonic() < deadline, f"the simulator sent {len(s.sent())} packets in 20 s"
        time.sleep(0.02)  # the poll's interval
    _tty_drained(s.port)  # and the recorder has read them
    s.proc.send_signal(signal.SIGKILL)
    out_text, err = rec_proc.communicate(timeout=20)
    from support import Run

    run = Run(rec_proc.returncode, out_text, err)
    assert_one_line_error(run, 1, "connection lost", "50 samples were written")
    rec = read_sketch(out)
    x, y, _ = _expected(protocol, stroke)
    assert len(rec) == 50
    assert np.array_equal(rec.x, x[:50]) and np.array_equal(rec.y, y[:50])
    _check_times(rec, s.sent())


@pytest.mark.slow
def test_garbage_is_skipped_counted_and_reported(sim, stroke: Path, tmp_path: Path) -> None:
    s = sim("--sketch", str(stroke), "--garbage", "40")
    out = tmp_path / "rec.json"
    run = run_cli("record", "--device", f"serial:{s.port}", "-o", out)
    assert run.code == 0, run.err
    assert "skipped 40 bytes of garbage" in run.err
    rec = read_sketch(out)
    assert len(rec) == 120 and rec.info["skipped_bytes"] == 40


@pytest.mark.slow
def test_socket_url_reaches_a_tcp_simulator(sim, tmp_path: Path) -> None:
    s = sim("--protocol", "wacom4", "--tcp")
    assert s.port.startswith("socket://127.0.0.1:")
    out = tmp_path / "rec.json"
    run = run_cli("record", "--device", f"serial:{s.port},protocol=wacom4", "-o", out)
    assert run.code == 0, run.err
    assert len(read_sketch(out)) == 300  # the synthetic stroke: 1.5 s at 200 Hz


def test_no_such_port_is_one_clear_line(tmp_path: Path) -> None:
    run = run_cli("record", "--device", "serial:/dev/ttyNOPE9", "-o", tmp_path / "r.json")
    assert_one_line_error(run, 1, "/dev/ttyNOPE9", "no such port")


def test_loop_url_echo_is_not_an_answer(tmp_path: Path) -> None:
    run = run_cli("record", "--device", "serial:loop://,baud=38400", "-o", tmp_path / "r.json")
    assert_one_line_error(run, 1, "no answer", "38400")


def test_unknown_protocol_is_a_usage_error(tmp_path: Path) -> None:
    run = run_cli("record", "--device", "serial:/dev/x,protocol=foo", "-o", tmp_path / "r.json")  # a name the output rule takes, so the protocol is what is refused
    assert_one_line_error(run, 2, "foo", "isdv4, wacom4, summa")


@pytest.mark.slow
def test_summa_without_an_answer_is_one_line_naming_the_port_and_speed(sim, tmp_path: Path) -> None:
    s = sim("--protocol", "wacom4")  # 9600 baud but 8N1 and another command set: it never answers
    run = run_cli("record", "--device", f"serial:{s.port},protocol=summa", "-o", tmp_path / "r.json")
    assert_one_line_error(run, 1, s.port, "no answer", "summa", "'z?'", "9600 baud", "8O1")
    assert not (tmp_path / "r.json").exists()
    run = run_cli("record", "--device", "serial:loop://,protocol=summa", "-o", tmp_path / "r.json")  # its own echo
    assert_one_line_error(run, 1, "loop://", "no answer", "9600 baud")


def _summa_answer(parity: str) -> bytes:
    """What the simulated MM tablet answers "z?" with when the host opens its pty with ``parity``."""
    import serial

    device = Simulator("summa", [])
    path = device.open_pty()
    serving = threading.Thread(target=device.run, daemon=True)
    serving.start()
    with serial.Serial(path, 9600, parity=parity, timeout=0.3) as host:
        host.write(b"z?")
        answer = host.read(64)
    serving.join(5)  # the host's close ends the simulator
    return answer


def test_summa_simulator_answers_only_at_odd_parity() -> None:
    assert _summa_answer("O") == SUMMA_FIRMWARE
    assert _summa_answer("N") == b""  # a real tablet would see parity errors, and answer nothing
    assert _summa_answer("E") == b""


def _noisy_summa(firmware: bytes, after_config: bytes) -> tuple[str, threading.Event]:
    """A pty 'tablet' that answers "z?" with ``firmware`` and "a" with a config packet plus ``after_config``."""
    import os
    import pty
    import select

    from usdretime.devices import summa

    master, slave = pty.openpty()
    stop = threading.Event()

    def serve() -> None:
        try:
            while not stop.is_set():
                if not select.select([master], [], [], 0.05)[0]:
                    continue
                got = os.read(master, 256)
                if b"z?" in got:
                    os.write(master, firmware)
                if got.endswith(b"a"):
                    os.write(master, summa.encode_config(9000, 6000) + after_config)
        except OSError:
            pass
        finally:
            os.close(master)

    threading.Thread(target=serve, daemon=True).start()
    return os.ttyname(slave), stop


@pytest.mark.parametrize("firmware, after, needle", [
    (b"SummaSketch 1.0\r", bytes(range(0x80, 0x8A)), "10 more bytes around the config answer"),
    (b"\x85\x01\xfe\x13noise\r", b"", "is not text"),
])
def test_summa_answers_that_are_noise_are_refused_in_one_line(firmware: bytes, after: bytes, needle: str, tmp_path: Path) -> None:
    # any 5 bytes after a header byte make a config packet: a line of noise must not pass for a tablet
    port, stop = _noisy_summa(firmware, after)
    try:
        run = run_cli("record", "--device", f"serial:{port},protocol=summa", "-o", tmp_path / "r.json", "--wait", "2")
    finally:
        stop.set()
    assert_one_line_error(run, 1, port, "not a tablet's", needle, "9600 baud, 8O1")
    assert not (tmp_path / "r.json").exists()
