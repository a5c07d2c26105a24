"""The Dear ImGui panels: shot and target, capture, match, preview, passes; the help overlay; the quit question.

Panels only read the Session and call ``Controller`` actions (the ones the keys call).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from usdretime.viewer.actions import MOUSE_HELP, QUESTION_HELP, SHORTCUTS, Controller
from usdretime.viewer.frame import PANEL_WIDTH  # the layout owns the panel's width
from usdretime.viewer.models.match import BACKWARDS_ADVICE, available_methods
from usdretime.viewer.picture import NEW, OTHER  # the time slider's rows: the readings are coloured as them
from usdretime.viewer.words import renderable, viewer_words

DOUBT_COLOUR = (1.0, 0.72, 0.2, 1.0)  # amber, as the markers of a doubtful match (picture.DOUBT)
LABEL_ROOM = 120  # pixels right of a slider or list for its label ("threshold [ ]", "blend (frames)")
ONION_SLIDER = 80  # pixels: the onion skin's frame count, beside its checkbox
TREE_HEIGHT = 150  # pixels: the prim tree scrolls beyond this
TREE_INDENT = 12.0  # pixels per level of the prim tree


def _key_label(key: str, mods: str) -> str:
    names = {"SLASH": "?", "EQUAL": "=", "MINUS": "-", "LEFT_BRACKET": "[", "RIGHT_BRACKET": "]", "PAGE_UP": "PgUp",
             "PAGE_DOWN": "PgDn", "DELETE": "Del", "ESCAPE": "Esc", "SPACE": "Space", "LEFT": "Left", "RIGHT": "Right", "HOME": "Home",
             "END": "End", "TAB": "Tab"}
    if key == "SLASH" and mods == "SHIFT":
        return "?"
    k = names.get(key, key)
    return f"{mods.title()}+{k}" if mods else k


def draw(imgui: Any, c: Controller) -> None:
    """All panels for one frame."""
    s, v = c.s, c.v
    rects: list[tuple[float, float, float, float]] = []
    controls: dict[str, tuple[float, float, float, float]] = {}
    c.v.controls = controls
    px, py, pw, ph = (v.regions or {}).get("panel", (v.size[0] - PANEL_WIDTH, 0, PANEL_WIDTH, v.size[1]))
    imgui.set_next_window_pos((px, py), imgui.Cond_.always)
    imgui.set_next_window_size((pw, ph), imgui.Cond_.always)
    imgui.set_next_window_bg_alpha(1.0)
    # the panel is a fixed region: it neither moves, resizes nor collapses over the view; its content scrolls
    imgui.begin("usdretime", None, imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_collapse
                | imgui.WindowFlags_.no_bring_to_front_on_focus)
    _note_rect(imgui, rects)
    imgui.push_item_width(-LABEL_ROOM)  # sliders and lists leave their labels room inside the panel
    shot = str(s.shot.file) if s.shot.file else "in-memory stage"
    imgui.text_wrapped(f"{shot}   view: {s.view_spec if isinstance(s.view_spec, str) else 'free camera'}")
    joint = f"   joint: {s.selection.joint} (click another)" if s.selection.joint else ""
    imgui.text_wrapped(f"target: {s.selection.target or '(click the geometry)'}{joint}")
    imgui.text_wrapped(f"group: {', '.join(s.selection.group)}{'' if s.selection.group_is_default else ' (chosen)'}")
    if imgui.small_button("next [Tab]"):
        c.do("next_target")
    imgui.same_line()
    if imgui.small_button("widen [PgUp]"):
        c.do("group_up")
    imgui.same_line()
    if imgui.small_button("default [PgDn]"):
        c.do("group_default")
    if not s.capture.in_stroke:  # frames stay light while a stroke is drawn
        _group_tree(imgui, c)
    imgui.separator()

    imgui.text_disabled("drawing a take..." if s.capture.in_stroke else "drag in the view: a take (Alt+drag orbits)")
    imgui.separator()

    methods = list(available_methods())
    cur = methods.index(s.match.method) if s.match.method in methods else 0
    changed, idx = imgui.combo("method [M]", cur, methods)
    _note_control(imgui, controls, "method [M]")
    if changed and methods[idx] != s.match.method:
        c.set_method(methods[idx])
    changed, th = imgui.slider_float("threshold [ ]", s.match.threshold, 0.005, 0.3, "%.3f")
    _note_control(imgui, controls, "threshold [ ]")
    if changed:
        c.set_threshold(th)
    _options(imgui, c)
    r = s.match.result
    if r is not None:
        if r.ok:
            said = f"{r.counted()} by {r.timing.method}, {r.seconds * 1000:.0f} ms"
            if r.doubtful:
                _wrapped(imgui, DOUBT_COLOUR, f"doubtful: {said}")
                imgui.text_wrapped(viewer_words(r.doubt or ""))
            else:
                _wrapped(imgui, (0.4, 1.0, 0.55, 1.0) if r.checked else (0.75, 0.85, 0.75, 1.0), said)
            for w in r.timing.warnings:  # the CLI's warnings stay here while the status line moves on
                imgui.text_colored(DOUBT_COLOUR, "!")
                imgui.same_line()
                imgui.text_wrapped(viewer_words(w))
            if r.backwards:
                imgui.text_colored(DOUBT_COLOUR, "backwards")
                imgui.same_line()
                imgui.text_wrapped(BACKWARDS_ADVICE)
            if r.readings is not None:
                _readings(imgui, c, controls, r.readings)
            k = r.timing
            imgui.text(f"keys {k.old_key_times[0]:.0f}-{k.old_key_times[-1]:.0f} -> {k.new_key_times[0]:.1f}-{k.new_key_times[-1]:.1f}")
        else:
            imgui.text_colored((1.0, 0.4, 0.3, 1.0), "no match")
            imgui.text_wrapped(viewer_words(r.error or ""))
            if r.advice:
                imgui.text_wrapped(viewer_words(f"what to do: {r.advice}"))
        if r.edited and imgui.small_button("reset feature edits [U]"):
            c.do("reset_features")
    imgui.separator()

    pb = s.playback
    if imgui.button("pause [Space]" if pb.playing else "play [Space]"):
        c.do("play")
    imgui.same_line()
    ch, pb.loop = imgui.checkbox("loop [L]", pb.loop)
    imgui.same_line()
    ch2, pb.ghost = imgui.checkbox("ghost [G]", pb.ghost)
    ch3, pb.onion = imgui.checkbox("onion [O]", pb.onion)
    imgui.same_line()
    imgui.set_next_item_width(ONION_SLIDER)
    ch4, pb.onion_frames = imgui.slider_int("frames each side##onion", pb.onion_frames, 1, 12)
    ch2 = ch2 or ch3 or ch4
    changed, t = imgui.slider_float("time", pb.time, pb.start, max(pb.end, pb.start + 1e-3), "%.1f")
    if changed:
        pb.playing = False
        pb.scrub(t)
    if ch or ch2:
        c.dirty()
    imgui.separator()

    imgui.text(f"passes on {s.passes.root.name}:" if s.passes.exists else "no passes yet")
    for info in s.passes.entries():
        ch, on = imgui.checkbox(f"{info.number}: {info.target} ({info.method}, {info.moved} keys moved)##p{info.number}", not info.muted)
        if ch:
            c.toggle_mute(info.number)
    _button_row(imgui, c, controls, (("save pass [S]", "save"), ("remove newest pass [Ctrl+Del]", "remove_pass"),
                                     ("undo [Ctrl+Z]", "undo"), ("redo [Ctrl+Shift+Z]", "redo"), ("chart [C]", "chart")))
    if s.passes.written:
        imgui.text_wrapped(f"saved in {s.passes.root.parent}")
    if s.message:
        imgui.separator()
        imgui.text_wrapped(viewer_words(s.message))
    imgui.text_disabled("? for the keys")
    imgui.pop_item_width()
    imgui.end()

    _time_controls(imgui, c, rects)
    hover = c.hover_text()
    if hover is not None:
        imgui.set_tooltip(renderable(hover))
    if v.help:
        _help(imgui, c, rects)
    if v.asking_quit:
        _quit(imgui, c, rects)
    if v.asking_remove is not None:
        _remove(imgui, c, rects)
    if v.asking_undo_save is not None:
        _undo_save(imgui, c, rects)
    if v.asking_doubt is not None:
        _doubt(imgui, c, rects)
    v.panels = tuple(rects)


def _readings(imgui: Any, c: Controller, controls: dict, rd: Any) -> None:
    """An uncertain start or end's two readings, coloured as their rows on the time slider (new: in use; other: the
    one E switches to), and the button that switches."""
    in_use, other = rd.words()
    _wrapped(imgui, NEW, f"new (in use): {in_use}")
    if rd.unchosen is None:
        why = "is being timed" if rd.pending else f"cannot be timed: {rd.refused}"
        imgui.text_wrapped(viewer_words(f"the other reading ({other}) {why}"))
        return
    _wrapped(imgui, OTHER, f"other: {other}")
    label = "back to the timed reading [E]" if rd.other_in_use else "use the other reading [E]"
    if imgui.small_button(label):
        c.do("reading")
    _note_control(imgui, controls, "reading [E]")


def _options(imgui: Any, c: Controller) -> None:
    """The CLI's timing options: snap to frames, a partial range (ripple or squeeze, blend), ease in-betweens."""
    if not imgui.collapsing_header("timing options"):
        return
    o, path = c.s.options, c.s.path
    ch, on = imgui.checkbox("snap to frames [N]", o.snap is not None)
    if ch:
        c.do("snap")
    ch, on = imgui.checkbox("ease in-betweens (--ease)", o.ease)
    if ch:
        c.set_options("ease", ease=on)
    ch, on = imgui.checkbox("only a range of keys (--range)", o.key_range is not None)
    if ch and path is not None:
        k = path.key_times
        c.set_options("range", key_range=(float(k[0]), float(k[-1])) if on else None, blend=0.0 if not on else o.blend,
                      ripple=True if not on else o.ripple)
    if o.key_range is not None:
        imgui.set_next_item_width(90)
        ch1, a = imgui.input_float("from##range", o.key_range[0], 1.0, 10.0, "%.0f")
        imgui.same_line()
        imgui.set_next_item_width(90)
        ch2, b = imgui.input_float("to##range", o.key_range[1], 1.0, 10.0, "%.0f")
        if ch1 or ch2:
            c.set_options("range", key_range=(a, b))
        ch, on = imgui.checkbox("ripple later keys", o.ripple)
        if ch:
            c.set_options("ripple", ripple=on)
        ch, bl = imgui.slider_float("blend (frames)", o.blend, 0.0, 24.0, "%.1f")
        if ch:
            c.set_options("blend", blend=bl)


