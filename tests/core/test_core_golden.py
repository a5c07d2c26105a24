"""A small golden: a hop shot and its sketch (both in goldens/) give the pass in goldens/, compared as data.

    hop.usda        /Hop/Ball keyed at 0, 6, 12, 18, 24 (up, down, up, down), 24 tcps
    hop.sketch.json the performer's timing: 0, 4, 13, 19, 30
    hop.pass.usda   what `usdretime retime` writes (creation time and shot path set to placeholders)

The pass is compared by structure and by number (``tests/goldens.py``: 1e-9 absolute / 1e-12
relative), so the last bit of floating-point arithmetic on another numpy build or CPU is not a failure.
The tests only compare; `python scripts/update_goldens.py` remakes the pass after an intended change (and
refuses with CI set). The pass is also held to the timing the sketch stands for: its keys within
HOP_TOLERANCE of 0, 4, 13, 19, 30, however it was remade.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from goldens import (
    GOLDENS,
    HOP_INTENDED,
    HOP_PASS,
    HOP_PLACEHOLDERS,
    HOP_TOLERANCE,
    assert_layers_match,
    check_golden,
    hop_key_times,
    layer_differences,
    make_hop_pass,
    open_layer,
)
from pxr import Gf, Sdf
from support import REPO

PASS = HOP_PASS
ATTR = "/Hop/Ball.xformOp:translate"


def test_hop_shot_and_sketch_give_the_golden_pass(tmp_path: Path) -> None:
    check_golden(make_hop_pass(tmp_path), PASS, HOP_PLACEHOLDERS)


@pytest.mark.parametrize("which", ["golden", "made now"])
def test_the_hop_pass_keys_land_within_a_tenth_of_a_frame_of_the_sketchs_timing(which: str, tmp_path: Path) -> None:
    layer = PASS if which == "golden" else make_hop_pass(tmp_path)
    keys = np.array(hop_key_times(layer))
    assert len(keys) == len(HOP_INTENDED), keys
    assert np.max(np.abs(keys - HOP_INTENDED)) <= HOP_TOLERANCE, np.round(keys - HOP_INTENDED, 3)


def _hashes(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_remaking_the_goldens_with_ci_set_exits_1_and_changes_no_file() -> None:
    before = _hashes(GOLDENS)
    p = subprocess.run([sys.executable, str(REPO / "scripts" / "update_goldens.py")], capture_output=True, text=True,
                       env=dict(os.environ, CI="true"), timeout=120)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "refusing" in p.stderr and "CI" in p.stderr
    assert _hashes(GOLDENS) == before


def test_the_goldens_check_mode_finds_the_goldens_as_remade_now() -> None:
    p = subprocess.run([sys.executable, str(REPO / "scripts" / "update_goldens.py"), "--check"], capture_output=True, text=True,
                       env=dict(os.environ, CI="true"), timeout=120)
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert "hop.pass.usda: unchanged" in p.stdout


def _golden_copy() -> Sdf.Layer:
    return open_layer(PASS)


def _nudge_sample_value(layer: Sdf.Layer, d: float) -> str:
    times = sorted(layer.ListTimeSamplesForPath(ATTR))
    t = times[3]
    v = layer.QueryTimeSample(ATTR, t)
    layer.SetTimeSample(ATTR, t, Gf.Vec3d(v[0], v[1] + d, v[2]))
    return f"{ATTR} timeSamples[{t!r}][1]: {v[1] + d!r} != {v[1]!r}"


def _nudge_sample_time(layer: Sdf.Layer, d: float) -> str:
    t = sorted(layer.ListTimeSamplesForPath(ATTR))[1]
    v = layer.QueryTimeSample(ATTR, t)
    layer.EraseTimeSample(ATTR, t)
    layer.SetTimeSample(ATTR, t + d, v)
    return f"{ATTR} timeSamples times[1]: {t + d!r} != {t!r}"


def _nudge_record_knot(layer: Sdf.Layer, d: float) -> str:
    data = dict(layer.customLayerData)
    new = list(data["usdretime"]["warp"]["new"])
    old = new[2]
    new[2] = old + d
    data["usdretime"]["warp"]["new"] = new
    layer.customLayerData = data
    return f"<layer> customLayerData.usdretime.warp.new[2]: {old + d!r} != {old!r}"


def _nudge_record_feature(layer: Sdf.Layer, d: float) -> str:
    data = dict(layer.customLayerData)
    old = data["usdretime"]["features"]["sketch"]["2"]["s"]
    data["usdretime"]["features"]["sketch"]["2"]["s"] = old + d
    layer.customLayerData = data
    return f"<layer> customLayerData.usdretime.features.sketch['2'].s: {old + d!r} != {old!r}"


NUDGES = [_nudge_sample_value, _nudge_sample_time, _nudge_record_knot, _nudge_record_feature]


@pytest.mark.parametrize("nudge", NUDGES, ids=lambda f: f.__name__.removeprefix("_nudge_"))
def test_a_change_of_1e_6_fails_the_golden_and_names_the_path_and_key(nudge) -> None:
    got = _golden_copy()
    line = nudge(got, 1e-6)
    assert layer_differences(got, PASS) == [line]
    with pytest.raises(AssertionError) as e:
        assert_layers_match(got, PASS)
    assert line in str(e.value) and "1 difference(s)" in str(e.value)


@pytest.mark.parametrize("nudge", NUDGES, ids=lambda f: f.__name__.removeprefix("_nudge_"))
def test_a_change_of_1e_13_is_within_the_golden_tolerance(nudge) -> None:
    got = _golden_copy()
    nudge(got, 1e-13)
    assert layer_differences(got, PASS) == []
    assert_layers_match(got, PASS)


def test_structure_and_strings_are_compared_exactly() -> None:
    got = _golden_copy()
    data = dict(got.customLayerData)
    data["usdretime"]["method"] = "dp"
    del data["usdretime"]["threshold"]
    got.customLayerData = data
    ball = got.GetPrimAtPath("/Hop/Ball")
    Sdf.AttributeSpec(ball, "extra", Sdf.ValueTypeNames.Float).default = 1.0
    got.GetAttributeAtPath(ATTR).SetInfo("typeName", "float3")
    got.timeCodesPerSecond = 30
    assert layer_differences(got, PASS) == [
        "<layer> customLayerData.usdretime.method: 'dp' != 'peaks+dp'",
        "<layer> customLayerData.usdretime.threshold: missing (expected 0.04)",
        "<layer> timeCodesPerSecond: 30.0 != 24.0",
        "/Hop/Ball.extra: unexpected attribute",
        f"{ATTR} typeName: 'float3' != 'double3'",
    ]


def test_a_missing_prim_and_children_in_another_order_are_differences() -> None:
    def layer(children: list[str]) -> Sdf.Layer:
        out = Sdf.Layer.CreateAnonymous(".usda")
        hop = Sdf.PrimSpec(out, "Hop", Sdf.SpecifierOver)
        for name in children:
            Sdf.PrimSpec(hop, name, Sdf.SpecifierOver)
        return out

    expected = layer(["Ball", "Cam"])
    assert layer_differences(layer(["Cam", "Ball"]), expected) == ["/Hop children order: ['Cam', 'Ball'] != ['Ball', 'Cam']"]
    assert layer_differences(layer(["Ball"]), expected) == ["/Hop/Cam: expected prim is missing"]
    assert layer_differences(expected, expected) == []
