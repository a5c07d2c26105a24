"""The retime seam takes one typed value per concern (usdretime.passes.options), built once and passed through;
the README's keywords (``match="dp", threshold=..., fit=...``) build the same values."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from support import REPO

from usdretime import shots
from usdretime.passes import retime as retime_mod
from usdretime.passes.options import Acting, Writing, gather
from usdretime.passes.retime import retime
from usdretime.sketch import read_sketch
from usdretime.timing._editing import PeakEdits
from usdretime.timing._engine import MatchOptions
from usdretime.timing._shaping import TimingOptions
from usdretime.usd.stage import open_stage

MAX_PARAMETERS = 8
"""No function in ``usdretime/`` takes more: options travel as values."""


@pytest.fixture(scope="module")
def ball(tmp_path_factory: pytest.TempPathFactory):
    info, sketch = shots.build("ball", tmp_path_factory.mktemp("ball"))
    return open_stage(info.file), info, read_sketch(sketch)


def test_the_readmes_keywords_and_the_option_values_give_the_same_pass(ball) -> None:
    stage, info, sk = ball
    flat = retime(stage, info.target, sk, match="dp", threshold=0.05, fit=True, view="front", group=[info.target], start="auto")
    typed = retime(
        stage, info.target, sk, match=MatchOptions(method="dp", threshold=0.05, fit=True),
        acting=Acting(view="front", start="auto"), writing=Writing(group=[info.target]),
    )
    np.testing.assert_array_equal(flat.new_key_times, typed.new_key_times)
    assert flat.warnings == typed.warnings and flat.group == typed.group and flat.timing.method == "dp"
    assert flat.record is not None and flat.record.threshold == 0.05 and flat.record.fit


def test_a_keyword_given_twice_or_unknown_is_refused_by_name(ball) -> None:
    stage, info, sk = ball
    with pytest.raises(TypeError, match="threshold: given both"):
        retime(stage, info.target, sk, match=MatchOptions(threshold=0.05), threshold=0.1)
    with pytest.raises(TypeError, match="view: given both"):
        retime(stage, info.target, sk, acting=Acting(view="front"), view="side")
    with pytest.raises(TypeError, match="unexpected keyword argument.*: colour"):
        retime(stage, info.target, sk, colour="red")  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="method: given both"):
        gather("dp", keywords={"method": "peaks"})


def test_each_typed_keyword_list_names_exactly_the_fields_of_the_values_it_builds() -> None:
    # the TypedDicts that type the plain keywords are written out beside their dataclasses (a type checker cannot
    # derive one from the other): a field added to one side only would be refused at run time or untyped
    import dataclasses

    from usdretime.passes.options import Keywords
    from usdretime.synth import Performance, PerformanceKeywords, Tapping, TappingKeywords

    def fields(*values: type) -> set[str]:
        return {f.name for v in values for f in dataclasses.fields(v)}

    assert set(Keywords.__annotations__) == fields(MatchOptions, Acting, Writing)
    assert set(PerformanceKeywords.__annotations__) == fields(Performance)
    assert set(TappingKeywords.__annotations__) == fields(Tapping)


def test_shaping_that_does_nothing_is_no_shaping_and_shaping_is_kept_typed_on_the_timing(ball) -> None:
    stage, info, sk = ball
    assert gather(shaping=TimingOptions()).shaping is None
    snapped = retime(stage, info.target, sk, shaping=TimingOptions(snap=1.0))
    assert snapped.timing.shaping == TimingOptions(snap=1.0)
    assert np.allclose(snapped.new_key_times, np.round(snapped.new_key_times))
    assert retime(stage, info.target, sk).timing.shaping is None


def test_the_clis_peak_edits_are_made_on_the_one_prepared_stroke(monkeypatch, tmp_path: Path) -> None:
    from usdretime.cli import main

    info, sketch = shots.build("ball", tmp_path)
    prepared: list[int] = []
    real = retime_mod.prepare_stroke

    def counted(*a, **k):
        prepared.append(1)
        return real(*a, **k)

    monkeypatch.setattr(retime_mod, "prepare_stroke", counted)
    code = main(["retime", str(info.file), "--target", info.target, "--sketch", str(sketch), "--path-peaks=-3",
                 "--sketch-peaks=-3", "-o", str(tmp_path / "pass.usda"), "--quiet"])
    assert code == 0 and len(prepared) == 1  # the edits, the match and the self-check read one stroke
    stage = open_stage(info.file)
    edited = retime(stage, info.target, read_sketch(sketch), edits=PeakEdits(path="-3", sketch="-3"))
    plain = retime(stage, info.target, read_sketch(sketch), match="peaks")
    assert edited.timing.method == "edited" and len(edited.correspondence.path) == len(plain.correspondence.path) - 1


def _parameters(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = node.args
    names = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs] + [p.arg for p in (a.vararg, a.kwarg) if p is not None]
    return len([n for n in names if n not in ("self", "cls")])


def test_no_function_in_the_core_takes_more_than_eight_parameters() -> None:
    files = sorted((REPO / "usdretime").rglob("*.py"))
    assert len(files) > 60  # the scan sees the package, not an empty folder
    too_many = {
        f"{p.relative_to(REPO)}:{node.name}": _parameters(node)
        for p in files
        for node in ast.walk(ast.parse(p.read_text()))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _parameters(node) > MAX_PARAMETERS
    }
    assert too_many == {}
