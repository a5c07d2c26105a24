"""The root layer that stacks timing passes over the user's shot: a small plain-data model.

A *root* is a layer of the tool's own whose ``subLayers`` are ``[newest live pass, …, first live
pass, the user's layers…]``. Passes are numbered 1, 2, 3… in the order they were made (1 = oldest)
and keep their number for life. The root's ``customLayerData["usdretime"]`` records every pass::

    {"kind": "stack", "version": 1, "next": 4, "range": [shot start, shot end],
     "passes": [{"number": 1, "file": "./shot.pass-001.usda", "muted": False}, ...]}

A mute takes the pass out of ``subLayers`` (so any USD tool that opens the root honours it; a
``Usd.Stage.MuteLayer`` would last one open stage only) and keeps it in the record; unmute puts it
back in its place (passes stay ordered by number). The root's start/end is the hull of the live
passes' retimed ranges, or the shot's own range when none is live.

USD time samples do not merge across layers: the strongest layer with samples for an attribute
wins whole. So each pass holds the full resulting timing of what it covers, and a later pass
*shadows* an earlier live one on the attributes both cover (reported per group).

API for tools (the CLI, the viewer) — every call takes the root's path and reads it fresh:

    st = stack.load(root)                 # Stack: .passes (PassEntry, oldest first), .live()
    for p in stack.describe(st): ...      # PassInfo: number, muted, target, group, shadows, ...
    stack.add(root, timing_pass)          # save a pass (default <root>.pass-NNN.usda) as strongest
    stack.mute(root, 3); stack.unmute(root, 3)
    stack.remove(root, 3, delete=False)   # out of the root; the file stays unless delete
    stack.undo(root)                      # remove the newest pass (its file stays unless delete)
    stack.create(root, shot, meta, (s, e))  # a new, empty root over the user's shot

Writes go through :func:`usdretime.usd.export.write_layer` only, pass first and root second, so the
root never names a missing pass; nothing but the tool's own root and new pass files is ever written.
The records themselves (a pass's, the root's) are read, checked and written by
:mod:`usdretime.usd.record`.
"""

from __future__ import annotations

import os
from dataclasses import field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

from pxr import Sdf, Tf

from usdretime.frozen import frozen_dataclass
from usdretime.errors import InputError, ShotError, UsageError, WriteError
from usdretime.io.atomic import TEMP_RE, is_regular, reason
from usdretime.passes import lock
from usdretime.usd.export import write_layer
from usdretime.usd.layers import check_writable, new_root_layer
from usdretime.usd.paths import relative_asset_path, resolve_asset, roots_containing
from usdretime.usd.record import (
    USD_SUFFIXES,
    PassRecord,
    STACK_KIND,
    RecordError,
    StackEntry,
    StackPlace,
    StackRecord,
    layer_record,
)

CLEAN_LIMIT = 300  # characters of a recorded string shown in a listing
SHORT_LIMIT = 40  # the same for the short fields (method, created)


@frozen_dataclass
class PassEntry:
    """One pass as the root records it: its number, its asset path in the root, whether muted."""

    number: int
    file: str  # asset path as written in the root (relative to it)
    path: Path  # the file on disk
    muted: bool = False


@frozen_dataclass
class Stack:
    """A root layer's state: its passes (oldest first) and the user's own layers beneath them."""

    root: Path
    passes: tuple[PassEntry, ...]
    user_layers: tuple[str, ...]  # the root's sublayers that are not passes, in their order
    user_offsets: tuple[Any, ...]  # their Sdf.LayerOffsets
    next_number: int
    shot_range: tuple[float, float]

    def live(self) -> tuple[PassEntry, ...]:
        """The passes that compose (not muted), oldest first."""
        return tuple(p for p in self.passes if not p.muted)

    def get(self, number: int) -> PassEntry:
        """The pass numbered ``number``, or a clear error naming the ones there are."""
        for p in self.passes:
            if p.number == number:
                return p
        have = _number_ranges([p.number for p in self.passes]) or "none"
        raise InputError(f"{self.root}: no pass {number} in this root (passes: {have}); see 'usdretime passes {self.root}'")

    def sublayers(self) -> list[str]:
        """``subLayers`` as the root must hold them: live passes newest first, then the user's layers."""
        return [p.file for p in sorted(self.live(), key=lambda p: -p.number)] + list(self.user_layers)


