"""Bad input gets one line naming the file and the line, column or sample; a closed stream or a reader
that went away never turns a finished write into a failure."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli

R = ("--target", "/World/Ball", "--sketch", "ball.sketch.json")


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "usdretime.cli", *args]


def test_a_400_digit_sample_is_refused_in_one_line(work: Path) -> None:
    doc = json.loads((work / "ball.sketch.json").read_text())
    doc["samples"][3][1] = 10**400
    (work / "big.json").write_text(json.dumps(doc))
    r = run_cli("retime", "ball.usda", "--target", "/World/Ball", "--sketch", "big.json", "-o", "p.usda", cwd=work)
    assert_one_line_error(r, 1, "big.json", "sample 3", "401-digit")
    assert not (work / "p.usda").exists()


def test_a_write_with_stderr_closed_exits_0(work: Path) -> None:
    """`usdretime retime … 2>&-`: the pass and root are written and the command says so by its status."""
    p = subprocess.run(["sh", "-c", 'exec "$@" 2>&-', "sh", *_cli("retime", "ball.usda", *R, "-o", "p.usda")],
                       cwd=work, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, (p.returncode, p.stdout)
    assert (work / "p.usda").is_file() and (work / "ball.retimed.usda").is_file()


def test_a_reader_gone_after_a_complete_write_is_exit_0(work: Path) -> None:
    """stdout a pipe whose reader is gone before anything is printed (`| head -0`): exit 0, files whole."""
    from pxr import Sdf

    rd, wr = os.pipe()
    child = subprocess.Popen(_cli("retime", "ball.usda", *R, "-o", "p.usda"), cwd=work, stdout=wr, stderr=subprocess.PIPE, text=True)
    os.close(wr)
    os.close(rd)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 0, err
    assert err.strip() == "", err
    assert Sdf.Layer.OpenAsAnonymous(str(work / "p.usda")).GetAttributeAtPath("/World/Ball.xformOp:translate")


def test_a_view_nested_50000_deep_is_one_line(work: Path) -> None:
    view = '{"matrix": ' + "[" * 50_000 + "]" * 50_000 + "}"
    r = run_cli("retime", "ball.usda", *R, "-o", "p.usda", "--view", view, cwd=work)
    assert_one_line_error(r, 2, "--view", "nested too deeply")
    assert len(r.err) < 600


def test_a_usda_syntax_error_gives_uses_line_and_column(work: Path) -> None:
    (work / "bad.usda").write_text('#usda 1.0\ndef Xform "World" {\n    double x = 1\n    bad bad bad\n}\n')
    r = run_cli("peaks", "bad.usda", "--target", "/World", cwd=work)
    assert_one_line_error(r, 1, "bad.usda", "line 4, column 5", "expected")


@pytest.mark.parametrize("where", ["prim-name", "doc"])
def test_text_that_is_not_utf8_names_the_file_and_line(work: Path, where: str) -> None:
    """A Latin-1 byte in a prim name or a doc string: exit 1 naming the file and line, not 'an argument'."""
    body = {"prim-name": b'def Xform "W\xffrld" {\n}\n', "doc": b'def Xform "World" (\n    doc = "caf\xe9"\n)\n{\n}\n'}
    (work / "latin1.usda").write_bytes(b"#usda 1.0\n" + body[where])
    r = run_cli("peaks", "latin1.usda", "--target", "/World/Ball", cwd=work)
    assert_one_line_error(r, 1, "latin1.usda", f"line {2 if where == 'prim-name' else 3}", "not utf-8")


def test_a_damaged_usdz_names_the_package_and_line(work: Path) -> None:
    from pxr import Sdf, UsdUtils

    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(work / "ball.usda")), str(work / "ball.usdz"))
    data = (work / "ball.usdz").read_bytes()
    assert data.count(b'def Xform "Ball"') == 1
    (work / "ball.usdz").write_bytes(data.replace(b'def Xform "Ball"', b'def Xform "B\xffll"'))
    r = run_cli("peaks", "ball.usdz", "--target", "/World/Ball", cwd=work)
    assert_one_line_error(r, 1, "ball.usdz[ball.usda]", "line", "not utf-8")


def test_a_key_at_minus_1e184_names_the_file_and_sample(work: Path) -> None:
    text = (work / "ball.usda").read_text().replace("            1: (0, 1.85, 0),", "            -1e184: (0, 1.85, 0),")
    (work / "far.usda").write_text(text)
    r = run_cli("retime", "far.usda", *R, "-o", "p.usda", cwd=work)
    assert_one_line_error(r, 1, "far.usda", "-1e+184", "/World/Ball.xformOp:translate")


def test_a_view_matrix_of_1e308_is_one_line_without_numpy_warnings(work: Path) -> None:
    view = json.dumps({"matrix": [1e308, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]})
    r = run_cli("retime", "ball.usda", *R, "-o", "p.usda", "--view", view, cwd=work)
    assert_one_line_error(r, 2, "view matrix", "1e+308")


def test_group_slash_names_the_pseudo_root(work: Path) -> None:
    r = run_cli("retime", "ball.usda", *R, "-o", "p.usda", "--group", "/", cwd=work)
    assert_one_line_error(r, 2, "pseudo-root")


def test_demo_in_a_deleted_current_folder(tmp_path: Path) -> None:
    gone = tmp_path / "gone"
    gone.mkdir()
    p = subprocess.run(["sh", "-c", 'cd "$1" && rmdir "$1" && shift && exec "$@"', "sh", str(gone), *_cli("demo")],
                       capture_output=True, text=True, timeout=120)
    from support import Run

    assert_one_line_error(Run(p.returncode, p.stdout, p.stderr), 1, "current folder no longer exists")


def test_a_multi_line_usd_warning_is_one_line(capfd) -> None:
    """A real USD diagnostic with a newline in it, written by USD to fd 2 inside the command's capture."""
    from pxr import Tf

    from usdretime.cli.dispatch import _usd_diagnostics

    with _usd_diagnostics(True) as caught:
        Tf.Warn("Could not open asset @./a\nb.usda@ for sublayer\n; skipping.")
    assert caught == ["Could not open asset @./a b.usda@ for sublayer ; skipping."], caught