def _time_controls(imgui: Any, c: Controller, rects: list) -> None:
    """The time slider's controls at its right end, as in Maya's: to start, step back, play/pause, step on, to end;
    the playback range's start and end."""
    from usdretime.viewer.frame import TIMELINE_CONTROLS, TIMELINE_HEIGHT

    v, pb = c.v, c.s.playback
    imgui.set_next_window_pos((v.size[0] - TIMELINE_CONTROLS, v.size[1] - TIMELINE_HEIGHT), imgui.Cond_.always)
    imgui.set_next_window_size((TIMELINE_CONTROLS, TIMELINE_HEIGHT), imgui.Cond_.always)
    flags = (imgui.WindowFlags_.no_decoration | imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_saved_settings
             | imgui.WindowFlags_.no_bring_to_front_on_focus)
    imgui.set_next_window_bg_alpha(0.0)
    imgui.begin("time controls", None, flags)
    _note_rect(imgui, rects)
    controls = c.v.controls if c.v.controls is not None else {}
    for label, act in (("|<##start", "rewind"), ("<##back", "step_back"), ("pause##play" if pb.playing else "play##play", "play"),
                       (">##fwd", "step_fwd"), (">|##end", "to_end")):
        clicked = imgui.small_button(label)
        _note_control(imgui, controls, "play" if act == "play" else label.split("##")[0])  # play or pause: one control
        if clicked:
            c.do(act)
        imgui.same_line()
    imgui.text(f"{pb.time:.1f}")
    imgui.set_next_item_width(80)
    ch1, start = imgui.input_float("start", pb.start, 1.0, 10.0, "%.0f")
    _note_control(imgui, controls, "start")
    imgui.same_line()
    imgui.set_next_item_width(80)
    ch2, end = imgui.input_float("end", pb.end, 1.0, 10.0, "%.0f")
    _note_control(imgui, controls, "end")
    if ch1 or ch2:
        c.set_play_range(start, end)
    imgui.end()


