"""The typed records (usdretime.usd.record): a pass's and a root's, to and from customLayerData, checked
field by field; and a root with three passes written by record version 1 (tests/core/data/v1_root)
still lists, mutes, bakes and takes a retime --onto with the values that version gave."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from support import assert_one_line_error, run_cli

from usdretime.passes import stack
from usdretime.timing._warp import TimeWarp
from usdretime.usd.record import (
    PassRecord,
    RecordError,
    StackEntry,
    StackPlace,
    StackRecord,
    from_vt,
    layer_record,
    to_vt,
)

V1 = Path(__file__).parent / "data" / "v1_root"
BALL = "/World/Ball.xformOp:translate"
LAMP = "/World/Lamp.inputs:intensity"


def _record(**changes) -> PassRecord:
    base = dict(
        target="/World/Ball",
        group=("/World/Ball",),
        view={"matrix": [float(i) for i in range(16)]},
        method="peaks+dp",
        warp=TimeWarp(np.array([0.0, 12.0, 24.0]), np.array([0.0, 9.5, 26.0])),
        old_keys=np.array([0.0, 12.0, 24.0]),
        new_keys=np.array([0.0, 9.5, 26.0]),
        moved=2,
        old_range=(0.0, 24.0),
        new_range=(0.0, 26.0),
        created="2026-01-02T03:04:05+00:00",
        shot="shot.usda",
        point=3,
        match_reason="the given correspondence",
        threshold=0.04,
        fit=True,
        features={"method": "dp", "path": [{"index": 0, "kind": "start", "s": 0.0}]},
        sketch={"columns": ["t", "x"], "t": [0.0, 0.5], "x": [1.0, 2.0]},
        prototype_sources=("/Prototypes/Tree",),
        options={"key_range": [12.0, 36.0], "messages": ["a note"]},
        stack=StackPlace(4, (1, 3)),
    )
    base.update(changes)
    return PassRecord(**base)


def _through_layer(data: dict) -> dict:
    """``data`` written into a real layer's customLayerData, exported as text, read back."""
    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous("record.usda")
    layer.customLayerData = {"usdretime": to_vt(data), "other": "kept"}
    back = Sdf.Layer.CreateAnonymous("back.usda")
    back.ImportFromString(layer.ExportToString())
    assert back.customLayerData["other"] == "kept"
    return layer_record(back)


def _same(a: PassRecord, b: PassRecord) -> None:
    for name in ("target", "group", "view", "method", "moved", "old_range", "new_range", "created", "shot", "point",
                 "match_reason", "threshold", "fit", "prototype_sources", "stack", "version"):
        assert getattr(a, name) == getattr(b, name), name
    for name in ("old_keys", "new_keys"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.warp.old, b.warp.old)
    np.testing.assert_array_equal(a.warp.new, b.warp.new)
    assert dict(a.features) == dict(b.features) and dict(a.sketch) == dict(b.sketch) and a.options == b.options


def test_a_pass_record_round_trips_through_a_layers_custom_data() -> None:
    rec = _record()
    _same(PassRecord.from_data(_through_layer(rec.to_data()), "p.usda"), rec)


def test_a_pass_record_without_its_optional_fields_round_trips_and_writes_none_of_them() -> None:
    rec = _record(point=None, prototype_sources=(), options=None, stack=None, view="front")
    data = _through_layer(rec.to_data())
    assert not {"point", "prototype_sources", "options", "stack"} & set(data)
    _same(PassRecord.from_data(data, "p.usda"), rec)


def test_a_stack_record_round_trips_through_a_layers_custom_data(tmp_path: Path) -> None:
    rec = StackRecord((StackEntry(1, "./r.pass-001.usda", True), StackEntry(3, "./r.pass-003.usda")), 5, (1.0, 48.0))
    back = StackRecord.from_data(_through_layer(rec.to_data()), tmp_path / "r.usda")
    assert back == rec


def test_an_empty_stack_record_round_trips(tmp_path: Path) -> None:
    rec = StackRecord((), 1, (0.0, 24.0))
    assert StackRecord.from_data(_through_layer(rec.to_data()), tmp_path / "r.usda") == rec