def test_stamps_too_close_say_the_stroke_is_too_short(tmp_path: Path) -> None:
    """200,000 distinct stamps a nanosecond apart: the one line says the stroke lasts 0.0002 s (check the
    units), not that there is one distinct stamp."""
    rows = "\n".join(f"{i * 1e-9:.12f},{i},0" for i in range(200_000))
    (tmp_path / "ns.csv").write_text("t,x,y\n" + rows + "\n")
    from usdretime.errors import SketchError
    from usdretime.sketch import read_sketch

    with pytest.raises(SketchError, match=r"ns.csv: the stroke lasts 0\.000199\d* s.*units"):
        read_sketch(tmp_path / "ns.csv")


def test_not_a_root_suggests_a_root_beside_the_shot(work: Path) -> None:
    r = run_cli("passes", "ball.usda", cwd=work)
    assert_one_line_error(r, 1, "not a usdretime root", "--root ball.retimed.usda")


def _refused_within_twice_its_size(f: Path, monkeypatch) -> None:
    """``f`` read with MAX_ROWS at 50,000 is refused as too many samples, at a tracemalloc peak under 2.2x its size."""
    import tracemalloc

    from usdretime.errors import SketchError
    from usdretime.sketch import model

    monkeypatch.setattr(model, "MAX_ROWS", 50_000)
    size = f.stat().st_size
    tracemalloc.start()
    try:
        with pytest.raises(SketchError, match="more than a sketch may hold"):
            model.read_sketch(f)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2.2 * size, (peak, size)


def test_a_sketch_with_too_many_samples_is_refused_before_it_is_parsed(tmp_path: Path, monkeypatch) -> None:
    """Counted on its bytes: the refusal costs at most about twice the file's size (tracemalloc's peak), never
    the ~8x a parse would (a 10^7-sample file is refused the same way, by MAX_ROWS)."""
    rows = ",\n".join(f"[{i / 1000:.3f}, {i % 97}, {i % 89}]" for i in range(100_000))
    f = tmp_path / "long.json"
    f.write_text('{"samples": [\n' + rows + "\n]}\n")
    _refused_within_twice_its_size(f, monkeypatch)


def test_a_sketch_written_as_usdretime_writes_it_with_too_many_samples_is_refused_as_it_streams(tmp_path: Path, monkeypatch) -> None:
    """The layout dumps_sketch writes is read a chunk at a time; its rows are counted as they come, so an oversized
    one is refused within about twice the file's size too, with the same words."""
    import numpy as np

    from usdretime.sketch import dumps_sketch, make_sketch

    t = np.arange(100_000) / 1000.0
    f = tmp_path / "long.json"
    f.write_text(dumps_sketch(make_sketch(t, np.sin(t), np.cos(t))))
    _refused_within_twice_its_size(f, monkeypatch)
