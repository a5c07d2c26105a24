"""Bad input, explored by hypothesis: sketches, USD shots and prim paths, serial streams.

Every case either works or fails with exit status 1 or 2 and one line on stderr (fd 2, so USD's
own C++ diagnostics count too) with no traceback, and writes nothing. Seeded (``derandomize``) and
bounded (``USDRETIME_FUZZ_EXAMPLES``, 60 in CI); ``scripts/reliability.py`` runs the long budget.
Cases hypothesis found are kept below as ``@example``s.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from support import Run

from reliability.common import FUZZ

FUZZ_SETTINGS = settings(
    derandomize=True,
    max_examples=FUZZ,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
)
_n = itertools.count()
COUNTS: dict[str, int] = {}


def _count(name: str) -> None:
    COUNTS[name] = COUNTS.get(name, 0) + 1


def cli_inproc(capfd, *argv: object) -> Run:
    """``usdretime ARGV`` in this process (fast enough for hypothesis), capturing fds 1 and 2."""
    from usdretime import cli

    capfd.readouterr()
    try:
        code = cli.main([str(a) for a in argv])
    except SystemExit as e:  # argparse's usage errors
        code = e.code if isinstance(e.code, int) else 2
    out, err = capfd.readouterr()
    return Run(int(code), out, err)


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def assert_clean_outcome(run: Run, before: dict[str, bytes], folder: Path, *, written: tuple[str, ...] = ()) -> str:
    """Works (exit 0), or one line with exit 1/2 and nothing written; returns 'ok' or the error line."""
    assert "Traceback" not in run.err, run.err
    if run.code == 0:
        return "ok"
    assert run.code in (1, 2), (run.code, run.err)
    lines = [l for l in run.err.splitlines() if l.strip()]
    assert len(lines) == 1, run.err
    assert lines[0].startswith("usdretime"), lines[0]
    after = _snapshot(folder)
    assert after == before, sorted(set(after) ^ set(before))
    return lines[0]


@pytest.fixture(scope="module")
def ball(tmp_path_factory):
    from usdretime import shots

    d = tmp_path_factory.mktemp("ball")
    info, sketch = shots.build("ball", d)
    return info, sketch


# ---------------------------------------------------------------------------------------- sketches

NUM = st.one_of(
    st.floats(),  # NaN and inf included
    st.floats(allow_nan=False, allow_infinity=False, min_value=-1e3, max_value=1e3),
    st.integers(-(2**70), 2**70),
)
CELL = st.one_of(NUM, st.text(max_size=5), st.none(), st.booleans(), st.lists(st.integers(), max_size=2))
COLUMNS = st.lists(st.sampled_from(["t", "x", "y", "pressure", "down", "z", "T", " x ", "q", ""]), max_size=6)


@st.composite
def sketch_docs(draw) -> object:
    """JSON sketch documents: right, nearly right, and wrong in every field."""
    kind = draw(st.sampled_from(["random", "rows", "decreasing", "one", "still", "huge", "dict"]))
    n = draw(st.integers(0, 40))
    if kind == "random":
        rows = draw(st.lists(st.lists(CELL, max_size=6), max_size=20))
    else:
        t = np.cumsum(draw(st.lists(st.floats(0, 0.1), min_size=n, max_size=n))) if n else np.zeros(0)
        x = np.array(draw(st.lists(st.floats(-2, 2), min_size=n, max_size=n)))
        y = np.array(draw(st.lists(st.floats(-2, 2), min_size=n, max_size=n)))
        if kind == "decreasing" and n > 2:
            t[n // 2] = t[n // 2 - 1] - 0.5
        if kind == "one":
            t, x, y = t[:1], x[:1], y[:1]
        if kind == "still":
            x[:] = 0.3
            y[:] = 0.7
        if kind == "huge":
            x = x * 1e300
        rows = np.column_stack([t, x, y]).tolist() if len(t) else []
    if kind == "dict":
        return draw(st.dictionaries(st.text(max_size=8), CELL, max_size=4))
    doc: dict = {"samples": rows}
    if draw(st.booleans()):
        doc["format"] = draw(st.sampled_from(["usdretime.sketch", "other", 3]))
    if draw(st.booleans()):
        doc["version"] = draw(st.sampled_from([1, 2, "1", None]))
    if draw(st.booleans()):
        doc["columns"] = draw(st.one_of(COLUMNS, CELL))
    if draw(st.booleans()):
        doc["view"] = draw(st.one_of(st.sampled_from(["front", "side", "/World/Cam", "../../etc"]), CELL,
                                     st.fixed_dictionaries({"matrix": st.lists(NUM, max_size=17)})))
    return doc if draw(st.booleans()) else rows


def _sketch_bytes(draw, doc: object) -> bytes:
    text = json.dumps(doc, allow_nan=True)
    if draw(st.booleans()):
        text = text[: draw(st.integers(0, len(text)))]  # truncated
    return text.encode()


@st.composite
def sketch_files(draw) -> tuple[str, bytes]:
    how = draw(st.sampled_from(["json", "json", "csv", "bytes"]))
    if how == "json":
        return ".json", _sketch_bytes(draw, draw(sketch_docs()))
    if how == "csv":
        header = ",".join(draw(COLUMNS))
        rows = draw(st.lists(st.lists(st.one_of(NUM.map(repr), st.sampled_from(["", "nan", "inf", "-", "1e999", "x"])), max_size=5), max_size=15))
        text = header + "\n" + "\n".join(",".join(map(str, r)) for r in rows)
        if draw(st.booleans()):
            text = text[: draw(st.integers(0, len(text)))]
        return ".csv", text.encode()
    return draw(st.sampled_from([".json", ".csv", ".txt"])), draw(st.binary(max_size=200))


def _check_sketch(s) -> None:
    assert len(s) >= 2
    assert np.all(np.diff(s.t) > 0)
    for c in s.columns():
        assert np.all(np.isfinite(getattr(s, c)))


@FUZZ_SETTINGS
@given(f=sketch_files())
@example(f=(".json", b'{"samples": [[0, 0, 0], [1, NaN, 0]]}'))
@example(f=(".json", b'{"samples": [[0, 0, 0], [1, 1, 1]], "columns": ["t", "x", "x"]}'))
@example(f=(".csv", b"t,x,y\n0,0,0\n-1,1,1\n"))
@example(f=(".json", b"[" * 100000))
@example(f=(".json", b'{"samples": [[0, 1e999, 0], [1, 0, 0]]}'))
@pytest.mark.slow
def test_sketch_reader_returns_a_valid_sketch_or_one_clear_error(tmp_path_factory, f) -> None:
    from usdretime.errors import SketchError
    from usdretime.sketch import read_sketch

    d = tmp_path_factory.mktemp("sk", numbered=True)
    p = d / f"s{next(_n)}{f[0]}"
    p.write_bytes(f[1])
    _count("sketch-reader")
    try:
        s = read_sketch(p)
    except SketchError as e:
        msg = str(e)
        assert "\n" not in msg and str(p) in msg
        return
    _check_sketch(s)


@FUZZ_SETTINGS
@given(f=sketch_files())
@example(f=(".json", json.dumps({"samples": [[i * 0.1, 0.3, 0.7] for i in range(30)]}).encode()))  # zero-length stroke
@example(f=(".json", json.dumps({"samples": [[0, 0, 0]]}).encode()))  # one sample
@example(f=(".json", json.dumps({"samples": [[0, 0, 0], [1e-300, 1, 1]]}).encode()))
@example(f=(".json", json.dumps({"samples": [[0, 0, 0], [1e12, 1, 1], [2e12, 2, 0]]}).encode()))
@example(f=(".json", b"[[0.0, 0.0, 0.0], [5.768488257934583e-46, 0.0, 0.0], [5.768488264410879e-46, 0.0, 0.0], [0.0625, 0.0, 1.0]]"))  # found at 500
def test_retime_on_any_sketch_works_or_says_one_line(ball, capfd, tmp_path_factory, f) -> None:
    info, _ = ball
    d = tmp_path_factory.mktemp("rs", numbered=True)
    p = d / f"s{f[0]}"
    p.write_bytes(f[1])
    before = _snapshot(d)
    run = cli_inproc(capfd, "retime", info.file, "--target", info.target, "--sketch", p, "-o", d / "out.usda", "--quiet")
    _count("retime-sketch:" + ("ok" if run.code == 0 else "refused"))
    assert_clean_outcome(run, before, d)


def test_huge_sketch_file_is_refused_without_reading_it(tmp_path: Path, capfd) -> None:
    from usdretime.sketch import MAX_BYTES

    p = tmp_path / "huge.json"
    with open(p, "wb") as f:
        f.truncate(MAX_BYTES + 1)  # sparse: no disk used
    run = cli_inproc(capfd, "retime", tmp_path / "none.usda", "--target", "/A", "--sketch", p, "-o", tmp_path / "o.usda")
    assert run.code == 1 and "too large for a sketch" in run.err and len(run.err.strip().splitlines()) == 1


# --------------------------------------------------------------------------------------- USD shots

TIMES = st.one_of(
    st.lists(st.floats(-100, 100, allow_nan=False), min_size=0, max_size=6),
    st.lists(st.sampled_from([math.nan, math.inf, -math.inf, 1e9, 3e9, 1e15, 1e300, -1e12, 0.0, 1.0]), min_size=1, max_size=5),
)
VALUE = st.one_of(st.floats(-10, 10), st.sampled_from([math.nan, math.inf, 1e308, -0.0]))


def _f(v: float) -> str:
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


@st.composite
def usda_shots(draw) -> tuple[str, str]:
    """A usda text (a keyed prim with its times, values, type and stage metadata) and the target to name."""
    sane = draw(st.integers(0, 2)) == 0  # a third are nearly right: one thing wrong at most
    tcps = 24 if sane else draw(st.sampled_from([24, 24, 0, -24, 1e-300, 1e300, "nan"]))
    typ = draw(st.sampled_from(["Xform", "Sphere"] if sane else ["Xform", "Sphere", "Scope", "Material", "", "Shader"]))
    if sane:
        times = sorted(set(draw(st.lists(st.floats(-1e3, 1e10, allow_nan=False), min_size=2, max_size=8))))
        value = st.floats(-10, 10, allow_nan=False)
    else:
        times, value = draw(TIMES), VALUE
    rows = ", ".join(f"{_f(t)}: ({_f(draw(value))}, {_f(draw(value))}, 0)" for t in times)
    op = "translate" if sane else draw(st.sampled_from(["translate", "translate:x", "none"]))
    attr = ""
    if op == "translate":
        attr = f"double3 xformOp:translate.timeSamples = {{ {rows} }}\n        uniform token[] xformOpOrder = [\"xformOp:translate\"]"
    elif op == "translate:x":
        attr = f"double3 xformOp:translate:x.timeSamples = {{ {rows} }}\n        uniform token[] xformOpOrder = [\"xformOp:translate\"]"
    parent_anim = draw(st.booleans())
    text = (
        f"#usda 1.0\n(\n    timeCodesPerSecond = {tcps}\n    startTimeCode = 0\n    endTimeCode = 100\n)\n"
        f"def Xform \"World\"\n{{\n"
        + ("    double3 xformOp:translate.timeSamples = { 0: (0,0,0) }\n    uniform token[] xformOpOrder = [\"xformOp:translate\"]\n" if parent_anim else "")
        + f"    def {typ} \"Ball\"\n    {{\n        {attr}\n    }}\n"
        f"    def Xform \"Still\" {{}}\n}}\n"
    )
    target = "/World/Ball" if sane else draw(st.one_of(
        st.sampled_from(["/World/Ball", "/World/Ball", "/World/Still", "/World", "/Nope", "World/Ball", "/World/Ball.xformOp:translate", "/World/Ba ll", "//", ""]),
        st.text(max_size=12),
    ))
    if not sane and draw(st.integers(0, 4)) == 0:
        text = text[: draw(st.integers(0, len(text)))]
    return text, target


@FUZZ_SETTINGS
@given(shot=usda_shots(), group=st.sampled_from([None, "/World/Still", "/World/Ball", "/Nope", "bad path"]))
@example(shot=("#usda 1.0\n(\n timeCodesPerSecond = 0\n)\ndef Xform \"World\" {}\n", "/World"), group=None)
@example(shot=("this is not usd at all\n", "/World/Ball"), group=None)
@example(shot=("", "/World/Ball"), group=None)
def test_retime_on_any_usda_works_or_says_one_line(ball, capfd, tmp_path_factory, shot, group) -> None:
    _, sketch = ball
    d = tmp_path_factory.mktemp("us", numbered=True)
    p = d / "shot.usda"
    p.write_text(shot[0])
    before = _snapshot(d)
    argv = ["retime", p, "--target", shot[1], "--sketch", sketch, "-o", d / "out.usda", "--quiet"]
    if group:
        argv += ["--group", group]
    run = cli_inproc(capfd, *argv)
    _count("retime-usda:" + ("ok" if run.code == 0 else "refused"))
    assert_clean_outcome(run, before, d)


@pytest.fixture(scope="module")
def usdc_bytes(ball, tmp_path_factory) -> bytes:
    from pxr import Sdf

    info, _ = ball
    out = tmp_path_factory.mktemp("usdc") / "ball.usdc"
    Sdf.Layer.FindOrOpen(str(info.file)).Export(str(out))
    return out.read_bytes()


@FUZZ_SETTINGS
@given(data=st.data())
@pytest.mark.slow
def test_truncated_or_corrupt_usdc_says_one_line(ball, usdc_bytes, capfd, tmp_path_factory, data) -> None:
    info, sketch = ball
    b = bytearray(usdc_bytes)
    how = data.draw(st.sampled_from(["cut", "flip", "cut+flip"]))
    if "flip" in how:
        for _ in range(data.draw(st.integers(1, 8))):
            i = data.draw(st.integers(0, len(b) - 1))
            b[i] = data.draw(st.integers(0, 255))
    if "cut" in how:
        b = b[: data.draw(st.integers(0, len(b) - 1))]
    d = tmp_path_factory.mktemp("uc", numbered=True)
    p = d / "shot.usdc"
    p.write_bytes(bytes(b))
    before = _snapshot(d)
    run = cli_inproc(capfd, "retime", p, "--target", info.target, "--sketch", sketch, "-o", d / "out.usda", "--quiet")
    _count("retime-usdc:" + ("ok" if run.code == 0 else "refused"))
    assert_clean_outcome(run, before, d)


@FUZZ_SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_a_shot_acted_from_its_own_path_is_written_with_every_key_in_its_place_or_refused_in_one_line(capfd, tmp_path_factory, seed) -> None:
    # shots the tool can match (tests/random_shots.py), so the fuzz reaches the writing path as often as the refusals
    from pxr import Usd

    from random_shots import TARGET, build
    from usdretime.sketch import write_sketch

    d = tmp_path_factory.mktemp("rk", numbered=True)
    take = build(seed, d)
    write_sketch(d / "take.json", take.sketch)
    before = _snapshot(d)
    run = cli_inproc(capfd, "retime", take.file, "--target", TARGET, "--sketch", d / "take.json", "-o", d / "out.usda", "--quiet")
    _count("random-shots:" + ("ok" if run.code == 0 else "refused"))
    if assert_clean_outcome(run, before, d) != "ok":
        return
    stages = Usd.Stage.Open(str(take.file)), Usd.Stage.Open(str(d / "shot.retimed.usda"))
    shot, kept = (stage.GetAttributeAtPath(TARGET + ".xformOp:translate") for stage in stages)
    old, new = shot.GetTimeSamples(), kept.GetTimeSamples()
    assert len(new) == len(old) and all(b > a for a, b in zip(new, new[1:])), (old, new)
    assert [kept.Get(t) for t in new] == [shot.Get(t) for t in old]  # the timing changed, never a place


@pytest.mark.parametrize(
    "case, make, needle",
    [
        ("missing", lambda d: d / "nope.usda", "no such usd file"),
        ("text named usda", lambda d: (d / "t.usda").write_text("hello, I am a text file\n") and d / "t.usda", "not a readable usd file"),
        ("folder", lambda d: d, "not a file"),
        ("wrong suffix", lambda d: (d / "t.txt").write_text("#usda 1.0\n") and d / "t.txt", "not a usd file extension"),
    ],
)
def test_named_usd_inputs(ball, capfd, tmp_path: Path, case, make, needle) -> None:
    _, sketch = ball
    p = make(tmp_path)
    before = _snapshot(tmp_path)
    run = cli_inproc(capfd, "retime", p, "--target", "/World/Ball", "--sketch", sketch, "-o", tmp_path / "o.usda")
    line = assert_clean_outcome(run, before, tmp_path)
    assert needle in line.lower(), line


# ------------------------------------------------------------------------------------------ serial


@FUZZ_SETTINGS
@given(protocol=st.sampled_from(["isdv4", "wacom4", "summa"]), junk=st.binary(max_size=400), cuts=st.lists(st.integers(0, 400), max_size=10))
def test_parsers_take_any_bytes_cut_anywhere(protocol, junk, cuts) -> None:
    """Random bytes (valid packets among them, cut anywhere): never an exception, never a non-finite sample."""
    from usdretime.devices import isdv4, summa, wacom4

    parser = {"isdv4": isdv4.Isdv4Parser, "wacom4": wacom4.Wacom4Parser, "summa": summa.SummaParser}[protocol]()
    packet = {"isdv4": lambda: isdv4.encode_pen(100, 200, 50, tip=True, proximity=True),
              "wacom4": lambda: wacom4.encode_packet(100, 200, 50, tip=True, proximity=True),
              "summa": lambda: summa.encode_packet(100, 200, tip=True)}[protocol]()
    data = bytes(junk[: len(junk) // 2]) + packet + bytes(junk[len(junk) // 2:])
    got = []
    last = 0
    for c in sorted(set(min(c, len(data)) for c in cuts)) + [len(data)]:
        got += parser.feed(data[last:c], t=float(c))
        last = c
    _count("serial-bytes")
    for s in got:
        assert all(math.isfinite(v) for v in (s.x, s.y, s.pressure))


@FUZZ_SETTINGS
@given(answer=st.binary(min_size=0, max_size=40))
def test_garbage_answers_to_the_model_query_never_raise(answer) -> None:
    from usdretime.devices.isdv4 import Isdv4Parser
    from usdretime.devices.wacom4 import Wacom4Parser, model_from_response

    _count("serial-answers")
    model_from_response(b"~#" + answer)
    w = Wacom4Parser()
    w.feed(b"~#" + answer + b"\r")
    w.flush_response()
    p = Isdv4Parser()
    p.feed(bytes([0xC0]) + answer[:10].ljust(10, b"\x00"))  # a query reply full of garbage
    for s in p.feed(bytes([0xA1, 1, 2, 3, 4, 5, 6, 7, 8])):
        assert math.isfinite(s.x) and math.isfinite(s.y)
    from usdretime.devices.summa import SummaParser, encode_packet

    m = SummaParser()
    m.expect_firmware_id()
    m.feed(answer + b"\r")
    m.expect_config()
    m.feed(answer)  # a config answer of garbage: whatever it sets, pen packets stay in range
    for s in m.feed(encode_packet(100, 200, tip=True)):
        assert math.isfinite(s.x) and math.isfinite(s.y) and 0 <= s.x <= m.max_x and 0 <= s.y <= m.max_y


@pytest.mark.slow
def test_a_device_that_answers_with_garbage_is_one_line(tmp_path: Path) -> None:
    """`record` against a pty whose 'device' answers every query with random bytes."""
    import pty
    import random
    import select

    from support import run_cli

    master, slave = pty.openpty()
    port = os.ttyname(slave)
    stop = threading.Event()
    rng = random.Random(7)

    def device() -> None:
        while not stop.is_set():
            r, _, _ = select.select([master], [], [], 0.05)
            if r:
                try:
                    os.read(master, 256)
                    os.write(master, bytes(rng.randrange(256) for _ in range(64)))
                except OSError:
                    return

    th = threading.Thread(target=device, daemon=True)
    th.start()
    try:
        for proto in ("isdv4", "wacom4", "summa"):
            out = tmp_path / f"{proto}.json"
            run = run_cli("record", "--device", f"serial:{port},protocol={proto}", "-o", out, "--wait", "2", timeout=120)
            assert run.code == 1, run
            lines = [l for l in run.err.splitlines() if l.strip()]
            assert len(lines) == 1 and "Traceback" not in run.err, run.err
            assert port in lines[0], lines[0]
            assert not out.exists()
    finally:
        stop.set()
        th.join(2)
        os.close(master)
        os.close(slave)


COUNTED = {
    "test_sketch_reader_returns_a_valid_sketch_or_one_clear_error": "sketch-reader",
    "test_retime_on_any_sketch_works_or_says_one_line": "retime-sketch",
    "test_retime_on_any_usda_works_or_says_one_line": "retime-usda",
    "test_truncated_or_corrupt_usdc_says_one_line": "retime-usdc",
    "test_parsers_take_any_bytes_cut_anywhere": "serial-bytes",
    "test_garbage_answers_to_the_model_query_never_raise": "serial-answers",
    "test_a_shot_acted_from_its_own_path_is_written_with_every_key_in_its_place_or_refused_in_one_line": "random-shots",
}
"""Each counting fuzz test and the name it counts its cases under (``_count``; "name:ok" and "name:refused" add up)."""


def test_zz_every_fuzz_test_that_ran_tried_its_whole_budget(request, record) -> None:
    """Each fuzz test run in this session tried at least FUZZ cases (its explicit examples come on top); kept for the report."""
    record("fuzz", budget=FUZZ, counts=dict(sorted(COUNTS.items())))
    ran = {item.originalname for item in request.session.items if item.path == Path(__file__)}
    tried = {name: sum(n for k, n in COUNTS.items() if k.split(":")[0] == counted) for name, counted in COUNTED.items() if name in ran}
    short = {name: n for name, n in tried.items() if n < FUZZ}
    assert not short, f"fuzz tests that tried fewer than {FUZZ} cases: {short}"
    if "random-shots" in {COUNTED[name] for name in ran if name in COUNTED}:  # the writing path is really reached
        assert COUNTS.get("random-shots:ok", 0) >= 0.8 * FUZZ, COUNTS
