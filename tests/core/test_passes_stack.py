"""Timing passes as a layer stack, through the real CLI on the built-in walk shot.

Group A is the left foot, group B the right foot (disjoint subtrees of /Walker/Hip)::

    pass 1  A  (left foot, slower)
    pass 2  B  (right foot, faster)
    pass 3  A  again, onto pass 1's result (shadows pass 1 on A)

    root subLayers: [pass 3, pass 2, pass 1, walk.usda]
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from support import assert_one_line_error, perform_on, run_cli

from usdretime import shots
from usdretime.passes import stack
from usdretime.sketch import write_sketch
from usdretime.usd.record import PassRecord, StackPlace

LEFT = "/Walker/Hip/LeftFoot"
RIGHT = "/Walker/Hip/RightFoot"
TRANSLATE = ".xformOp:translate"


def _sketch(root_or_shot: Path, target: str, stretch: float, out: Path, view: str = "side") -> Path:
    """A performance of ``target`` on the composed ``root_or_shot`` with its keys spread by ``stretch``."""
    from pxr import Usd

    from usdretime.usd.motion import motion_path

    stage = Usd.Stage.Open(str(root_or_shot))
    keys = motion_path(stage, target).key_times
    new = keys[0] + (keys - keys[0]) * stretch + 0.02 * (keys - keys[0]) ** 1.5
    write_sketch(out, perform_on(stage, target, view, new, rate=240.0))
    return out


def _samples(layer_or_stage_path: Path, attr: str) -> dict[float, tuple]:
    """Composed time samples of ``attr`` on the stage opened fresh from the file."""
    from pxr import Sdf, Usd

    for layer in (Sdf.Layer.Find(str(layer_or_stage_path)),):
        if layer is not None:
            layer.Reload(force=True)
    stage = Usd.Stage.Open(str(layer_or_stage_path))
    a = stage.GetAttributeAtPath(attr)
    return {t: tuple(a.Get(t)) for t in a.GetTimeSamples()}


def _layer_samples(path: Path, attr: str) -> dict[float, tuple]:
    """The samples a single layer file authors for ``attr`` (no composition)."""
    from pxr import Sdf

    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    return {t: tuple(v) for t, v in layer.GetAttributeAtPath(attr).GetInfo("timeSamples").items()}


def _subs(root: Path) -> list[str]:
    """The root's subLayers as written on disk."""
    from pxr import Sdf

    layer = Sdf.Layer.OpenAsAnonymous(str(root))
    return list(layer.subLayerPaths)


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def three(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The walk shot with three passes made through the CLI: A, B, then A again onto pass 1."""
    d = tmp_path_factory.mktemp("stack")
    info = shots.build_shot("walk", d)
    shot = info.file
    root = d / "walk.root.usda"
    own = {LEFT: _samples(shot, LEFT + TRANSLATE), RIGHT: _samples(shot, RIGHT + TRANSLATE)}
    shot_digest = _digest(shot)
    r = run_cli("retime", shot, "--target", LEFT, "--group", LEFT, "--view", "side",
                "--sketch", _sketch(shot, LEFT, 1.5, d / "a1.json"), "-o", d / "walk.pass-a.usda", "--root", root)
    assert r.code == 0, r.err
    # the right foot's small hip-bob extrema read best from the front
    r = run_cli("retime", root, "--onto", "--target", RIGHT, "--group", RIGHT, "--view", "front",
                "--sketch", _sketch(root, RIGHT, 0.7, d / "b.json", "front"))
    assert r.code == 0, r.err
    after2 = {LEFT: _samples(root, LEFT + TRANSLATE), RIGHT: _samples(root, RIGHT + TRANSLATE)}
    r = run_cli("retime", root, "--onto", "--target", LEFT, "--group", LEFT, "--view", "side",
                "--sketch", _sketch(root, LEFT, 1.25, d / "a2.json"))
    assert r.code == 0, r.err
    return {"dir": d, "shot": shot, "root": root, "own": own, "after2": after2, "shot_digest": shot_digest}


@pytest.mark.slow
def test_onto_names_passes_after_the_root_and_stacks_newest_strongest(three: dict) -> None:
    from pxr import Sdf

    d = three["dir"]
    assert (d / "walk.root.pass-002.usda").exists() and (d / "walk.root.pass-003.usda").exists()
    subs = _subs(three["root"])
    assert subs == ["./walk.root.pass-003.usda", "./walk.root.pass-002.usda", "./walk.pass-a.usda", "./walk.usda"]


@pytest.mark.slow
def test_passes_lists_three_and_says_pass_3_shadows_pass_1_on_group_a(three: dict) -> None:
    r = run_cli("passes", three["root"], "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    ps = {p["number"]: p for p in doc["passes"]}
    assert sorted(ps) == [1, 2, 3]
    assert [p["target"] for p in doc["passes"]] == [LEFT, RIGHT, LEFT]
    assert ps[3]["shadows"] == [{"pass": 1, "groups": [LEFT], "attributes": 1}]
    assert ps[2]["shadows"] == [] and ps[1]["shadowed_by"] == [3]
    assert [p["view"] for p in doc["passes"]] == ["side", "front", "side"]
    assert all(p["method"] and p["moved"] > 0 and p["created"] for p in doc["passes"])
    text = run_cli("passes", three["root"]).out
    assert f"shadows pass 1 on {LEFT}" in text


def test_retiming_the_same_group_twice_composes_the_second_timing_onto_the_first(three: dict) -> None:
    recs = {p.number: PassRecord.read(p.path) for p in stack.load(three["root"]).passes}
    w1, w3 = recs[1].warp, recs[3].warp
    now = _samples(three["root"], LEFT + TRANSLATE)
    own = three["own"][LEFT]
    expected = sorted(float(w3(w1(t))) for t in own)
    np.testing.assert_allclose(sorted(now), expected, atol=1e-9)
    assert list(now.values()) == list(own.values())  # same poses, new times
    assert recs[3].stack == StackPlace(3, (1, 2))


@pytest.mark.slow
def test_mute_3_gives_a_pass_1_timing_exactly_while_b_keeps_pass_2(three: dict) -> None:
    root, d = three["root"], three["dir"]
    pass_digests = {p: _digest(p) for p in d.glob("walk*.pass*.usda")}
    r = run_cli("passes", root, "mute", "3")
    assert r.code == 0 and "muted pass 3" in r.out
    try:
        assert _samples(root, LEFT + TRANSLATE) == _layer_samples(d / "walk.pass-a.usda", LEFT + TRANSLATE)
        assert _samples(root, RIGHT + TRANSLATE) == _layer_samples(d / "walk.root.pass-002.usda", RIGHT + TRANSLATE)
        assert _samples(root, RIGHT + TRANSLATE) == three["after2"][RIGHT]
        # another USD tool, in a fresh process with no usdretime, honours the mute
        code = (
            "import sys; from pxr import Usd; s = Usd.Stage.Open(sys.argv[1]);"
            "print([l.identifier.rsplit('/', 1)[-1] for l in s.GetLayerStack(False)][1:])"
        )
        out = subprocess.run([sys.executable, "-c", code, str(root)], capture_output=True, text=True, check=True).stdout
        assert out.strip() == "['walk.root.pass-002.usda', 'walk.pass-a.usda', 'walk.usda']"
        assert "muted" in run_cli("passes", root).out
        assert run_cli("passes", root, "mute", "3").out.startswith("pass 3 was already muted")
    finally:
        assert run_cli("passes", root, "unmute", "3").code == 0
    assert {p: _digest(p) for p in pass_digests} == pass_digests  # passes are never rewritten


@pytest.mark.slow
def test_mute_2_gives_b_back_the_shots_own_timing_and_unmute_puts_it_back_in_place(three: dict) -> None:
    from pxr import Sdf

    root = three["root"]
    assert run_cli("passes", root, "mute", "2").code == 0
    try:
        assert _samples(root, RIGHT + TRANSLATE) == three["own"][RIGHT]
        assert _samples(root, LEFT + TRANSLATE) != three["own"][LEFT]
    finally:
        assert run_cli("passes", root, "unmute", "2").code == 0
    subs = _subs(root)
    assert subs[1] == "./walk.root.pass-002.usda"


@pytest.mark.slow
def test_bake_reproduces_the_live_stack_over_the_shot(three: dict) -> None:
    from pxr import Sdf, Usd

    d, root = three["dir"], three["root"]
    out = d / "walk.baked.usda"
    r = run_cli("bake", root, "-o", out)
    assert r.code == 0, r.err
    over = Sdf.Layer.CreateNew(str(d / "handoff.usda"))
    over.subLayerPaths = ["./walk.baked.usda", "./walk.usda"]
    over.Save()
    live, handed = Usd.Stage.Open(str(root)), Usd.Stage.Open(over.identifier)
    checked = 0
    for prim in live.Traverse():
        for a in prim.GetAttributes():
            times = a.GetTimeSamples()
            b = handed.GetAttributeAtPath(a.GetPath())
            assert list(b.GetTimeSamples()) == list(times), a.GetPath()
            assert [b.Get(t) for t in times] == [a.Get(t) for t in times]
            checked += len(times)
    assert checked >= 46  # every sample of the walk: hip, both feet
    baked = Sdf.Layer.OpenAsAnonymous(str(out))
    assert (baked.startTimeCode, baked.endTimeCode) == (live.GetStartTimeCode(), live.GetEndTimeCode())
    assert baked.timeCodesPerSecond == 24 and baked.defaultPrim == "Walker"
    flat = d / "walk.flat.usda"
    assert run_cli("bake", root, "-o", flat, "--flatten").code == 0
    fs = Usd.Stage.Open(str(flat))
    assert not fs.GetRootLayer().subLayerPaths
    a = fs.GetAttributeAtPath(LEFT + TRANSLATE)
    assert {t: tuple(a.Get(t)) for t in a.GetTimeSamples()} == _samples(root, LEFT + TRANSLATE)


@pytest.mark.slow
def test_removing_all_passes_gives_the_shots_own_timing_and_keeps_files_unless_delete(three: dict, tmp_path: Path) -> None:
    import shutil

    d = tmp_path / "copy"
    shutil.copytree(three["dir"], d)
    root = d / "walk.root.usda"
    assert run_cli("passes", root, "remove", "3").code == 0
    assert (d / "walk.root.pass-003.usda").exists()
    # a pass names its root relative to itself, so in a copied folder the copy's root owns the copy's passes:
    # --delete takes the copy's file and leaves the original folder's alone
    r = run_cli("passes", root, "remove", "2", "--delete")
    assert r.code == 0, r.err
    assert not (d / "walk.root.pass-002.usda").exists() and (three["dir"] / "walk.root.pass-002.usda").exists()
    assert run_cli("passes", root, "remove", "1").code == 0
    assert (d / "walk.pass-a.usda").exists()
    assert _samples(root, LEFT + TRANSLATE) == three["own"][LEFT]
    assert _samples(root, RIGHT + TRANSLATE) == three["own"][RIGHT]
    r = run_cli("passes", root, "--json")
    assert json.loads(r.out)["passes"] == []
    # numbers are never reused: the next pass is 4
    r = run_cli("retime", root, "--onto", "--target", LEFT, "--group", LEFT, "--view", "side",
                "--sketch", three["dir"] / "a1.json")
    assert r.code == 0, r.err
    assert (d / "walk.root.pass-004.usda").exists()
    assert _digest(three["shot"]) == three["shot_digest"]


def test_stack_api_undo_removes_the_newest_pass(three: dict, tmp_path: Path) -> None:
    import shutil

    d = tmp_path / "undo"
    shutil.copytree(three["dir"], d)
    root = d / "walk.root.usda"
    e = stack.undo(root)
    assert e.number == 3 and e.path.exists()
    st = stack.load(root)
    assert [p.number for p in st.live()] == [1, 2] and st.next_number == 4


@pytest.mark.parametrize(
    "args, code, needles",
    [
        (("passes", "{root}", "mute", "9"), 1, ("no pass 9", "passes: 1-3")),
        (("passes", "{root}", "mute"), 2, ("needs the pass number",)),
        (("passes", "{root}", "list", "2"), 2, ("only goes with",)),
        (("passes", "{root}", "unmute", "2", "--delete"), 2, ("--delete only goes with remove",)),
        (("passes", "{shot}"), 1, ("walk.usda", "not a usdretime root")),
        (("passes", "{dir}/nothing.usda"), 1, ("nothing.usda", "no such root")),
        (("retime", "{root}", "--onto", "--root", "{dir}/x.usda", "--target", LEFT, "--sketch", "{dir}/a1.json"), 2, ("--root has no meaning",)),
        (("retime", "{shot}", "--target", LEFT, "--sketch", "{dir}/a1.json"), 2, ("needs -o PASS",)),
        (("retime", "{shot}", "--onto", "--target", LEFT, "--sketch", "{dir}/a1.json"), 1, ("not a usdretime root",)),
        (("retime", "{root}", "--onto", "-o", "{shot}", "--target", LEFT, "--sketch", "{dir}/a1.json", "--accept-doubtful"), 1,
         ("one of your own layers",)),  # accepted, so what is refused is the output (the sketch is another group's)
        (("bake", "{root}", "-o", "{dir}/walk.pass-a.usda"), 1, ("one of your own layers",)),
    ],
)
@pytest.mark.slow
def test_stack_failures_are_one_clear_line(three: dict, args: tuple, code: int, needles: tuple) -> None:
    fmt = {k: str(three[k]) for k in ("root", "shot", "dir")}
    before = _digest(three["root"])
    r = run_cli(*(a.format(**fmt) for a in args))
    assert_one_line_error(r, code, *needles)
    assert _digest(three["root"]) == before


def test_saving_over_an_existing_pass_with_force_never_opens_the_old_pass(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The old file at a pass's path is replaced by a layer that composes nothing, so what it is made of is not
    asked: opening it read a 960,000-sample .usda pass twice per ``retime --force`` over it (+2.3 s, +135 MiB).
    The shot's own files stay protected, and a root over a pass-to-be stays refused."""
    from usdretime.passes.retime import retime
    from usdretime.sketch import read_sketch
    from usdretime.usd import layers
    from usdretime.usd.stage import open_stage

    info, sketch = shots.build("ball", tmp_path)
    shot, out, root = Path(info.file), tmp_path / "ball.pass.usda", tmp_path / "ball.retimed.usda"
    tp = retime(open_stage(shot), info.target, read_sketch(sketch), view=info.view)
    tp.save(out, root=root, shot=shot)
    opened: list[Path] = []
    real = layers.composed_of
    monkeypatch.setattr(layers, "composed_of", lambda p: opened.append(Path(p).resolve()) or real(p))
    before = out.read_bytes()
    tp.save(out, root=root, shot=shot, force=True)
    assert out.resolve() not in opened and root.resolve() not in opened
    assert shot.resolve() in opened  # the shot is still asked what it is made of
    assert out.read_bytes() == before  # the same pass written again, whole
    from usdretime.errors import UsdRetimeError

    with pytest.raises(UsdRetimeError, match="one of your own layers"):
        tp.save(tmp_path / "other.usda", root=shot, shot=shot, force=True)