def _wrapped(imgui: Any, colour: tuple[float, float, float, float], text: str) -> None:
    """Coloured text that wraps at the panel's edge (``text_colored`` does not wrap, and ran past it)."""
    imgui.push_style_color(imgui.Col_.text, colour)
    imgui.text_wrapped(renderable(text))
    imgui.pop_style_color()


def _button_row(imgui: Any, c: Controller, controls: dict, buttons: tuple[tuple[str, str], ...]) -> None:
    """Buttons side by side, wrapping to the next row where the next would run past the panel's edge."""
    style = imgui.get_style()
    full = imgui.get_content_region_avail().x  # the row's whole width
    used = 0.0
    for label, action in buttons:
        width = imgui.calc_text_size(label).x + 2 * style.frame_padding.x
        if used and used + style.item_spacing.x + width <= full:
            imgui.same_line()
            used += style.item_spacing.x + width
        else:
            used = width
        if imgui.button(label):
            c.do(action)
        _note_control(imgui, controls, label)


def _note_control(imgui: Any, controls: dict, label: str) -> None:
    """Keep the last item's rectangle (x, y from the top-left, w, h) under its label: the layout test reads them."""
    (x0, y0), (x1, y1) = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    controls[label] = (float(x0), float(y0), float(x1 - x0), float(y1 - y0))


