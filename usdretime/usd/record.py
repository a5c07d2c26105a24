"""The records usdretime keeps in a layer's ``customLayerData["usdretime"]``: a pass's and a root's.

A *pass record* (:class:`PassRecord`) says what made a timing pass: target, group, view, matcher,
the warp, the old and new key times, the ranges, the sketch, and, once stacked, its number in the
root. A *stack record* (:class:`StackRecord`) is what a root keeps: its passes (number, file,
muted), the next number and the shot's range. Both are frozen dataclasses with their version, their
validation and their conversion to and from ``customLayerData`` here, in one place: retime writes
pass records, the stack, the lock and bake read them.

A record is data from a file: reading one checks every field it uses and refuses a bad one in one
line naming the file and the field (:class:`RecordError`), so nothing downstream trusts a damaged
or hostile record to pick a file to write or delete.
"""

from __future__ import annotations

import math
import os
from dataclasses import field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from pxr import Sdf, Tf, Vt

from usdretime.frozen import frozen_dataclass
from usdretime.errors import ShotError, UsageError
from usdretime.timing import TimeWarp
from usdretime.usd.paths import resolve_asset
from usdretime.io.atomic import is_regular

RECORD_KEY = "usdretime"  # the customLayerData key every usdretime record sits under
PASS_VERSION = 1  # the pass record's layout; a record with a higher version is refused, not misread
STACK_KIND = "stack"
STACK_VERSION = 1
MAX_PASSES = 100_000  # a root's pass numbers run 1..MAX_PASSES; more is a damaged record, not a stack
USD_SUFFIXES = (".usda", ".usdc", ".usd")


class RecordError(ShotError):
    """A usdretime record that is missing or damaged; the message names the file and the field."""


# ------------------------------------------------------------------------- customLayerData values


def to_vt(value: Any) -> Any:
    """Convert plain Python data to what ``customLayerData`` can hold (typed arrays, nested dicts)."""

    if isinstance(value, Mapping):
        return {str(k): to_vt(v) for k, v in value.items() if v is not None}
    if isinstance(value, np.ndarray):
        if value.ndim == 1 and value.dtype.kind == "f":
            # straight from the buffer: a sketch column of a million samples as a Python list held 56 bytes a
            # sample, and a second list again as it became a Vt array
            return Vt.DoubleArray.FromNumpy(np.ascontiguousarray(value, dtype=np.float64))
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        # judged by the elements' distinct types, not element by element: a record holds lists of hundreds of
        # numbers, and the per-element isinstance checks were a tenth of a retime's own work on the built-in ball
        types = set(map(type, value))
        if all(issubclass(k, str) for k in types):
            return Vt.StringArray(list(value))
        if all(issubclass(k, (int, np.integer)) and not issubclass(k, bool) for k in types):
            return Vt.Int64Array([int(v) for v in value])
        if all(issubclass(k, (int, float, np.floating, np.integer)) and not issubclass(k, bool) for k in types):
            return Vt.DoubleArray([float(v) for v in value])
        return {str(i): to_vt(v) for i, v in enumerate(value)}
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    return value


def from_vt(value: Any) -> Any:
    """The inverse of :func:`to_vt`: a record read back as plain Python (lists, dicts, numbers, strings)."""
    kind = type(value)
    if kind is dict or (kind not in _PLAIN and isinstance(value, Mapping)):
        keys = list(value.keys())
        if keys and all(k.isdigit() for k in keys):
            return [from_vt(value[k]) for k in sorted(keys, key=int)]
        return {k: from_vt(v) for k, v in value.items()}
    if kind.__module__.startswith("pxr") and hasattr(value, "__len__"):
        items = list(value)
        # a Vt array of numbers or strings is already plain: one list, not a call per element (a pass's
        # sketch columns hold thousands; `passes` on 10,000 passes reads them all)
        return items if all(type(v) in _PLAIN for v in items) else [from_vt(v) for v in items]
    return value


_PLAIN = frozenset((float, int, str, bool))


