"""Matchers are values the engine, the self-check, the shaping and the CLI ask (usdretime.timing._matchers): adding
one is one module and one registry line, and nothing else compares matcher names."""

from __future__ import annotations

import ast

import numpy as np
import pytest
from support import REPO

from usdretime import shots
from usdretime.passes.retime import retime
from usdretime.sketch import read_sketch
from usdretime.timing import _matchers as matchers
from usdretime.timing._matchers import MATCHERS, METHODS, Matcher, matcher
from usdretime.usd.stage import open_stage

ENDS = Matcher("ends", "the keys spaced by arclength between the sketch's ends", "core.matcher_example:match_by_ends")


@pytest.fixture
def with_ends(monkeypatch: pytest.MonkeyPatch) -> None:
    """The registry line, as a user adding the example matcher would write it into MATCHERS."""
    import usdretime.timing as surface

    monkeypatch.setattr(matchers, "MATCHERS", (*MATCHERS, ENDS))
    monkeypatch.setattr(matchers, "METHODS", (*METHODS, "ends"))
    monkeypatch.setattr(surface, "METHODS", (*METHODS, "ends"))  # as the public surface gives it


def test_a_matcher_added_by_one_module_and_one_registry_line_is_offered_timed_and_checked(with_ends, tmp_path, capsys) -> None:
    from usdretime.cli import main

    info, sketch = shots.build("ball", tmp_path)
    stage = open_stage(info.file)
    tp = retime(stage, info.target, read_sketch(sketch), match="ends", accept_doubtful=True)
    assert tp.timing.method == "ends" and len(tp.correspondence.path) == 2
    s = np.asarray(tp.new_key_times)
    assert np.all(np.diff(s) > 0) and tp.check is not None and "nudged keys" in tp.check.figures
    code = main(["retime", str(info.file), "--target", info.target, "--sketch", str(sketch), "--match", "ends",
                 "--accept-doubtful", "-o", str(tmp_path / "pass.usda")])
    out = capsys.readouterr().out
    assert code == 0 and "by ends" in out and "asked for --match ends" in out


def test_an_unknown_matcher_is_a_usage_error_naming_the_choices(tmp_path) -> None:
    from usdretime.errors import UsageError

    info, sketch = shots.build("ball", tmp_path)
    with pytest.raises(UsageError, match="unknown --match 'ends'; use one of auto, peaks, dp"):
        retime(open_stage(info.file), info.target, read_sketch(sketch), match="ends")
    with pytest.raises(UsageError, match="unknown --match 'taps'"):  # a kind of result, not a choice
        retime(open_stage(info.file), info.target, read_sketch(sketch), match="taps")


def test_each_kind_of_result_says_what_it_stands_on() -> None:
    assert METHODS == ("auto", "peaks", "dp")
    assert not matcher("taps").motion and not matcher("taps").whole_sketch
    assert matcher("peaks+dp").made_by == ("peaks", "dp") and matcher("dp").made_by == ("dp",)
    assert not matcher("from another tool").whole_sketch  # a correspondence given outright


def test_no_module_of_the_core_compares_a_result_with_a_matchers_name() -> None:
    # the engine, the self-check, the shaping and retime ask the matcher; only the matchers' own code writes names
    compared = []
    for p in sorted((REPO / "usdretime").rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Compare) and any(isinstance(c, ast.Constant) and c.value in {m.name for m in MATCHERS}
                                                     for c in [node.left, *node.comparators]):
                compared.append(f"{p.relative_to(REPO)}:{node.lineno}")
    assert compared == []