def _note_rect(imgui: Any, rects: list[tuple[float, float, float, float]]) -> None:
    """Keep the current window's rectangle (x, y from the top-left, w, h): a press inside it is the panel's."""
    x, y = imgui.get_window_pos()
    w, h = imgui.get_window_size()
    rects.append((float(x), float(y), float(w), float(h)))


def _group_tree(imgui: Any, c: Controller) -> None:
    """The prim tree: a checked prim is a group root (its whole subtree is retimed); * marks keyed prims."""
    if not imgui.collapsing_header("group: prim tree", imgui.TreeNodeFlags_.default_open):
        return
    rows, warnings = c.s.group_tree()
    imgui.begin_child("prim tree", (0, min(TREE_HEIGHT, 22 * len(rows) + 8)))
    for row in rows:
        imgui.set_cursor_pos_x(imgui.get_cursor_pos_x() + TREE_INDENT * row.depth)
        label = f"{row.name}{' *' if row.keyed else ''}{'  (target)' if row.target else ''}##{row.path}"
        if row.state == "inside":
            imgui.begin_disabled()
        changed, _ = imgui.checkbox(label, bool(row.state))
        if row.state == "inside":
            imgui.end_disabled()
        if changed:
            c.toggle_group(row.path)
    imgui.end_child()
    for w in warnings:
        imgui.text_colored((1.0, 0.75, 0.3, 1.0), "!")
        imgui.same_line()
        imgui.text_wrapped(viewer_words(w))