def _number_ranges(numbers: Sequence[int], most: int = 8) -> str:
    """Pass numbers as runs (``1-3, 7, 9-9999``), at most ``most`` runs shown: a root of 10,000 passes
    is named in a line, not 50 KB."""
    runs: list[list[int]] = []
    for n in sorted(numbers):
        if runs and n == runs[-1][1] + 1:
            runs[-1][1] = n
        else:
            runs.append([n, n])
    shown = [f"{a}" if a == b else f"{a}-{b}" for a, b in runs]
    if len(shown) > most:
        shown = shown[: most - 2] + [f"… {len(shown) - most + 1} more run(s) …", shown[-1]]
    return ", ".join(shown)


@frozen_dataclass
class Shadow:
    """Pass ``number`` is shadowed on ``groups`` (``attributes`` of them) by a later live pass."""

    number: int
    groups: tuple[str, ...]
    attributes: int


@frozen_dataclass
class PassInfo:
    """What made a pass (read from its own ``customLayerData``) and how it sits in the stack."""

    number: int
    file: str
    path: Path
    muted: bool
    exists: bool
    target: str = ""
    group: tuple[str, ...] = ()
    view: Any = None
    method: str = ""
    created: str = ""
    keys: int = 0
    moved: int = 0
    old_range: tuple[float, float] | None = None
    new_range: tuple[float, float] | None = None
    attributes: frozenset[str] = field(default_factory=frozenset)
    shadows: tuple[Shadow, ...] = ()  # earlier live passes this one hides, per group
    shadowed_by: tuple[int, ...] = ()
    problem: str = ""  # why the pass's record could not be read (its fields then show as '?')

    def to_dict(self) -> dict[str, Any]:
        """The listing's JSON form of this pass (``passes ROOT --json``)."""
        doc = {
            "number": self.number,
            "file": self.file,
            "muted": self.muted,
            "exists": self.exists,
            "target": self.target,
            "group": list(self.group),
            "view": self.view,
            "method": self.method,
            "created": self.created,
            "keys": self.keys,
            "moved": self.moved,
            "old_range": list(self.old_range) if self.old_range else None,
            "new_range": list(self.new_range) if self.new_range else None,
            "attributes": len(self.attributes),
            "shadows": [{"pass": s.number, "groups": list(s.groups), "attributes": s.attributes} for s in self.shadows],
            "shadowed_by": list(self.shadowed_by),
        }
        if self.problem:
            doc["problem"] = self.problem
        return doc


# ---------------------------------------------------------------------------------------- reading


def pass_record(path: Path) -> PassRecord | None:
    """The record a pass file carries (what made it), or None when it is not a usdretime pass;
    :class:`~usdretime.usd.record.RecordError` when it is a damaged one."""
    return PassRecord.read(path)


def _open_root(root: Path) -> Any:
    if not root.exists():
        raise ShotError(f"{root}: no such root layer")
    if not is_regular(root):
        raise ShotError(f"{root}: not a regular file (a FIFO, device or folder); give a root .usda written by usdretime")
    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(root))
    except Tf.ErrorException:
        layer = None
    if layer is None:
        raise ShotError(f"{root}: not a readable USD layer")
    return layer


def _shot_range_of(root: Path, user_layers: Sequence[str]) -> tuple[float, float]:
    for asset in user_layers:
        path = resolve_asset(root, asset)
        if not is_regular(path):
            continue
        layer = Sdf.Layer.FindOrOpen(str(path))
        if layer is not None and layer.HasStartTimeCode():
            return float(layer.startTimeCode), float(layer.endTimeCode)
    return 0.0, 0.0


def _clean(text: Any, limit: int = CLEAN_LIMIT) -> str:
    """A string from a file made safe to print: no control characters (no terminal escapes), bounded."""
    t = str(text)
    t = "".join(c if c.isprintable() else "?" for c in t)
    return t if len(t) <= limit else t[:limit] + "…"