@pytest.mark.parametrize(
    "field, damage",
    [
        ("target", lambda d: d.update(target=7)),
        ("group", lambda d: d.update(group=["/A", 3])),
        ("view", lambda d: d.update(view={"exec": "rm"})),
        ("view.matrix", lambda d: d.update(view={"matrix": [1.0, 2.0]})),
        ("keys.old", lambda d: d["keys"].update(old="many")),
        ("keys.new", lambda d: d["keys"].update(new=[1.0])),
        ("keys.moved", lambda d: d["keys"].update(moved=True)),
        ("range.new", lambda d: d["range"].update(new=[1.0, float("inf")])),
        ("range.old", lambda d: d.pop("range")),
        ("warp", lambda d: d["warp"].update(new=[3.0, 2.0, 1.0])),
        ("warp.old", lambda d: d["warp"].pop("old")),
        ("created", lambda d: d.update(created=12)),
        ("fit", lambda d: d.update(fit="yes")),
        ("point", lambda d: d.update(point=-1)),
        ("stack.number", lambda d: d["stack"].update(number="2")),
        ("stack.onto", lambda d: d["stack"].update(onto="all")),
        ("threshold", lambda d: d.update(threshold="0.1")),
        ("version", lambda d: d.update(version="1")),
    ],
)
def test_a_damaged_pass_record_is_refused_in_one_line_naming_the_file_and_the_field(field: str, damage) -> None:
    data = _record().to_data()
    data = json.loads(json.dumps(from_vt(_through_layer(data))))  # plain, mutable
    damage(data)
    with pytest.raises(RecordError) as e:
        PassRecord.from_data(data, "shots/p.pass-002.usda")
    msg = str(e.value)
    assert msg.startswith("shots/p.pass-002.usda: ") and f"field '{field}'" in msg and "\n" not in msg, msg


def test_a_pass_record_from_a_newer_version_is_refused_not_misread() -> None:
    data = _record().to_data()
    data["version"] = 2
    with pytest.raises(RecordError, match=r"p.usda: its pass record is version 2, newer than this usdretime reads \(1\)"):
        PassRecord.from_data(data, "p.usda")


def test_a_layer_without_the_stack_record_is_not_a_root(tmp_path: Path) -> None:
    """A layer stacking a real pass over a shot, but without the root's record, is refused, not read as a root."""
    from pxr import Sdf

    d = tmp_path / "v1"
    shutil.copytree(V1, d)
    plain = Sdf.Layer.CreateNew(str(d / "plain.usda"))
    plain.subLayerPaths = ["./root.pass-002.usda", "./shot.usda"]
    plain.Save()
    with pytest.raises(RecordError, match="plain.usda is not a usdretime root: it carries no usdretime stack record"):
        stack.load(d / "plain.usda")
    assert not stack.is_root(d / "plain.usda")
    r = run_cli("passes", d / "plain.usda")
    assert_one_line_error(r, 1, "plain.usda is not a usdretime root", "--root plain.retimed.usda")


def test_a_pass_listed_with_a_damaged_record_shows_question_marks_and_why(tmp_path: Path) -> None:
    from pxr import Sdf

    d = tmp_path / "v1"
    shutil.copytree(V1, d)
    layer = Sdf.Layer.FindOrOpen(str(d / "root.pass-003.usda"))
    data = layer_record(layer)
    data["keys"]["moved"] = "\x1b[2Jlots"
    layer.customLayerData = {"usdretime": to_vt(data)}
    layer.Save()
    r = run_cli("passes", d / "root.usda", "--json")
    assert r.code == 0, r.err
    p3 = json.loads(r.out)["passes"][2]
    assert p3["target"] == "?" and p3["group"] == ["?"] and "field 'keys.moved'" in p3["problem"]
    assert "\x1b" not in r.out



def test_a_pass_whose_samples_are_damaged_is_listed_with_why_and_the_rest_of_the_stack(tmp_path: Path) -> None:
    """The record is layer metadata and is read alone (a 960,000-sample .usda pass: 0.67 s whole, 0.02 s so);
    the samples after it may still be cut short: the listing names that pass and goes on, exit 0."""
    d = tmp_path / "v1"
    shutil.copytree(V1, d)
    f = d / "root.pass-003.usda"
    text = f.read_text()
    cut = text.rindex("timeSamples")  # inside the last attribute's samples, well after the header
    f.write_text(text[: cut + 20])
    r = run_cli("passes", d / "root.usda", "--json")
    assert r.code == 0, r.err
    passes = json.loads(r.out)["passes"]
    assert [p["number"] for p in passes] == [1, 2, 3]
    p3 = passes[2]
    assert p3["target"] != "?" and "the layer cannot be read" in p3["problem"] and "re-export it" in p3["problem"]
    assert not passes[0].get("problem") and not passes[1].get("problem")


def test_a_pass_file_with_no_record_is_listed_as_damaged_not_blank(tmp_path: Path) -> None:
    from pxr import Sdf

    d = tmp_path / "v1"
    shutil.copytree(V1, d)
    Sdf.Layer.CreateAnonymous("x.usda").Export(str(d / "root.pass-002.usda"))  # another file put in its place
    r = run_cli("passes", d / "root.usda", "--json")
    assert r.code == 0, r.err
    p2 = json.loads(r.out)["passes"][1]
    assert p2["target"] == "?" and "holds no usdretime pass record" in p2["problem"]


def test_a_record_read_alone_is_the_record_of_the_whole_layer(tmp_path: Path) -> None:
    from pxr import Sdf

    from usdretime.usd.record import file_record

    d = tmp_path / "v1"
    shutil.copytree(V1, d)
    for f in sorted(d.glob("root.pass-*.usda")):
        whole = layer_record(Sdf.Layer.OpenAsAnonymous(str(f)))
        assert whole is not None and file_record(f) == whole and file_record(f, fresh=True) == whole