def layer_record(layer: Any) -> dict[str, Any] | None:
    """The usdretime record a layer carries in its ``customLayerData``, as plain Python (None if none)."""
    data = layer.customLayerData.get(RECORD_KEY)
    return from_vt(data) if data is not None else None


def file_record(path: str | os.PathLike[str], *, fresh: bool = False) -> dict[str, Any] | None:
    """The usdretime record of the layer file at ``path`` (None when it cannot be read or has none).

    ``fresh`` reads the file as it is on disk now, bypassing any copy already open in this process:
    recovery after a killed writer must judge the bytes, not a cached layer.
    """


    if not is_regular(path):  # a FIFO would block the open; a device or folder is no layer
        return None
    try:
        layer = None if fresh else Sdf.Layer.Find(str(path))
        if layer is None:
            # the record is layer metadata, so only that is read (metadataOnly), not the samples: a
            # 960,000-sample .usda pass took 0.67 s to open whole for its record, 0.02 s so
            layer = Sdf.Layer.OpenAsAnonymous(str(path), True)
    except Tf.ErrorException:
        return None
    return layer_record(layer) if layer is not None else None


def set_record(layer: Any, data: Mapping[str, Any]) -> None:
    """Put ``data`` (plain Python) in ``layer``'s ``customLayerData`` as its usdretime record, keeping the rest."""
    custom = dict(layer.customLayerData)
    custom[RECORD_KEY] = to_vt(data)
    layer.customLayerData = custom


# ----------------------------------------------------------------------------------- validation


def _shown(value: Any, limit: int = 60) -> str:
    """A field's value as an error message may show it: repr (no raw control characters), bounded."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "…"


class _Fields:
    """Reads one record's fields, raising a :class:`RecordError` that names the file and the field."""

    def __init__(self, data: Mapping[str, Any], source: str, what: str, fix: str) -> None:
        self.data, self.source, self.what, self.fix = data, source, what, fix

    def bad(self, name: str, why: str) -> RecordError:
        return RecordError(f"{self.source}: its {self.what} is damaged (field '{name}' {why}); {self.fix}")

    def get(self, name: str, default: Any = ...) -> Any:
        node: Any = self.data
        for part in name.split("."):
            if not isinstance(node, Mapping) or part not in node:
                if default is ...:
                    raise self.bad(name, "is missing")
                return default
            node = node[part]
        return node

    def text(self, name: str, default: Any = ...) -> str:
        v = self.get(name, default)
        if not isinstance(v, str):
            raise self.bad(name, f"is {_shown(v)}, not text")
        return v

    def whole(self, name: str, default: Any = ..., low: int = 0, high: int | None = None) -> int:
        v = self.get(name, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < low or (high is not None and v > high):
            upto = f" to {high}" if high is not None else " or more"
            raise self.bad(name, f"is {_shown(v)}, not a whole number from {low}{upto}")
        return v

    def flag(self, name: str, default: Any = ...) -> bool:
        v = self.get(name, default)
        if not isinstance(v, bool):
            raise self.bad(name, f"is {_shown(v)}, not true or false")
        return v

    def number(self, name: str, default: Any = ...) -> float:
        v = self.get(name, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.bad(name, f"is {_shown(v)}, not a finite number")
        return float(v)

    def numbers(self, name: str, size: int | None = None) -> np.ndarray:
        v = self.get(name)
        ok = isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
        if not ok or (size is not None and len(v) != size):
            count = f"{size} " if size is not None else ""
            raise self.bad(name, f"is {_shown(v)}, not a list of {count}finite numbers")
        return np.asarray(v, dtype=np.float64)

    def pair(self, name: str) -> tuple[float, float]:
        a, b = self.numbers(name, 2)
        return float(a), float(b)

    def texts(self, name: str, default: Any = ...) -> tuple[str, ...]:
        v = self.get(name, default)
        if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) for x in v):
            raise self.bad(name, f"is {_shown(v)}, not a list of prim paths")
        return tuple(v)

    def mapping(self, name: str, default: Any = ...) -> Mapping[str, Any]:
        v = self.get(name, default)
        if not isinstance(v, Mapping):
            raise self.bad(name, f"is {_shown(v)}, not a record")
        return v