def _from_layer(root: Path, layer: Any) -> Stack:
    subs = list(layer.subLayerPaths)
    offsets = list(layer.subLayerOffsets)
    rec = StackRecord.from_data(layer_record(layer), root)  # refuses a layer that is not a root
    passes = tuple(PassEntry(p.number, p.file, resolve_asset(root, p.file), p.muted) for p in rec.passes)
    files = {p.file for p in passes}
    users = [(s, o) for s, o in zip(subs, offsets) if s not in files]
    shot_range = rec.shot_range if rec.shot_range is not None else _shot_range_of(root, [s for s, _ in users])
    if not users:
        raise ShotError(f"{root}: the root stacks passes over nothing (no shot layer among its sublayers)")
    return Stack(
        root=root,
        passes=tuple(sorted(passes, key=lambda p: p.number)),
        user_layers=tuple(s for s, _ in users),
        user_offsets=tuple(o for _, o in users),
        next_number=rec.next_number,
        shot_range=shot_range,
    )


def load(root: str | os.PathLike[str]) -> Stack:
    """Read the root at ``root`` (fresh from disk) into a :class:`Stack`; a symlink is read as the file it
    names, so its passes are written, and its asset paths anchored, beside the real root."""
    r = Path(root)
    if r.is_symlink() and is_regular(r):  # anything else is refused below by the name given
        r = lock.real(r)
    return _from_layer(r, _open_root(r))