# ---------------------------------------------------------------- a root written by record version 1


@pytest.fixture
def v1(tmp_path: Path) -> Path:
    d = tmp_path / "v1"
    shutil.copytree(V1, d, ignore=shutil.ignore_patterns("*.py", "expected.json"))
    return d


@pytest.fixture(scope="module")
def expected() -> dict:
    return json.loads((V1 / "expected.json").read_text())


def _values(root: Path, times: list[float]) -> dict[str, list]:
    from pxr import Usd

    stage = Usd.Stage.Open(str(root))
    out = {}
    for attr in (BALL, LAMP):
        a = stage.GetAttributeAtPath(attr)
        out[attr] = [list(a.Get(t)) if hasattr(a.Get(t), "__len__") else float(a.Get(t)) for t in times]
    return out


def test_a_version_1_root_lists_as_it_did(v1: Path, expected: dict) -> None:
    r = run_cli("passes", v1 / "root.usda", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["shot"] == expected["shot"]
    for got, want in zip(doc["passes"], expected["passes"], strict=True):
        for key in ("old_range", "new_range"):
            assert got.pop(key) == pytest.approx(want.pop(key), abs=1e-9)
        assert got == want
    assert [p.number for p in stack.load(v1 / "root.usda").live()] == [2, 3]
    recs = [PassRecord.read(p.path) for p in stack.load(v1 / "root.usda").passes]
    assert [r.target for r in recs] == ["/World/Ball", "/World/Ball", LAMP]
    assert recs[1].options["key_range"] == [8.0, 36.0] and recs[1].options["blend"] == 3.0
    assert recs[2].view == "value" and recs[2].stack == StackPlace(3, (1, 2))


def test_a_version_1_root_composes_mutes_and_unmutes_to_the_same_values(v1: Path, expected: dict) -> None:
    times = expected["sample_times"]
    np.testing.assert_allclose(np.hstack([np.ravel(v) for v in _values(v1 / "root.usda", times).values()]),
                               np.hstack([np.ravel(v) for v in expected["composed"].values()]), atol=1e-9)
    before = (v1 / "root.usda").read_text()
    r = run_cli("passes", v1 / "root.usda", "mute", "3")
    assert r.code == 0 and "muted pass 3" in r.out, r.err
    lamp = _values(v1 / "root.usda", times)[LAMP]
    assert lamp != pytest.approx(expected["composed"][LAMP], abs=1e-6)  # the lamp's pass is out
    r = run_cli("passes", v1 / "root.usda", "unmute", "3")
    assert r.code == 0 and "unmuted pass 3" in r.out, r.err
    np.testing.assert_allclose(_values(v1 / "root.usda", times)[LAMP], expected["composed"][LAMP], atol=1e-9)
    assert (v1 / "root.usda").read_text() == before  # the same root, written by the new record code


def test_a_version_1_root_bakes_to_the_same_samples(v1: Path, expected: dict) -> None:
    from pxr import Usd

    r = run_cli("bake", v1 / "root.usda", "-o", v1 / "baked.usda", "--quiet")
    assert r.code == 0, r.err
    baked = Usd.Stage.Open(str(v1 / "baked.usda"))
    baked.GetRootLayer().subLayerPaths.append(str(v1 / "shot.usda"))
    for attr, want in expected["baked"].items():
        a = baked.GetAttributeAtPath(attr)
        got = {str(t): (list(a.Get(t)) if hasattr(a.Get(t), "__len__") else float(a.Get(t))) for t in a.GetTimeSamples()}
        assert list(got) == list(want), attr
        np.testing.assert_allclose(np.ravel(list(got.values())), np.ravel(list(want.values())), atol=1e-9)


def test_a_version_1_root_takes_a_retime_onto_it_with_the_same_key_times(v1: Path, expected: dict) -> None:
    """The old root is read as it was (the keys --onto starts from are the ones the old code composed), and the new
    pass is exactly what today's timing engine makes of the composed root (the engine itself changed since v1 was
    written: the accuracy work times the stroke's start and end by a fitted model, so the old new-times are history)."""
    from pxr import Usd

    from usdretime.passes.retime import retime
    from usdretime.sketch import read_sketch

    composed = Usd.Stage.Open(str(v1 / "root.usda"))
    today = retime(composed, "/World/Ball", read_sketch(v1 / "ball1.json"))
    del composed
    r = run_cli("retime", v1 / "root.usda", "--onto", "--target", "/World/Ball", "--sketch", v1 / "ball1.json", "--quiet", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    np.testing.assert_allclose(doc["old_key_times"], expected["onto_old_key_times"], atol=1e-9)
    np.testing.assert_allclose(doc["new_key_times"], today.new_key_times, atol=1e-9)
    st = stack.load(v1 / "root.usda")
    assert [p.number for p in st.passes] == [1, 2, 3, 4] and st.next_number == 5
    assert PassRecord.read(st.get(4).path).stack == StackPlace(4, (2, 3))
