"""The serial protocols' registry and their sans-IO handshakes: bytes in, bytes out, decisions as values.

A handshake is run here without a port: its ``Send`` steps go to the protocol's own simulated device
(the sans-IO half the simulator serves), whose answers come back on the next ``Receive``. The same
handshakes are run over real pyserial and a pty in test_serial_pty.py.
"""

from __future__ import annotations

import argparse
import threading
from pathlib import Path
from typing import Callable

import pytest

from usdretime.devices import protocols, summa
from usdretime.devices.protocols import PLAY, QUIET, Discard, Pause, ReadWaiting, Receive, Refused, Send


class Converse:
    """Carry out a handshake's steps against ``answer(sent) -> bytes``; the log of what happened, and the decision."""

    def __init__(self, name: str, answer: Callable[[bytes], list[bytes | str]], *, baud: int = 9600) -> None:
        self.protocol = protocols.get(name)
        self.parser = self.protocol.parser()
        self.sent: list[bytes] = []
        self.events: list[str] = []  # PLAY / QUIET as the device saw its commands
        self.steps: list[object] = []
        pending = bytearray()  # what the device answered and the host has not read
        steps = self.protocol.handshake(self.parser, baud=baud, settle=0.25)
        reply: bytes | None = None
        try:
            while True:
                step = steps.send(reply)
                self.steps.append(step)
                reply = None
                if isinstance(step, Send):
                    self.sent.append(step.data)
                    for a in answer(step.data):
                        if isinstance(a, bytes):
                            pending += a
                        else:
                            self.events.append(a)
                elif isinstance(step, Discard):
                    pending.clear()
                elif isinstance(step, (Receive, ReadWaiting)):
                    reply = bytes(pending) if pending or isinstance(step, ReadWaiting) else None  # None: the time ran out
                    pending.clear()
        except StopIteration as done:
            self.outcome = done.value


def simulated(name: str) -> Callable[[bytes], list[bytes | str]]:
    return protocols.get(name).device().receive


def silent(sent: bytes) -> list[bytes | str]:
    return []


@pytest.mark.parametrize("name", protocols.names())
def test_each_handshake_against_its_simulated_device_answers_and_starts_the_stream(name: str) -> None:
    c = Converse(name, simulated(name))
    assert c.outcome is True
    assert c.events[-1] == PLAY and PLAY not in c.events[:-1]  # started once, at the end
    max_x, max_y, _ = protocols.get(name).device.area
    assert (c.parser.max_x, c.parser.max_y) == (max_x, max_y)  # the ranges come from the device's answers


def test_what_each_device_said_is_its_info() -> None:
    assert protocols.get("isdv4").info(Converse("isdv4", simulated("isdv4")).parser) == {"max_pressure": 1023, "firmware": 0x20C}
    assert protocols.get("wacom4").info(Converse("wacom4", simulated("wacom4")).parser) == {
        "model": "Wacom Digitizer II", "rom": "1.4", "max_pressure": 255}
    assert protocols.get("summa").info(Converse("summa", simulated("summa")).parser) == {
        "firmware": "usdretime simulated MM 1812", "resolution_lpi": 500}


def test_isdv4_handshake_stops_settles_asks_and_starts() -> None:
    c = Converse("isdv4", simulated("isdv4"))
    assert c.steps == [Send(b"0", flush=True), Pause(0.25), Discard(), Send(b"*"), Receive(new=True), Send(b"1")]
    assert c.events == [QUIET, PLAY]


def test_an_answer_cut_in_two_reads_is_waited_for_within_the_same_time() -> None:
    reply = protocols.get("isdv4").device().receive(b"*")[0]
    assert isinstance(reply, bytes)
    halves = iter([reply[:4], reply[4:]])
    p = protocols.get("isdv4")
    parser = p.parser()
    steps = p.handshake(parser, baud=38400, settle=0.0)
    step = steps.send(None)
    got = []
    while not isinstance(step, Receive):
        step = steps.send(None)
    while isinstance(step, Receive):
        got.append(step.new)
        step = steps.send(next(halves))
    assert got == [True, False]  # the second read goes on waiting for the same answer
    assert step == Send(b"1") and parser.query is not None and parser.max_x == 26312