def is_root(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a usdretime root layer."""
    try:
        load(path)
    except ShotError:
        return False
    return True


def pass_attributes(path: Path) -> frozenset[str]:
    """Every attribute path in a pass layer that holds time samples or a spline (what the pass retimes)."""
    if not is_regular(path):
        return frozenset()
    layer = Sdf.Layer.FindOrOpen(str(path))
    out: set[str] = set()

    def visit(p: Any) -> None:
        if p.IsPropertyPath():
            spec = layer.GetAttributeAtPath(p)
            if spec and (spec.HasInfo("timeSamples") or spec.HasInfo("spline")):
                out.add(str(p))

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return frozenset(out)


def _attributes_or_problem(path: Path) -> tuple[frozenset[str], str]:
    """pass_attributes, or none and why the layer cannot be read: its record (layer metadata, read alone) may
    be whole while the samples after it are not, and one damaged pass must not stop the whole listing."""
    try:
        return pass_attributes(path), ""
    except Tf.ErrorException as e:
        return frozenset(), _clean(f"the layer cannot be read ({reason(e)}); re-export it, or remove the pass")


def _view_shown(view: Any) -> Any:
    return _clean(view) if isinstance(view, str) else view


def _pass_info(p: PassEntry, rec: PassRecord) -> PassInfo:
    """What a pass's own record says; strings lose control characters (a record cannot send escapes to
    a terminal)."""
    attributes, problem = _attributes_or_problem(p.path)
    return PassInfo(
        number=p.number,
        file=_clean(p.file),
        path=p.path,
        muted=p.muted,
        exists=True,
        target=_clean(rec.target),
        group=tuple(_clean(g) for g in rec.group),
        view=_view_shown(rec.view),
        method=_clean(rec.method, SHORT_LIMIT),
        created=_clean(rec.created, SHORT_LIMIT),
        keys=len(rec.old_keys),
        moved=rec.moved,
        old_range=rec.old_range,
        new_range=rec.new_range,
        attributes=attributes,
        problem=problem,
    )


def _damaged_info(p: PassEntry, err: RecordError) -> PassInfo:
    """A pass whose record is damaged: listed with '?' for what it says, and the one line saying why."""
    return PassInfo(
        number=p.number, file=_clean(p.file), path=p.path, muted=p.muted, exists=True, target="?", group=("?",),
        view="?", method="?", created="?", attributes=_attributes_or_problem(p.path)[0], problem=_clean(err),
    )


def _strongest_hiders(live: Sequence[PassInfo]) -> tuple[dict[int, list[Shadow]], dict[int, list[int]]]:
    """Which later live pass hides each earlier one, and on what: for every attribute only the strongest
    later pass that has it (the one whose value wins), so the work and the listing grow with the number
    of attributes, not with pairs of passes (10,000 passes over one group list 9,999 lines, not 50 million).

    One sweep from the strongest pass down: an attribute already owned by a stronger pass is hidden by
    that owner; else this pass becomes its owner. Returns (hider -> its Shadows, hidden -> its hiders).
    """
    owner: dict[str, int] = {}
    hidden: dict[int, dict[int, list[str]]] = {}  # earlier -> hider -> attributes
    for info in sorted(live, key=lambda i: -i.number):
        for a in info.attributes:
            hider = owner.setdefault(a, info.number)
            if hider != info.number:
                hidden.setdefault(info.number, {}).setdefault(hider, []).append(a)
    groups_of = {i.number: i.group for i in live}
    shadows: dict[int, list[Shadow]] = {}
    by: dict[int, list[int]] = {}
    for earlier in sorted(hidden):
        for hider, attrs in sorted(hidden[earlier].items()):
            group = groups_of[earlier]
            groups = sorted({g for a in attrs for g in roots_containing(a, group)}) or sorted(group)
            shadows.setdefault(hider, []).append(Shadow(earlier, tuple(groups), len(attrs)))
            by.setdefault(earlier, []).append(hider)
    return shadows, by


def describe(st: Stack) -> tuple[PassInfo, ...]:
    """Every pass with what made it and which earlier live passes it shadows, oldest first."""
    infos: list[PassInfo] = []
    for p in st.passes:
        if not p.path.exists():
            infos.append(PassInfo(p.number, p.file, p.path, p.muted, False))
            continue
        if not is_regular(p.path):  # never opened: a FIFO would block the listing
            infos.append(PassInfo(p.number, _clean(p.file), p.path, p.muted, True, target="?", group=("?",), view="?",
                                  method="?", created="?", problem="not a regular file (a FIFO, device or folder)"))
            continue
        try:
            rec = pass_record(p.path)
        except RecordError as e:
            infos.append(_damaged_info(p, e))
            continue
        if rec is None:  # no record to read: another file put there, or one that cannot be opened
            why = "the file holds no usdretime pass record (replaced, or unreadable); restore the pass, or remove it"
            infos.append(_damaged_info(p, RecordError(why)))
            continue
        infos.append(_pass_info(p, rec))
    shadows, by = _strongest_hiders([i for i in infos if not i.muted and i.exists])
    return tuple(replace(i, shadows=tuple(shadows.get(i.number, ())), shadowed_by=tuple(by.get(i.number, ()))) for i in infos)


# ---------------------------------------------------------------------------------------- writing


def _live_range(st: Stack, written: Mapping[Path, PassRecord] | None = None) -> tuple[float, float]:
    """The hull of the live passes' retimed ranges, or the shot's own range when none is live.

    ``written`` holds the records of passes just written from memory, by path: reading one back would
    parse the whole file again (a 59 MB .usda pass of 960,000 samples: 1.2 s and 150 MiB at the peak)."""
    known = written or {}
    ranges = [rec.new_range for rec in (known.get(p.path) or pass_record(p.path) for p in st.live()) if rec is not None]
    if not ranges:
        return st.shot_range
    return min(r[0] for r in ranges), max(r[1] for r in ranges)


def _root_layer(st: Stack, base: Any, written: Mapping[Path, PassRecord] | None = None) -> Any:
    """``base`` (the root as read, or a new layer) with the stack's sublayers, record and range
    (``written``: as in :func:`_live_range`)."""
    missing = [p for p in st.live() if not p.path.exists()]
    if missing:  # the root must never name a missing pass
        m = missing[0]
        raise InputError(f"{st.root}: pass {m.number}'s file {m.path} is missing; restore it, or 'remove {m.number}'")
    offsets = {s: o for s, o in zip(st.user_layers, st.user_offsets)}
    subs = st.sublayers()
    base.subLayerPaths = subs
    for i, s in enumerate(subs):
        base.subLayerOffsets[i] = offsets.get(s, Sdf.LayerOffset())
    start, end = _live_range(st, written)
    base.startTimeCode = float(start)
    base.endTimeCode = float(end)
    entries = tuple(StackEntry(p.number, p.file, p.muted) for p in st.passes)
    StackRecord(entries, st.next_number, st.shot_range).write(base)
    return base


def _save(st: Stack, base: Any | None = None, written: Mapping[Path, PassRecord] | None = None) -> Stack:
    layer = base if base is not None else _open_root(st.root)
    write_layer(_root_layer(st, layer, written), st.root)
    return st


def _new_stack(root: Path, shot: Path, shot_range: tuple[float, float]) -> Stack:
    rng = (float(shot_range[0]), float(shot_range[1]))
    return Stack(root, (), (relative_asset_path(shot, root.parent),), (Sdf.LayerOffset(),), 1, rng)


def create(
    root: str | os.PathLike[str],
    shot: str | os.PathLike[str],
    meta: Mapping[str, Any],
    shot_range: tuple[float, float],
    *,
    force: bool = False,
) -> Stack:
    """Write a new root with no passes over the user's ``shot`` (never written itself)."""
    r, s = Path(root), Path(shot)
    with lock.root_lock(r):
        check_writable(r, force, [s])
        return _save(_new_stack(r, s, shot_range), new_root_layer(meta, [], *shot_range))


