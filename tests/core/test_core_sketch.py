"""The sketch file format: JSON and CSV, validation with one clear message per problem."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from usdretime.errors import SketchError, WriteError
from usdretime.sketch import make_sketch, read_sketch, write_sketch


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_json_sketch_with_columns_reads_every_column(tmp_path: Path) -> None:
    doc = {"format": "usdretime.sketch", "version": 1, "view": "side", "columns": ["t", "x", "y", "pressure", "down"],
           "samples": [[0, 1, 2, 0.5, 1], [0.1, 2, 3, 0.6, 1], [0.2, 3, 5, 0.7, 0]]}
    s = read_sketch(write(tmp_path, "s.json", json.dumps(doc)))
    assert s.view == "side"
    assert s.t.tolist() == [0, 0.1, 0.2] and s.y.tolist() == [2, 3, 5]
    assert s.pressure.tolist() == [0.5, 0.6, 0.7] and s.down.tolist() == [1, 1, 0]


def test_rows_without_columns_are_t_x_y_or_t_x_y_pressure(tmp_path: Path) -> None:
    three = read_sketch(write(tmp_path, "a.json", json.dumps({"samples": [[0, 0, 0], [1, 1, 1]]})))
    four = read_sketch(write(tmp_path, "b.json", json.dumps({"samples": [[0, 0, 0, 0.2], [1, 1, 1, 0.4]]})))
    assert three.pressure is None and four.pressure.tolist() == [0.2, 0.4]


def test_csv_with_header_reads_like_json(tmp_path: Path) -> None:
    s = read_sketch(write(tmp_path, "s.csv", "t,x,y,pressure\n0,0,0,0.1\n0.5,1,2,0.2\n1,2,0,0.3\n"))
    assert s.x.tolist() == [0, 1, 2] and s.pressure.tolist() == [0.1, 0.2, 0.3]


def test_equal_times_merge_into_one_sample(tmp_path: Path) -> None:
    s = make_sketch([0, 1, 1, 2], [0, 1, 3, 4], [0, 0, 2, 0])
    assert s.t.tolist() == [0, 1, 2]
    assert s.x.tolist() == [0, 2, 4] and s.y.tolist() == [0, 1, 0]


@pytest.mark.parametrize(
    "samples, needle",
    [
        ([[0, 0, 0]], "at least 2"),
        ([[0, 0, 0], [1, 1, 1], [0.5, 2, 2]], "sample 2 goes back in time"),
        ([[0, 0, 0], [1, "a", 1]], "not a number"),
        ([[0, 0, 0], [1, 1]], "[t, x, y]"),
        ([], "no samples"),
        ([[0, 0, 0], [1, 1, 1e400]], "non-finite"),
    ],
)
def test_bad_samples_name_the_sample_and_the_fix(tmp_path: Path, samples: list, needle: str) -> None:
    text = json.dumps({"samples": samples}).replace("Infinity", "1e400")
    with pytest.raises(SketchError) as e:
        read_sketch(write(tmp_path, "bad.json", text))
    assert needle in str(e.value) and "bad.json" in str(e.value)


def test_nan_in_json_is_refused_with_the_file_named(tmp_path: Path) -> None:
    with pytest.raises(SketchError, match="s.json: not valid JSON"):
        read_sketch(write(tmp_path, "s.json", '{"samples": [[0, 0, 0], [1, NaN, 1]]}'))


def test_unknown_column_and_missing_required_column_are_refused(tmp_path: Path) -> None:
    with pytest.raises(SketchError, match="unknown column 'speed'"):
        read_sketch(write(tmp_path, "a.csv", "t,x,y,speed\n0,0,0,1\n1,1,1,1\n"))
    with pytest.raises(SketchError, match="no 'y' column"):
        read_sketch(write(tmp_path, "b.csv", "t,x\n0,0\n1,1\n"))


def test_missing_and_binary_files_get_one_line(tmp_path: Path) -> None:
    with pytest.raises(SketchError, match="no such sketch file"):
        read_sketch(tmp_path / "nope.json")
    p = tmp_path / "bin.json"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(SketchError, match="not a text file"):
        read_sketch(p)


def test_write_then_read_round_trips_json_and_csv(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.001, 0.02, 50))
    s = make_sketch(t, rng.normal(size=50), rng.normal(size=50), pressure=rng.uniform(0, 1, 50), view="top")
    for name in ("s.json", "s.csv"):
        back = read_sketch(write_sketch(tmp_path / name, s))
        assert np.array_equal(back.t, s.t) and np.array_equal(back.x, s.x) and np.array_equal(back.pressure, s.pressure)
    assert read_sketch(tmp_path / "s.json").view == "top"


def test_write_refuses_to_overwrite_without_force(tmp_path: Path) -> None:
    s = make_sketch([0, 1], [0, 1], [0, 1])
    p = write_sketch(tmp_path / "s.json", s)
    with pytest.raises(WriteError, match="already exists"):
        write_sketch(p, s)
    write_sketch(p, s, force=True)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["s.json"]  # no temporary left behind


def test_a_csv_saved_with_a_byte_order_mark_reads_as_utf8(tmp_path: Path) -> None:
    p = tmp_path / "bom.csv"
    p.write_bytes("\ufefft,x,y\n0,0,0\n0.1,1,2\n0.2,2,1\n".encode("utf-8"))
    s = read_sketch(p)
    assert s.t.tolist() == [0, 0.1, 0.2] and s.x.tolist() == [0, 1, 2]


def test_a_stroke_sampled_faster_than_the_rate_limit_is_averaged_down_and_says_so() -> None:
    from usdretime.sketch.model import MAX_RATE

    t = np.linspace(0.0, 2.5, 2_000_000)  # 800,000 samples a second
    s = make_sketch(t=t, x=np.sin(t), y=np.cos(t), source="fast.json")
    assert len(s.t) == int(2.5 * MAX_RATE) + 1
    assert np.all(np.diff(s.t) > 0) and abs(s.t[0] - 0.0) < 1e-3 and abs(s.t[-1] - 2.5) < 1e-3
    # each bin's position is the mean of its samples, at their mean time: still on the curve
    assert np.max(np.abs(s.x - np.sin(s.t))) < 1e-6
    assert s.info["resampled"].startswith("fast.json: 2000000 samples in 2.5 s is more than 2000 a second")


def test_a_stroke_at_an_ordinary_rate_is_kept_sample_for_sample() -> None:
    t = np.arange(0.0, 3.0, 1 / 1000.0)
    s = make_sketch(t=t, x=t, y=t * t)
    assert s.t.tolist() == t.tolist() and "resampled" not in s.info


def test_a_sketch_with_more_samples_than_the_limit_is_refused_in_one_line(monkeypatch) -> None:
    import usdretime.sketch.model as model

    monkeypatch.setattr(model, "MAX_SAMPLES", 1000)
    t = np.arange(0.0, 2.0, 1 / 1000.0)
    with pytest.raises(SketchError, match=r"long.json: 2000 samples is more than a sketch may hold \(1000\)"):
        make_sketch(t=t, x=t, y=t, source="long.json")


def test_a_non_finite_value_is_named_as_a_number(tmp_path: Path) -> None:
    p = write(tmp_path, "big.csv", "t,x,y\n0,0,0\n0.1,1e400,2\n0.2,2,1\n")
    with pytest.raises(SketchError) as e:
        read_sketch(p)
    assert "(inf)" in str(e.value) and "np.float64" not in str(e.value)
