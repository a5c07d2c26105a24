"""A sketch file as usdretime writes it is read a chunk of samples at a time, and reads exactly as when read whole.

A million-sample take (a 1,000 Hz pen over 17 minutes, or a long take on a fast digitizer) parsed whole held its
text and every sample as Python lists at once; read as written, only its columns stay.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import assert_one_line_error, run_cli

from usdretime.errors import SketchError
from usdretime.shots import build_shot
from usdretime.sketch import make_sketch, read_sketch, write_sketch
from usdretime.sketch.model import STREAM_CHUNK, sketch_from_dict


def _take(n: int, seed: int = 4):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.0005, 0.0015, n))
    return make_sketch(t, np.cumsum(rng.normal(size=n)), np.cumsum(rng.normal(size=n)), pressure=rng.uniform(0, 1, n),
                       down=np.ones(n), view="front", info={"path": {"samples": 22}})


@pytest.mark.parametrize("n", [2, STREAM_CHUNK, STREAM_CHUNK + 1, 3 * STREAM_CHUNK + 17])
def test_a_written_sketch_reads_the_same_a_chunk_at_a_time_as_whole(tmp_path, n: int) -> None:
    sk = _take(n)
    path = write_sketch(tmp_path / "take.json", sk)
    whole = sketch_from_dict(json.loads(path.read_text()), str(path))
    got = read_sketch(path)
    assert len(got) == len(whole) == n and got.view == whole.view and got.info == whole.info
    for name in ("t", "x", "y", "pressure", "down"):
        np.testing.assert_array_equal(getattr(got, name), getattr(whole, name))


def test_a_bad_sample_deep_in_a_written_sketch_is_named_by_its_index(tmp_path) -> None:
    path = write_sketch(tmp_path / "take.json", _take(3 * STREAM_CHUNK))
    lines = path.read_text().split("\n")
    at = 2 * STREAM_CHUNK + 5
    row = json.loads(lines[1 + at].strip().rstrip(","))
    row[1] = "left"
    lines[1 + at] = "  " + json.dumps(row) + ","
    path.write_text("\n".join(lines))
    with pytest.raises(SketchError, match=f"sample {at} has x = 'left', which is not a number"):
        read_sketch(path)
    info = build_shot("ball", tmp_path)
    r = run_cli("retime", str(info.file), "--target", info.target, "--sketch", str(path), "-o", str(tmp_path / "p.usda"))
    assert_one_line_error(r, 1, f"sample {at} has x")
    assert not (tmp_path / "p.usda").exists()


def test_a_written_sketch_edited_out_of_its_layout_is_read_whole(tmp_path) -> None:
    path = write_sketch(tmp_path / "take.json", _take(STREAM_CHUNK + 3))
    doc = json.loads(path.read_text())
    path.write_text(json.dumps(doc, indent=2))  # another layout: read as one document
    got = read_sketch(path)
    np.testing.assert_array_equal(got.t, _take(STREAM_CHUNK + 3).t)
    path.write_text(path.read_text()[:-3])  # cut short: not JSON, said so in one line
    with pytest.raises(SketchError, match="not valid JSON"):
        read_sketch(path)