def default_pass_path(st: Stack, number: int | None = None) -> Path:
    """``<root name>.pass-NNN.usda`` beside the root, NNN being the pass's number."""
    n = st.next_number if number is None else number
    return st.root.parent / f"{st.root.stem}.pass-{n:03d}.usda"


def _push(st: Stack, tp: Any, p: Path, force: bool, base: Any | None = None, made_of: Sequence[Path] | None = None) -> PassEntry:
    """Write ``tp``'s layer to ``p`` and then the root ``st`` with it as the strongest pass.

    ``made_of``: every file the root's stage is made of, when the caller has that stage open (``stage_files``);
    else it is opened here to find out."""
    if p.suffix.lower() not in USD_SUFFIXES:
        raise UsageError(f"{p}: a pass must end in .usda, .usdc or .usd")
    if p.resolve() == st.root.resolve():
        raise UsageError(f"{p}: the pass and the root must be different files")
    passes = [e.path for e in st.passes]  # our own layers: they compose nothing
    if made_of is not None:
        check_writable(p, force, files=[st.root, *made_of, *passes])
    else:
        protected = [resolve_asset(st.root, u) for u in st.user_layers]
        if st.passes:  # an existing root: every file its stage is made of (a new one is only its shot's)
            protected.append(st.root)
        check_writable(p, force, protected, files=passes)
    number = st.next_number
    # the pass names its root relative to itself, as USD names assets: a copied or moved folder keeps its passes
    place = StackPlace(number, tuple(e.number for e in st.live()), relative_asset_path(st.root, p.parent))
    record = replace(tp.record, stack=place)
    record.write(tp.layer)
    entry = PassEntry(number, relative_asset_path(p, st.root.parent), p.resolve())
    with lock.adding(st.root, p, number) as journal:  # journalled: a kill between the two writes is rolled back
        write_layer(tp.layer, p, before_replace=journal)  # the pass first: the root never names a missing file
        _save(replace(st, passes=st.passes + (entry,), next_number=number + 1), base, {entry.path: record})
    return entry


def start(
    root: str | os.PathLike[str],
    shot: str | os.PathLike[str],
    tp: Any,
    path: str | os.PathLike[str],
    *,
    force: bool = False,
) -> PassEntry:
    """A new root over ``shot`` whose first pass is ``tp`` saved at ``path``."""
    r, s = Path(root), Path(shot)
    with lock.root_lock(r):
        check_writable(r, force, [s], files=[Path(path)])
        st = _new_stack(r, s, tp.record.old_range)
        return _push(st, tp, Path(path), force, new_root_layer(tp.meta, [], tp.start, tp.end))


def add(
    root: str | os.PathLike[str],
    tp: Any,
    path: str | os.PathLike[str] | None = None,
    *,
    force: bool = False,
    made_of: Sequence[Path] | None = None,
) -> PassEntry:
    """Save timing pass ``tp`` (a ``TimingPass``) and stack it as the root's strongest sublayer.

    ``made_of``: the files the root's stage is made of (``stage_files`` of a stage the caller opened from the
    root under its lock), so the root's stack is not opened a second time to protect them."""
    with lock.root_lock(root):
        st = load(root)
        p = Path(path) if path is not None else default_pass_path(st)
        return _push(st, tp, p, force, made_of=made_of)