@pytest.mark.parametrize("name", protocols.names())
def test_a_silent_device_is_no_answer_and_is_never_started(name: str) -> None:
    c = Converse(name, silent)
    assert c.outcome is False
    device = protocols.get(name).device()  # what the protocol's own device makes of everything the host sent
    assert c.sent and PLAY not in [a for sent in c.sent for a in device.receive(sent)]


def test_wacom4_penpartner_model_without_cr_is_taken_when_its_time_runs_out() -> None:
    def penpartner(sent: bytes) -> list[bytes | str]:
        return [b"~#CT-0045R,V1.3"] if sent == b"~#" else []  # no "\r"; no answer to "~R" or "~C"

    c = Converse("wacom4", penpartner)
    assert c.outcome is True
    assert c.parser.model is not None and c.parser.model.name == "Wacom PenPartner"
    assert c.sent[-1].endswith(b"ST\r")


def test_summa_noise_around_the_config_is_refused_with_the_speed_as_a_value() -> None:
    def noisy(sent: bytes) -> list[bytes | str]:
        if sent == b"z?":
            return [b"SummaSketch 1.0\r"]
        if sent.endswith(b"a"):
            return [summa.encode_config(9000, 6000) + bytes(range(0x80, 0x8A))]
        return []

    c = Converse("summa", noisy, baud=9600)
    assert isinstance(c.outcome, Refused)
    assert "10 more bytes around the config answer" in c.outcome.reason and "9600 baud, 8O1" in c.outcome.reason
    assert ReadWaiting() in c.steps  # the late bytes were looked for, not waited for
    device = summa.SimulatedSumma()
    assert PLAY not in [a for sent in c.sent for a in device.receive(sent)]  # never put in stream mode


# -- a protocol added by one registry line -------------------------------------------------------------
EXTRA = '''
from dataclasses import replace
from usdretime.devices import isdv4

PROTOCOL = replace(isdv4.PROTOCOL, name="isdv4slow", bauds=(19200,))
'''


@pytest.fixture
def extra_protocol(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A protocol module outside the package, listed in the registry by one line: ISDV4 at 19200 only."""
    (tmp_path / "extra_protocol_isdv4slow.py").write_text(EXTRA)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(protocols.REGISTRY, "isdv4slow", "extra_protocol_isdv4slow")
    return "isdv4slow"


def test_a_registered_protocol_is_offered_by_the_cli_the_factory_and_the_simulator(extra_protocol: str) -> None:
    from usdretime.devices import cli
    from usdretime.devices.factory import open_device
    from usdretime.devices.record import record_stroke
    from usdretime.devices.simulate import Simulator, stroke_points, with_hover

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    cli.register(sub)
    assert parser.parse_args(["devices", "simulate", "--protocol", extra_protocol]).protocol == extra_protocol
    device_help = next(a.help for a in sub.choices["record"]._actions if "--device" in a.option_strings)
    assert f"protocol=isdv4|wacom4|summa|{extra_protocol}" in str(device_help)

    device = Simulator(extra_protocol, with_hover(stroke_points(extra_protocol, None)))
    port = device.open_pty()
    serving = threading.Thread(target=device.run, daemon=True)
    serving.start()
    source = open_device(f"serial:{port},protocol={extra_protocol}")
    source.start()
    try:
        rec = record_stroke(source, wait=20, longest=20)
    finally:
        source.stop()
    serving.join(5)
    assert source.info["protocol"] == extra_protocol and source.info["baud"] == 19200
    assert len(rec.stroke) == 300 and rec.lost is None  # the synthetic stroke: 1.5 s at 200 Hz, every tip-down packet
