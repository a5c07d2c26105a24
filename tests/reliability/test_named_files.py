"""Every file a shot names is the user's, composed or not: `--force` never overwrites one (an unselected
variant's asset, a layer USD cannot parse, a missing sublayer the output would fill, the sketch itself),
and none that is a FIFO is ever opened, however the default resolver finds it (a package, an
expression variable, the search path)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli

from reliability.common import hashes

R = ("--target", "/World/Ball", "--sketch", "ball.sketch.json")
HANG = 30  # seconds: a command that opens a FIFO blocks forever; one that refuses it answers in one or two


def _shot(work: Path, head: str = "", body: str = "", subs: str = "") -> None:
    (work / "shot.usda").write_text(f"#usda 1.0\n(\n{head}\n    subLayers = [{subs}@./ball.usda@]\n)\n{body}\n")


def _refused_unchanged(work: Path, argv, *needles: str, env: dict | None = None) -> None:
    before = hashes(work)
    r = run_cli(*argv, cwd=work, timeout=HANG, env=env)
    assert_one_line_error(r, 1, *needles)
    assert hashes(work) == before


VARIANTS = '''
def Xform "Set" (
    variants = { string look = "a" }
    prepend variantSets = "look"
)
{
    variantSet "look" = {
        "a" { }
        "b" ( prepend references = @./asset_b.usda@ ) { }
    }
}
'''


def test_force_never_overwrites_an_unselected_variants_asset(work: Path) -> None:
    (work / "asset_b.usda").write_text('#usda 1.0\ndef Xform "B" {}\n')
    _shot(work, body=VARIANTS)
    _refused_unchanged(work, ["retime", "shot.usda", *R, "-o", "asset_b.usda", "--force"], "asset_b.usda", "your own layers")
    _refused_unchanged(work, ["retime", "shot.usda", *R, "-o", "p.usda", "--root", "asset_b.usda", "--force"], "asset_b.usda", "your own layers")


def test_force_never_overwrites_a_layer_usd_cannot_parse(work: Path) -> None:
    (work / "broken.usda").write_text("#usda 1.0\ndef Xform 'W' { this is not usd\n")
    _shot(work, subs="@./broken.usda@, ")
    _refused_unchanged(work, ["retime", "shot.usda", *R, "-o", "p.usda", "--root", "broken.usda", "--force"], "broken.usda", "your own layers")


def test_force_never_overwrites_the_sketch(work: Path) -> None:
    """The sketch reader takes any extension: a sketch named take.usda is still the sketch."""
    os.rename(work / "ball.sketch.json", work / "take.usda")
    argv = ["retime", "ball.usda", "--target", "/World/Ball", "--sketch", "take.usda", "-o", "take.usda", "--force"]
    _refused_unchanged(work, argv, "take.usda", "your own")
    r = run_cli("retime", "ball.usda", "--target", "/World/Ball", "--sketch", "take.usda", "-o", "r.pass-001.usda", "--root", "r.usda", cwd=work)
    assert r.code == 0, r.err
    _refused_unchanged(work, ["retime", "r.usda", "--onto", "--target", "/World/Ball", "--sketch", "take.usda", "-o", "take.usda", "--force"],
                       "take.usda", "your own")


def test_the_output_never_becomes_the_shots_missing_sublayer(work: Path) -> None:
    """A shot sublayering a missing ./future.usda: `-o future.usda` would make the pass part of the shot."""
    _shot(work, subs="@./future.usda@, ")
    _refused_unchanged(work, ["retime", "shot.usda", *R, "-o", "future.usda"], "future.usda", "your own layers")
    assert not (work / "future.usda").exists()


def _fifo_cases(work: Path) -> dict[str, tuple[dict | None, str]]:
    os.mkfifo(work / "pkg.usdz")
    os.mkfifo(work / "sub.usda")
    (work / "search").mkdir()
    os.mkfifo(work / "search" / "searched.usda")
    return {
        "package": (None, "pkg.usdz"),
        "expression": (None, "sub.usda"),
        "search-path": ({"PXR_AR_DEFAULT_SEARCH_PATH": str(work / "search")}, "searched.usda"),
    }


@pytest.mark.parametrize("case", ["package", "expression", "search-path"])
@pytest.mark.parametrize("cmd", ["peaks", "retime"])
def test_a_fifo_named_any_way_the_resolver_finds_it_is_never_opened(work: Path, case: str, cmd: str) -> None:
    env, name = _fifo_cases(work)[case]
    if case == "package":
        _shot(work, body='def Xform "Prop" (\n    prepend references = @./pkg.usdz[inner.usda]@\n)\n{\n}\n')
    elif case == "expression":
        _shot(work, head='    expressionVariables = {\n        string NAME = "sub"\n    }', subs='@`"./${NAME}.usda"`@, ')
    else:
        _shot(work, subs="@searched.usda@, ")
    argv = ["peaks", "shot.usda", "--target", "/World/Ball"] if cmd == "peaks" else ["retime", "shot.usda", *R, "-o", "p.usda"]
    _refused_unchanged(work, argv, name, "not a regular file", env=env)


CLIPPED = '''
def Xform "World"
{
    def Xform "Ball" (
        clips = {
            dictionary default = {
                double2[] active = [(1, 0)]
                asset[] assetPaths = [@./clip.usda@]
                string primPath = "/World/Ball"
                double2[] times = [(1, 1), (127, 127)]
            }
        }
    )
    {
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
}
'''


def test_a_missing_value_clip_is_named(work: Path) -> None:
    """A target animated only by a clip whose file is missing: the one line names the clip, not '0 key(s)'."""
    (work / "clipped.usda").write_text("#usda 1.0\n" + CLIPPED)
    _refused_unchanged(work, ["peaks", "clipped.usda", "--target", "/World/Ball"], "clip.usda", "does not exist")
