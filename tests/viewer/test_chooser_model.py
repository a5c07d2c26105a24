"""The shot chooser's model (no window): every built-in shot listed in `usdretime shots` order, the highlight moving
within the list, a pick by name or by the highlight, and a close with nothing picked."""

from __future__ import annotations

import pytest

from usdretime import shots
from usdretime.viewer.models.chooser import Chooser, builtin_choices


def test_the_choices_are_the_built_in_shots_with_their_targets_views_and_first_doc_line():
    got = builtin_choices()
    assert [c.name for c in got] == shots.all_names()
    for c in got:
        m = shots.SHOTS.get(c.name) or shots.CHARACTERS[c.name]
        assert (c.target, c.view, c.joint) == (m.TARGET, m.VIEW, getattr(m, "JOINT", None))
        assert c.about and c.about == m.__doc__.strip().splitlines()[0]
    assert next(c for c in got if c.name == "skinned").joint  # a character is acted out at its joint


def test_the_highlight_starts_on_the_first_shot_and_stops_at_either_end():
    ch = Chooser(builtin_choices())
    assert ch.index == 0 and not ch.done
    ch.move(-1)
    assert ch.index == 0
    ch.move(2)
    assert ch.index == 2
    ch.move(100)
    assert ch.index == len(ch.names) - 1


def test_enter_picks_the_highlighted_shot_and_a_click_the_one_named():
    ch = Chooser(builtin_choices())
    ch.move(1)
    assert ch.pick().name == ch.names[1] and ch.done
    ch = Chooser(builtin_choices())
    assert ch.pick("skinned").name == "skinned" and ch.index == ch.names.index("skinned")


def test_a_name_the_chooser_does_not_list_is_refused_and_nothing_is_picked():
    ch = Chooser(builtin_choices())
    with pytest.raises(KeyError, match="balll"):
        ch.pick("balll")
    assert ch.picked is None and not ch.done


def test_closing_picks_nothing():
    ch = Chooser(builtin_choices())
    ch.cancel()
    assert ch.done and ch.picked is None


def test_a_chooser_of_no_shots_is_refused():
    with pytest.raises(ValueError):
        Chooser(())