# ----------------------------------------------------------------------------------- pass record


@frozen_dataclass
class StackPlace:
    """Where a pass sits in its root: its number, the live passes it was retimed onto, and its root, as an
    asset path relative to the pass's own folder (``./shot.retimed.usda``, as USD records asset paths, so a
    copied or moved shot folder keeps its passes); records written before that hold the root's absolute
    real path, and older ones none (then only the number identifies it)."""

    number: int
    onto: tuple[int, ...] = ()
    root: str = field(default="", compare=False)  # whose pass it is, not where it sits

    def names(self, root: str | os.PathLike[str], number: int, at: str | os.PathLike[str] | None = None) -> bool:
        """Whether this is pass ``number`` of the root at ``root``, compared by real path; ``at`` is the pass's
        own file, which a relative root is anchored at (without it, a relative root cannot be judged)."""
        if self.number != number:
            return False
        if not self.root:
            return True
        if os.path.isabs(self.root):
            return self.root == os.path.realpath(root)
        if at is None:
            return False
        return os.path.realpath(os.path.join(os.path.dirname(os.path.realpath(at)), self.root)) == os.path.realpath(root)


@frozen_dataclass(eq=False)
class PassRecord:
    """What made a timing pass, as its layer records it (``customLayerData["usdretime"]``).

    ``view`` is the view's spec (``front``, a camera path, ``{"matrix": [...]}``, ``3d``, ``value``);
    ``features`` the correspondence (``Correspondence.to_dict``), ``sketch`` the sketch's columns and
    ``options`` the shaping options with their messages: kept as the plain data they are written as.
    """

    target: str
    group: tuple[str, ...]
    view: Any
    method: str
    warp: TimeWarp
    old_keys: np.ndarray
    new_keys: np.ndarray
    moved: int
    old_range: tuple[float, float]
    new_range: tuple[float, float]
    created: str = ""
    shot: str = ""
    point: int | None = None
    joint: str | None = None  # a Skeleton target's joint, as the skeleton names it (usdretime.usd.skel)
    match_reason: str = ""
    threshold: float | None = None
    fit: bool = False
    features: Mapping[str, Any] = field(default_factory=dict)
    sketch: Mapping[str, Any] = field(default_factory=dict)
    prototype_sources: tuple[str, ...] = ()
    options: Mapping[str, Any] | None = None
    stack: StackPlace | None = None
    version: int = PASS_VERSION

    def to_data(self) -> dict[str, Any]:
        """The record as plain Python, laid out as version 1 writes it (what :meth:`from_data` reads)."""
        data: dict[str, Any] = {
            "version": self.version,
            "created": self.created,
            "shot": self.shot,
            "target": self.target,
            "group": list(self.group),
            "view": self.view,
            "method": self.method,
            "match_reason": self.match_reason,
            "threshold": self.threshold,
            "fit": self.fit,
            "features": dict(self.features),
            "warp": self.warp.to_dict(),
            "keys": {"old": self.old_keys, "new": self.new_keys, "moved": self.moved},
            "range": {"old": list(self.old_range), "new": list(self.new_range)},
            "sketch": dict(self.sketch),
        }
        if self.point is not None:
            data["point"] = self.point
        if self.joint is not None:
            data["joint"] = self.joint
        if self.prototype_sources:
            data["prototype_sources"] = list(self.prototype_sources)
        if self.options is not None:
            data["options"] = dict(self.options)
        if self.stack is not None:
            data["stack"] = {"number": self.stack.number, "onto": list(self.stack.onto)}
            if self.stack.root:
                data["stack"]["root"] = self.stack.root
        return data

    def write(self, layer: Any) -> None:
        """Put this record in ``layer``'s ``customLayerData`` (other custom data is kept)."""
        set_record(layer, self.to_data())

    @classmethod
    def from_data(cls, data: Any, source: str | os.PathLike[str]) -> PassRecord:
        """Read and check a pass record (plain Python, as :func:`from_vt` gives it) from ``source``."""
        fix = "re-make the pass with 'usdretime retime'"
        if not isinstance(data, Mapping):
            raise RecordError(f"{source}: its usdretime pass record is damaged (it is not a record); {fix}")
        f = _Fields(data, str(source), "usdretime pass record", fix)
        version = f.whole("version", low=1)
        if version > PASS_VERSION:
            raise RecordError(
                f"{source}: its pass record is version {version}, newer than this usdretime reads ({PASS_VERSION}); "
                "upgrade usdretime to read it"
            )
        view = f.get("view")
        if not (isinstance(view, str) or (isinstance(view, Mapping) and set(view) == {"matrix"})):
            raise f.bad("view", f"is {_shown(view)}, not a view name or {{'matrix': [...]}}")
        if isinstance(view, Mapping):
            view = {"matrix": [float(x) for x in f.numbers("view.matrix", 16)]}
        old = f.numbers("keys.old")
        new = f.numbers("keys.new", len(old))
        w_old, w_new = f.numbers("warp.old"), f.numbers("warp.new")
        try:
            warp = TimeWarp(w_old, w_new)
        except UsageError as e:
            raise f.bad("warp", f"is not a time warp ({e})") from None
        point = f.get("point", None)
        stack = None
        if f.get("stack", None) is not None:
            onto = f.get("stack.onto", [])
            if not isinstance(onto, list) or not all(isinstance(n, int) and not isinstance(n, bool) for n in onto):
                raise f.bad("stack.onto", f"is {_shown(onto)}, not a list of pass numbers")
            owner = f.get("stack.root", "")
            if not isinstance(owner, str) or any(c in owner for c in "\0\n\r"):
                raise f.bad("stack.root", f"is {_shown(owner)}, not a root's path")
            stack = StackPlace(f.whole("stack.number", low=1, high=MAX_PASSES), tuple(onto), owner)
        options = f.mapping("options", None) if f.get("options", None) is not None else None
        return cls(
            target=f.text("target"),
            group=f.texts("group"),
            view=view,
            method=f.text("method"),
            warp=warp,
            old_keys=old,
            new_keys=new,
            moved=f.whole("keys.moved"),
            old_range=f.pair("range.old"),
            new_range=f.pair("range.new"),
            created=f.text("created", ""),
            shot=f.text("shot", ""),
            point=None if point is None else f.whole("point"),
            joint=f.text("joint") if f.get("joint", None) is not None else None,
            match_reason=f.text("match_reason", ""),
            threshold=f.number("threshold") if "threshold" in data else None,
            fit=f.flag("fit", False),
            features=f.mapping("features", {}),
            sketch=f.mapping("sketch", {}),
            prototype_sources=f.texts("prototype_sources", ()),
            options=options,
            stack=stack,
            version=version,
        )

    @classmethod
    def read(cls, path: str | os.PathLike[str], *, fresh: bool = False) -> PassRecord | None:
        """The pass record of the layer file at ``path``; None when the file is not a usdretime pass
        (unreadable, no record, or another kind of record); :class:`RecordError` when it is a damaged one."""
        data = file_record(path, fresh=fresh)
        if not is_pass_data(data):
            return None
        return cls.from_data(data, path)


