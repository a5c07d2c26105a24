"""3D sketches (``--view 3d``): samples with a z column matched against the world path, no projection."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import assert_one_line_error, keyed_prim, new_stage, run_cli

from usdretime.errors import SketchError, UsageError
from usdretime.timing._features import find_features
from usdretime.usd.motion import motion_path
from usdretime.passes.retime import retime
from usdretime.sketch import make_sketch
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.views import resolve_view

OLD = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0])
NEW = np.array([0.0, 6.0, 19.0, 27.0, 41.0, 47.0])
# a wand's path: depth (z) swings as much as height; keys 2 and 4 are z extrema
POS = [(0, 0, 0), (1, 2, 0.5), (2, 0.5, 2.5), (3, 2.2, 1.0), (4, 0.2, -1.0), (5, 1.5, 0.5)]


def _wand(pos=POS):
    st = new_stage(end=60.0)
    keyed_prim(st, "/World/Wand", OLD, pos)
    return st


def _act(st, new=NEW, **kw):
    path = motion_path(st, "/World/Wand")
    xyz = resolve_view(st, "3d").project(path.positions)
    kw.setdefault("wobble", 0.008)
    kw.setdefault("jitter", 0.001)
    return perform(path.times, xyz, timing_from_keys(path.key_times, new), tcps=24.0, lead_in=0.3, lead_out=0.3, **kw)


def test_the_3d_view_keeps_world_positions_and_finds_z_extrema() -> None:
    st = _wand()
    v = resolve_view(st, "3d")
    path = motion_path(st, "/World/Wand")
    assert v.spec() == "3d" and np.allclose(v.project(path.positions), path.positions)
    kinds = {k for f in find_features(v.project(path.positions)) for k in f.kinds}
    assert {"z-max", "z-min", "y-max", "y-min"} <= kinds


def test_a_3d_sketch_keeps_its_z_and_2d_ones_stay_byte_identical() -> None:
    st = _wand()
    sk = _act(st, seed=1)
    assert sk.z is not None and np.ptp(sk.z) > 2.0
    path = motion_path(st, "/World/Wand")
    flat = perform(path.times, resolve_view(st, "front").project(path.positions), timing_from_keys(OLD, NEW), tcps=24.0, wobble=0.01, seed=1)
    assert flat.z is None and flat.columns() == ["t", "x", "y", "pressure", "down"]


@pytest.mark.parametrize(
    "kw, limit",
    [({}, 0.5), ({"tilt_deg": 20.0}, 1.0), ({"scale": 0.3, "offset": (5.0, -2.0)}, 0.5)],
    ids=["plain", "tilted", "scaled"],
)
def test_a_3d_performance_lands_on_the_known_timing(kw, limit) -> None:
    st = _wand()
    tp = retime(st, "/World/Wand", _act(st, seed=2, **kw), view="3d")
    err = float(np.mean(np.abs(tp.new_key_times - NEW)))
    assert err < limit, (tp.new_key_times, tp.timing.reason)
    assert tp.record.view == "3d"


def test_depth_only_motion_is_timed_in_3d_though_no_2d_view_sees_its_peaks() -> None:
    pos = [(0, 0, 0), (0, 0, 2), (0, 0, 0.5), (0, 0, 3), (0, 0, 1), (0, 0, 2.5)]
    pos = [(0.1 * i, 0.0, z) for i, (_, _, z) in enumerate(pos)]  # a little drift across, the swing in depth
    st = _wand(pos)
    tp = retime(st, "/World/Wand", _act(st, seed=3), view="3d")
    assert float(np.mean(np.abs(tp.new_key_times - NEW))) < 0.5, tp.new_key_times
    assert len(tp.correspondence.path) == 6  # start, four z extrema, end


def test_3d_errors_say_what_is_missing() -> None:
    st = _wand()
    sk = _act(st, seed=1)
    flat = make_sketch(sk.t, sk.x, sk.y)
    with pytest.raises(SketchError, match="--view 3d needs a sketch with a z column"):
        retime(st, "/World/Wand", flat, view="3d")
    from pxr import Sdf

    st.GetPrimAtPath("/World/Wand").CreateAttribute("w", Sdf.ValueTypeNames.Float).Set(1.0, 0.0)
    st.GetPrimAtPath("/World/Wand").GetAttribute("w").Set(2.0, 10.0)
    with pytest.raises(UsageError, match="leave out --view"):
        retime(st, "/World/Wand.w", sk, view="3d")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from usdretime.sketch import write_sketch

    d = tmp_path_factory.mktemp("wand")
    st = _wand()
    st.GetRootLayer().Export(str(d / "wand.usda"))
    sk = _act(st, seed=4)
    write_sketch(d / "wand3d.json", sk)
    write_sketch(d / "flat.json", make_sketch(sk.t, sk.x, sk.y))
    return d


@pytest.mark.slow
def test_cli_retimes_from_a_3d_sketch(files) -> None:
    r = run_cli("retime", files / "wand.usda", "--target", "/World/Wand", "--view", "3d", "--sketch", files / "wand3d.json",
                "-o", files / "p.usda", "--json", "--force")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["view"] == "3d"
    assert float(np.mean(np.abs(np.array(doc["new_key_times"]) - NEW))) < 0.5
    r = run_cli("peaks", files / "wand.usda", "--target", "/World/Wand", "--view", "3d", "--sketch", files / "wand3d.json")
    assert r.code == 0 and "z-m" in r.out and "features agree" in r.out, r.out


def test_cli_3d_view_with_a_flat_sketch_is_one_clear_line(files) -> None:
    r = run_cli("retime", files / "wand.usda", "--target", "/World/Wand", "--view", "3d", "--sketch", files / "flat.json",
                "-o", files / "bad.usda", "--force")
    assert_one_line_error(r, 1, "--view 3d needs a sketch with a z column")