def _help(imgui: Any, c: Controller, rects: list) -> None:
    imgui.set_next_window_pos((12, 12), imgui.Cond_.always)
    imgui.set_next_window_bg_alpha(0.92)
    imgui.begin("keys (Esc closes)", None, imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_move)
    _note_rect(imgui, rects)
    if imgui.begin_table("keys", 2):
        for key, mods, _, text in SHORTCUTS:
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text(_key_label(key, mods))
            imgui.table_next_column()
            imgui.text(text)
        for what, text in MOUSE_HELP + QUESTION_HELP:
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text_disabled(what)
            imgui.table_next_column()
            imgui.text(text)
        imgui.end_table()
    imgui.end()


def _answers(imgui: Any, c: Controller) -> None:
    """The open question's answers as one row of buttons (``Controller.answers``: the table its keys come from too),
    each labelled with its key and running its action when clicked; each button's rect is noted under its label."""
    controls = c.v.controls if c.v.controls is not None else {}
    for i, (label, keys, action) in enumerate(c.answers()):
        if i:
            imgui.same_line()
        text = f"{label} [{_key_label(keys[0], '')}]"
        clicked = imgui.button(text)
        _note_control(imgui, controls, text)
        if clicked:
            c.do(action)


@contextlib.contextmanager
def _question(imgui: Any, c: Controller, rects: list, title: str, half_width: float) -> Iterator[None]:
    """A question's window, centred ``half_width`` left of the middle and sized to its text: the caller writes the
    question inside, and its answers' row of buttons closes it."""
    v = c.v
    imgui.set_next_window_pos((v.size[0] / 2 - half_width, v.size[1] / 2 - 50), imgui.Cond_.always)
    imgui.begin(title, None, imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_move)
    _note_rect(imgui, rects)
    yield
    _answers(imgui, c)
    imgui.end()


def _quit(imgui: Any, c: Controller, rects: list) -> None:
    with _question(imgui, c, rects, "quit?", 170):
        if c.s.unsaved:
            imgui.text("The take is not saved." if c.s.timing is not None else "The take is not saved (it does not match yet).")
        n = c.unsaved_count()
        if n:
            where = c.s.journal.path if c.s.journal is not None else "the recovery journal"
            imgui.text_wrapped(f"{n} take(s) of this session are in no pass; K keeps them in {where} for the next view.")


def _remove(imgui: Any, c: Controller, rects: list) -> None:
    """The "remove the newest pass?" question: its own confirmed action, never an undo."""
    e = c.v.asking_remove
    with _question(imgui, c, rects, "remove pass?", 200):
        mine = e.path.resolve() in c.s.passes.written
        imgui.text(f"Remove pass {e.number} ({e.path.name}) from {c.s.passes.root.name}?")
        imgui.text("Its file is deleted: this session wrote it." if mine else "Its file stays on disk (this session did not write it).")


def _undo_save(imgui: Any, c: Controller, rects: list) -> None:
    """The "undo the save?" question: an undo over a save whose pass is still on the root."""
    with _question(imgui, c, rects, "undo the save?", 220):
        imgui.text(f"The take is saved as pass {c.v.asking_undo_save.pass_number}.")


def _doubt(imgui: Any, c: Controller, rects: list) -> None:
    """The doubtful save's confirm: the self-check's reason, in the viewer's words; write anyway or cancel."""
    v = c.v
    imgui.set_next_window_pos((v.size[0] / 2 - 260, v.size[1] / 2 - 70), imgui.Cond_.always)
    imgui.set_next_window_size((520, 0), imgui.Cond_.always)
    imgui.begin("the result looks doubtful", None, imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize)
    _note_rect(imgui, rects)
    imgui.text_wrapped(renderable(v.asking_doubt or ""))
    _answers(imgui, c)
    imgui.end()