def is_pass_data(data: Any) -> bool:
    """Whether a record read from a layer is a pass's (a pass records its warp; a root or a bake does not)."""
    return isinstance(data, Mapping) and "warp" in data


# ---------------------------------------------------------------------------------- stack record


@frozen_dataclass
class StackEntry:
    """One pass as the root records it: its number, its asset path as written in the root, whether muted."""

    number: int
    file: str
    muted: bool = False


@frozen_dataclass
class StackRecord:
    """A root's record: its passes (in recorded order), the next pass number and the shot's range."""

    passes: tuple[StackEntry, ...]
    next_number: int
    shot_range: tuple[float, float] | None = None
    version: int = STACK_VERSION

    def to_data(self) -> dict[str, Any]:
        """The record as plain Python, laid out as version 1 writes it."""
        data: dict[str, Any] = {
            "kind": STACK_KIND,
            "version": self.version,
            "next": self.next_number,
            "passes": [{"number": p.number, "file": p.file, "muted": p.muted} for p in self.passes],
        }
        if self.shot_range is not None:
            data["range"] = list(self.shot_range)
        return data

    def write(self, layer: Any) -> None:
        """Put this record in the root ``layer``'s ``customLayerData`` (other custom data is kept)."""
        set_record(layer, self.to_data())

    @classmethod
    def from_data(cls, data: Any, root: Path) -> StackRecord:
        """Read and check the stack record of the root at ``root`` (a root is data: a hostile or damaged
        record is refused in one line, never trusted to choose a file to write or delete)."""
        if not isinstance(data, Mapping) or data.get("kind") != STACK_KIND:
            raise RecordError(
                f"{root} is not a usdretime root: it carries no usdretime stack record; if it is a shot, make a root "
                f"over it with 'usdretime retime {root.name} --target PRIM --sketch FILE -o {root.stem}.pass-001.usda "
                f"--root {root.stem}.retimed.usda'"
            )

        def bad(what: str) -> RecordError:
            return RecordError(f"{root}: its usdretime record is damaged ({what}); restore the root from a backup or make a new one")

        version = data.get("version", STACK_VERSION)
        if isinstance(version, bool) or not isinstance(version, int) or version < 1:
            raise bad(f"'version' is {_shown(version)}, not a whole number from 1")
        if version > STACK_VERSION:
            raise RecordError(
                f"{root}: its stack record is version {version}, newer than this usdretime reads ({STACK_VERSION}); "
                "upgrade usdretime to read it"
            )
        raw = data.get("passes", [])
        if not isinstance(raw, list) or len(raw) > MAX_PASSES:
            raise bad("'passes' is not a list of passes")
        passes = [_stack_entry(p, bad) for p in raw]
        numbers = [p.number for p in passes]
        if len(set(numbers)) != len(numbers):
            raise bad("a pass number appears twice")
        if len({resolve_asset(root, p.file) for p in passes}) != len(passes):
            raise bad("two passes name the same file")
        top = max(numbers, default=0)
        nxt = data.get("next", top + 1)
        if isinstance(nxt, bool) or not isinstance(nxt, int) or not top < nxt <= MAX_PASSES + 1:
            raise bad(f"'next' is {_shown(nxt)}; it must be a whole number above every pass number")
        return cls(tuple(passes), nxt, _shot_range(data.get("range"), bad), version)


def _stack_entry(p: Any, bad: Callable[[str], RecordError]) -> StackEntry:
    """One pass entry of a stack record, checked (``bad`` makes the root's damaged-record error)."""
    if not isinstance(p, Mapping):
        raise bad("a pass entry is not a record")
    n, f, m = p.get("number"), p.get("file"), p.get("muted", False)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_PASSES:
        raise bad(f"pass number {_shown(n)} is not a whole number from 1 to {MAX_PASSES}")
    if not isinstance(f, str) or not f or any(c in f for c in "\0\n\r") or not f.lower().endswith(USD_SUFFIXES):
        raise bad(f"pass {n}'s file {_shown(f)} is not a USD layer path")
    if not isinstance(m, bool):
        raise bad(f"pass {n}'s 'muted' is {_shown(m)}, not true or false")
    return StackEntry(n, f, m)


def _shot_range(rng: Any, bad: Callable[[str], RecordError]) -> tuple[float, float] | None:
    """A stack record's shot range, checked: two finite numbers, or None where the record has none."""
    if rng is not None and not (
        isinstance(rng, list) and len(rng) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in rng)
    ):
        raise bad("'range' is not two finite numbers")
    return (float(rng[0]), float(rng[1])) if rng is not None else None
