"""Property tests for the serial parsers: chunking never matters, garbage never raises or leaves range, round trips hold."""

from __future__ import annotations

from typing import Callable

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from usdretime.devices import summa
from usdretime.devices.isdv4 import Isdv4Parser, Isdv4Query, encode_pen, encode_query
from usdretime.devices.wacom4 import Wacom4Parser, encode_packet

# seeded and bounded, so CI runs the same examples in the same time
CI = settings(derandomize=True, max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

PARSERS: dict[str, Callable[[], object]] = {"isdv4": Isdv4Parser, "wacom4": Wacom4Parser, "summa": summa.SummaParser}
COORD_MAX = {"isdv4": 0xFFFF, "wacom4": 0xFFFF, "summa": summa.MAX_COORD}  # the points' x, y are masked to it

points = st.lists(
    st.tuples(st.integers(0, 0xFFFF), st.integers(0, 0xFFFF), st.integers(0, 255), st.booleans(), st.booleans()),
    min_size=1,
    max_size=40,
)


def _isdv4(x: int, y: int, p: int, tip: bool, prox: bool) -> bytes:
    return encode_pen(x, y, p, tip=tip, proximity=prox)


def _wacom4(x: int, y: int, p: int, tip: bool, prox: bool) -> bytes:
    return encode_packet(x, y, p, tip=tip, proximity=prox)


def _summa(x: int, y: int, p: int, tip: bool, prox: bool) -> bytes:
    return summa.encode_packet(x & summa.MAX_COORD, y & summa.MAX_COORD, tip=tip, proximity=prox)


ENCODERS = {"isdv4": _isdv4, "wacom4": _wacom4, "summa": _summa}


@st.composite
def streams(draw: st.DrawFn, protocol: str) -> bytes:
    """Valid packets with random garbage between some of them."""
    enc = ENCODERS[protocol]
    out = bytearray()
    for pt in draw(points):
        if draw(st.booleans()):
            out += draw(st.binary(max_size=12))
        out += enc(*pt)
    return bytes(out)


def _feed_split(parser: object, data: bytes, cuts: list[int]) -> list:
    got = []
    last = 0
    for c in sorted(set(cuts)) + [len(data)]:
        got += parser.feed(data[last:c])  # type: ignore[attr-defined]
        last = c
    return got


@pytest.mark.parametrize("protocol", sorted(PARSERS))
@CI
@given(data=st.data())
def test_samples_do_not_depend_on_chunking(protocol: str, data: st.DataObject) -> None:
    stream = data.draw(streams(protocol))
    cuts = data.draw(st.lists(st.integers(0, len(stream)), max_size=20))
    whole = PARSERS[protocol]().feed(stream)  # type: ignore[attr-defined]
    assert _feed_split(PARSERS[protocol](), stream, cuts) == whole
    one = PARSERS[protocol]()
    assert [s for b in stream for s in one.feed(bytes([b]))] == whole  # type: ignore[attr-defined]


@pytest.mark.parametrize("protocol", sorted(PARSERS))
@CI
@given(garbage=st.binary(max_size=400), ranged=st.booleans())
def test_garbage_never_raises_or_leaves_the_range(protocol: str, garbage: bytes, ranged: bool) -> None:
    p = PARSERS[protocol]()
    if ranged and protocol == "isdv4":
        p.feed(encode_query(Isdv4Query(21136, 15900, 255, 0, 0, 1)))  # type: ignore[attr-defined]
    elif ranged and protocol == "summa":
        p.expect_config()  # type: ignore[attr-defined]
        p.feed(summa.encode_config(9000, 6000))  # type: ignore[attr-defined]
    elif ranged:
        p.feed(b"~C21136,15900\r")  # type: ignore[attr-defined]
    for s in p.feed(garbage):  # type: ignore[attr-defined]
        assert 0 <= s.x <= p.max_x and 0 <= s.y <= p.max_y  # type: ignore[attr-defined]
        assert 0.0 <= s.pressure <= 1.0 and -1.0 <= s.tilt_x <= 1.0 and -1.0 <= s.tilt_y <= 1.0


@pytest.mark.parametrize("protocol", sorted(PARSERS))
@CI
@given(pts=points)
def test_encoder_decoder_round_trip(protocol: str, pts: list) -> None:
    p = PARSERS[protocol]()
    enc = ENCODERS[protocol]
    got = p.feed(b"".join(enc(*pt) for pt in pts))  # type: ignore[attr-defined]
    assert len(got) == len(pts) and p.skipped == 0  # type: ignore[attr-defined]
    m = COORD_MAX[protocol]
    for s, (x, y, pr, tip, prox) in zip(got, pts):
        assert (s.x, s.y, s.down, s.proximity) == (x & m, m - (y & m), tip, prox)
        if protocol == "isdv4":
            assert s.pressure == pr / 1023
        elif protocol == "summa":
            assert s.pressure == (1.0 if tip else 0.0)  # no pressure in the MM format
        else:
            assert s.pressure == (pr / 255 if prox else 0.0)



@CI
@given(data=st.data())
def test_summa_answers_then_packets_do_not_depend_on_chunking(data: st.DataObject) -> None:
    """The firmware ID, then (asked once it is in) the config answer and a stream: any split, same result."""
    firmware = b"SUMMA MM1812\r"
    rest = summa.encode_config(9000, 6000) + data.draw(streams("summa"))

    def parse(first: list[int], second: list[int]) -> tuple:
        p = summa.SummaParser()
        p.expect_firmware_id()
        assert _feed_split(p, firmware, first) == []
        p.expect_config()  # the reader asks for the config once the ID is in
        return _feed_split(p, rest, second), p.firmware, p.config, p.skipped

    first = data.draw(st.lists(st.integers(0, len(firmware)), max_size=5))
    second = data.draw(st.lists(st.integers(0, len(rest)), max_size=20))
    assert parse(first, second) == parse([], [])