def _set_muted(root: str | os.PathLike[str], number: int, muted: bool) -> tuple[PassEntry, bool]:
    with lock.root_lock(root):
        return _set_muted_locked(root, number, muted)


def _set_muted_locked(root: str | os.PathLike[str], number: int, muted: bool) -> tuple[PassEntry, bool]:
    st = load(root)
    e = st.get(number)
    if e.muted == muted:
        return e, False
    if not muted and not e.path.exists():
        raise InputError(f"{st.root}: pass {number}'s file {e.path} is missing; restore it, or 'remove {number}'")
    new = replace(e, muted=muted)
    _save(replace(st, passes=tuple(new if p.number == number else p for p in st.passes)))
    return new, True


def mute(root: str | os.PathLike[str], number: int) -> tuple[PassEntry, bool]:
    """Take pass ``number`` out of the root's sublayers, keeping it recorded; (entry, changed)."""
    return _set_muted(root, number, True)


def unmute(root: str | os.PathLike[str], number: int) -> tuple[PassEntry, bool]:
    """Put muted pass ``number`` back in its place among the sublayers; (entry, changed)."""
    return _set_muted(root, number, False)


def remove(root: str | os.PathLike[str], number: int, *, delete: bool = False) -> PassEntry:
    """Take pass ``number`` out of the root (and its record); delete its file only if ``delete``."""
    with lock.root_lock(root):
        return _remove_locked(root, number, delete)


def _remove_locked(root: str | os.PathLike[str], number: int, delete: bool) -> PassEntry:
    st = load(root)
    e = st.get(number)
    if delete and e.path.exists():  # checked before anything changes: a refused delete leaves the root as it was
        try:
            rec = pass_record(e.path)
        except RecordError:
            rec = None  # a damaged record is not pass ``number``'s: its file stays
        if rec is None or rec.stack is None or not rec.stack.names(st.root, number, at=e.path):
            raise WriteError(
                f"{e.path}: that file's own record is not pass {number} of {st.root}, so it was not deleted "
                "and the root is unchanged; remove the pass without --delete"
            )
        others = roots_naming(e.path, st.root)
        if others:
            more = f" (and {len(others) - 1} more)" if len(others) > 1 else ""
            raise WriteError(
                f"{e.path}: the root {others[0]}{more} names this pass too, so it was not deleted and {st.root.name} is "
                f"unchanged; remove the pass there first, or remove it here without --delete"
            )
    _save(replace(st, passes=tuple(p for p in st.passes if p.number != number)))
    if delete and e.path.exists():
        try:
            e.path.unlink()
        except OSError as err:
            raise WriteError(f"{e.path}: pass {number} is out of the root but its file could not be deleted ({err.strerror})") from None
    return e


def roots_naming(path: Path, besides: Path) -> list[Path]:
    """The roots in ``path``'s folder, other than ``besides``, whose record names the file ``path`` as a pass
    (by real path; only each layer's metadata is read)."""
    folder, want, me = path.parent, os.path.realpath(path), os.path.realpath(besides)
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return []
    out = []
    for n in names:
        f = folder / n
        if not n.lower().endswith(USD_SUFFIXES) or TEMP_RE.match(n) or os.path.realpath(f) in (me, want) or not is_regular(f):
            continue
        try:
            layer = Sdf.Layer.OpenAsAnonymous(str(f), True)
        except Tf.ErrorException:
            continue
        data = layer_record(layer) if layer is not None else None
        if not isinstance(data, Mapping) or data.get("kind") != STACK_KIND:
            continue
        try:
            rec = StackRecord.from_data(data, f)
        except RecordError:
            continue
        if any(os.path.realpath(resolve_asset(f, p.file)) == want for p in rec.passes):
            out.append(f)
    return out


def undo(root: str | os.PathLike[str], *, delete: bool = False) -> PassEntry:
    """Remove the newest pass (the viewer's undo); its file stays unless ``delete``."""
    with lock.root_lock(root):
        st = load(root)
        if not st.passes:
            raise InputError(f"{st.root}: no passes to undo")
        return remove(root, st.passes[-1].number, delete=delete)
