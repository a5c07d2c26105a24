"""Time-stamped pen samples in a view plane: the acted-out timing, and its JSON / CSV file format.

Pure numpy and the standard library, no pxr: the devices package records into this format and must
stay free of USD. The format is DESIGN.md's ``usdretime.sketch`` version 1.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import field
from pathlib import Path
from typing import Any, Mapping, Sequence, TypedDict, Unpack

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import SketchError
from usdretime.io.atomic import check_output, write_text

FORMAT = "usdretime.sketch"
VERSION = 1
REQUIRED = ("t", "x", "y")
OPTIONAL = ("pressure", "down", "z")
KNOWN = REQUIRED + OPTIONAL
MAX_BYTES = 256 * 1024 * 1024  # a sketch file larger than this is refused, not read into memory
MAX_RATE = 2000.0
"""Samples per second a sketch keeps: a faster stroke is averaged down to this rate (no pen needs more:
digitizers send 100–200 a second, mice 1,000), so the matcher's work stays bounded by the stroke's length."""
MAX_SAMPLES = 2_000_000
"""Samples a sketch may hold after that: 1,000 s at the highest rate, far past any performance."""
MAX_ROWS = 2 * MAX_SAMPLES
"""Samples a sketch file may hold before averaging, counted on its bytes before it is parsed."""


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@frozen_dataclass(eq=False)
class Sketch:
    """A validated sketch: strictly increasing times (seconds), positions in the view plane, y up.

    ``view`` is what the file said the sketch was drawn in (a named view, a camera prim path, or
    ``{"matrix": [...16]}``); ``info`` keeps free-form provenance (device, how it was generated).
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    pressure: np.ndarray | None = None
    down: np.ndarray | None = None
    z: np.ndarray | None = None
    view: Any = None
    info: Mapping[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def xy(self) -> np.ndarray:
        """The positions as an (n, 2) array."""
        return np.column_stack([self.x, self.y])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def columns(self) -> list[str]:
        return [c for c in KNOWN if getattr(self, c) is not None]

    def rows(self) -> np.ndarray:
        return np.column_stack([getattr(self, c) for c in self.columns()])

    def to_dict(self) -> dict[str, Any]:
        """The JSON document for this sketch (DESIGN.md's file format)."""
        doc: dict[str, Any] = {"format": FORMAT, "version": VERSION}
        if self.view is not None:
            doc["view"] = self.view
        if self.info:
            doc["info"] = dict(self.info)
        doc["columns"] = self.columns()
        doc["samples"] = [[_num(v) for v in row] for row in self.rows().tolist()]
        return doc


def _num(v: float) -> float | int:
    return int(v) if float(v).is_integer() and abs(v) < 2**53 else float(v)


class OptionalColumns(TypedDict, total=False):
    """The columns a sketch may have beside t, x and y (None: the sketch has no such column)."""

    pressure: Sequence[float] | np.ndarray | None
    down: Sequence[float] | np.ndarray | None
    z: Sequence[float] | np.ndarray | None


def make_sketch(
    t: Sequence[float] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    *,
    view: Any = None,
    info: Mapping[str, Any] | None = None,
    source: str = "sketch",
    min_samples: int = 2,
    **columns: Unpack[OptionalColumns],
) -> Sketch:
    """Validate columns into a Sketch: finite numbers, times never going back, equal times merged.

    ``columns``: ``pressure``, ``down`` and ``z``, where the sketch has them. ``source`` names the file in error
    messages. Samples sharing a time are merged into one (their mean position; pen down if any was down), because two
    positions at one instant carry no timing.
    """
    unknown = set(columns) - set(OptionalColumns.__annotations__)
    if unknown:
        raise TypeError(f"make_sketch: unexpected column keyword(s): {', '.join(sorted(unknown))}")
    given = {"t": t, "x": x, "y": y, **{c: columns.get(c) for c in ("pressure", "down", "z")}}
    cols = _number_columns(given, source)
    tt = cols["t"]
    assert tt is not None
    _check_times(tt, source, min_samples)
    if cols["pressure"] is not None:
        _check_pressure(cols["pressure"], source)
    starts, binned, info = _sample_starts(tt, source, min_samples, info)
    if not starts.all():
        _merge_samples(cols, starts, binned)
    if cols["t"].shape[0] < min_samples:
        raise SketchError(
            f"{source}: sketch has only {cols['t'].shape[0]} distinct time stamp(s); at least "
            f"{min_samples} are needed — record a longer stroke"
        )
    _check_extent(cols, source)
    return Sketch(
        t=_frozen(cols["t"]),
        x=_frozen(cols["x"]),
        y=_frozen(cols["y"]),
        pressure=None if cols["pressure"] is None else _frozen(cols["pressure"]),
        down=None if cols["down"] is None else _frozen(cols["down"]),
        z=None if cols["z"] is None else _frozen(cols["z"]),
        view=view,
        info=dict(info or {}),
    )


def _number_columns(given: Mapping[str, Any], source: str) -> dict[str, np.ndarray | None]:
    """Each given column as float64 values (None where the sketch has no such column), all of one length and finite."""
    cols: dict[str, np.ndarray | None] = {}
    n = None
    for name, values in given.items():
        if values is None:
            cols[name] = None
            continue
        try:
            arr = np.asarray(values, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise SketchError(f"{source}: column {name!r} holds something that is not a number") from None
        if n is None:
            n = arr.shape[0]
        elif arr.shape[0] != n:
            raise SketchError(f"{source}: column {name!r} has {arr.shape[0]} values but 't' has {n}")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise SketchError(
                f"{source}: sample {int(bad[0])} has a non-finite {name} ({float(arr[bad[0]])}); "
                "remove or fix that sample"
            )
        cols[name] = arr
    return cols


def _check_times(tt: np.ndarray, source: str, min_samples: int) -> None:
    """Refuse a time column with too few samples, or one that goes back in time."""
    if tt.shape[0] < min_samples:
        raise SketchError(
            f"{source}: sketch has {tt.shape[0]} sample(s); at least {min_samples} are needed — "
            "record a longer stroke"
        )
    back = np.flatnonzero(np.diff(tt) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise SketchError(
            f"{source}: sample {i} goes back in time ({tt[i]:g} s after {tt[i - 1]:g} s); "
            "sketch times must never decrease"
        )


def _check_pressure(p: np.ndarray, source: str) -> None:
    """Refuse a pressure outside 0..1."""
    if np.any((p < 0) | (p > 1)):
        i = int(np.flatnonzero((p < 0) | (p > 1))[0])
        raise SketchError(f"{source}: sample {i} has pressure {p[i]:g}; pressure must lie in 0..1")


def _sample_starts(
    tt: np.ndarray, source: str, min_samples: int, info: Mapping[str, Any] | None
) -> tuple[np.ndarray, bool, Mapping[str, Any] | None]:
    """Where each merged sample starts (True where a sample begins a new one), whether the stroke is binned at
    MAX_RATE, and ``info`` with the binning said in it.

    Samples that share a time stamp are merged (mean position, max pressure, pen down if any); a stroke sampled
    faster than MAX_RATE is merged the same way into bins of 1/MAX_RATE s (its mean time), and said so in info."""
    starts = np.concatenate([[True], np.diff(tt) > 0])
    distinct = int(np.count_nonzero(starts))
    duration = float(tt[-1] - tt[0])
    if distinct >= min_samples:  # before the averaging below merges stamps too close for it into one
        _check_duration(duration, source)
    binned = duration > 0 and distinct > MAX_RATE * duration + 1
    if binned:
        starts = np.concatenate([[True], np.diff(np.floor((tt - tt[0]) * MAX_RATE)) > 0])
        info = dict(info or {}, resampled=(
            f"{source}: {distinct} samples in {duration:g} s is more than {MAX_RATE:g} a second; "
            f"averaged into {int(np.count_nonzero(starts))} samples at {MAX_RATE:g} a second"))
    if int(np.count_nonzero(starts)) > MAX_SAMPLES:
        raise SketchError(
            f"{source}: {int(np.count_nonzero(starts))} samples is more than a sketch may hold ({MAX_SAMPLES}); "
            "record a shorter stroke, or only the part of the motion to retime (--range)"
        )
    return starts, binned, info


def _merge_samples(cols: dict[str, np.ndarray | None], starts: np.ndarray, binned: bool) -> None:
    """Merge each run of samples from one True in ``starts`` to the next into one, in place: mean position,
    max pressure and down, and the mean time when ``binned`` (else the run's own time stamp)."""
    tt = cols["t"]
    assert tt is not None
    group = np.cumsum(starts) - 1
    counts = np.bincount(group)
    mean_t = np.bincount(group, weights=tt) / counts
    for name in ("x", "y", "z"):
        if cols[name] is not None:
            cols[name] = np.bincount(group, weights=cols[name]) / counts
    for name in ("pressure", "down"):
        if cols[name] is not None:
            out = np.full(counts.shape[0], -np.inf)
            np.maximum.at(out, group, cols[name])
            cols[name] = out
    cols["t"] = mean_t if binned else tt[starts]


MIN_DURATION = 1e-3  # seconds: no one acts out a timing faster; shorter is a unit mistake or garbage
MAX_DURATION = 24 * 3600.0  # seconds
MAX_COORD = 1e100  # beyond this, squared distances overflow float64


def _check_duration(d: float, source: str) -> None:
    if not (MIN_DURATION <= d <= MAX_DURATION):
        raise SketchError(
            f"{source}: the stroke lasts {d:g} s; a sketch's times are seconds and a performance lasts "
            f"between {MIN_DURATION:g} s and {MAX_DURATION / 3600:g} h — check the time column's units"
        )


def _check_extent(cols: Mapping[str, np.ndarray | None], source: str) -> None:
    """Refuse a sketch whose numbers are finite but no performance (found by fuzzing: a 1e-300 s
    stroke overflowed the smoothing window, 1e300 positions overflowed distances)."""
    tt = cols["t"]
    assert tt is not None
    if tt.shape[0] < 2:
        return
    _check_duration(float(tt[-1] - tt[0]), source)
    for name in ("x", "y", "z"):
        c = cols[name]
        if c is not None and c.size and float(np.max(np.abs(c))) > MAX_COORD:
            raise SketchError(f"{source}: column {name!r} holds values beyond ±{MAX_COORD:g}; rescale the sketch")


def _from_rows(rows: Sequence[Sequence[Any]], columns: Sequence[str] | None, source: str, **kw: Any) -> Sketch:
    if columns is None:
        widths = {len(r) if isinstance(r, (list, tuple)) else -1 for r in rows}
        if widths == {3}:
            columns = ["t", "x", "y"]
        elif widths == {4}:
            columns = ["t", "x", "y", "pressure"]
        elif not rows:
            raise SketchError(f"{source}: sketch has no samples; record a stroke first")
        else:
            raise SketchError(
                f"{source}: without 'columns', every sample must be [t, x, y] or [t, x, y, pressure]"
            )
    columns = _checked_columns(columns, source)
    return make_sketch(**_columns(rows, columns, source), source=source, **kw)  # type: ignore[arg-type]


def _checked_columns(columns: Sequence[str], source: str) -> list[str]:
    """The column names, lower-cased, each known, the required ones there, none twice."""
    columns = [str(c).strip().lower() for c in columns]
    unknown = [c for c in columns if c not in KNOWN]
    if unknown:
        raise SketchError(f"{source}: unknown column {unknown[0]!r}; known columns are {', '.join(KNOWN)}")
    missing = [c for c in REQUIRED if c not in columns]
    if missing:
        raise SketchError(f"{source}: the sketch has no {missing[0]!r} column; 't', 'x' and 'y' are required")
    if len(set(columns)) != len(columns):
        raise SketchError(f"{source}: a column is named twice in {columns}")
    return columns


def _columns(rows: Sequence[Sequence[Any]], columns: Sequence[str], source: str, first: int = 0) -> dict[str, np.ndarray]:
    """Each column of ``rows`` (samples ``first``, ``first`` + 1, ... of the sketch) as an array, every value checked."""
    width = len(columns)
    data: dict[str, list[float]] = {c: [] for c in columns}
    for i, row in enumerate(rows, first):
        if not isinstance(row, (list, tuple)) or len(row) != width:
            raise SketchError(f"{source}: sample {i} does not have the {width} values the columns name")
        for c, v in zip(columns, row):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                try:
                    v = float(v)  # CSV cells arrive as text
                except (TypeError, ValueError):
                    raise SketchError(f"{source}: sample {i} has {c} = {v!r}, which is not a number") from None
            try:
                data[c].append(float(v))
            except OverflowError:
                raise SketchError(f"{source}: sample {i} has {c} = a {len(str(v))}-digit number, beyond any time or "
                                  "position a float holds; fix that sample") from None
    return {c: np.asarray(v, dtype=np.float64) for c, v in data.items()}


def sketch_from_dict(doc: Any, source: str = "sketch") -> Sketch:
    """Read a sketch from its JSON document (a dict), validating everything."""
    if isinstance(doc, list):
        return _from_rows(doc, None, source)
    if not isinstance(doc, dict):
        raise SketchError(f"{source}: a sketch must be a JSON object with 'samples'")
    _check_format(doc, source)
    samples = doc.get("samples")
    if not isinstance(samples, list):
        raise SketchError(f"{source}: the sketch has no 'samples' list")
    columns, view, info = _header(doc, source)
    return _from_rows(samples, columns, source, view=view, info=info)


def _check_format(doc: dict[str, Any], source: str) -> None:
    """Refuse a document of another format or version."""
    fmt = doc.get("format", FORMAT)
    if fmt != FORMAT:
        raise SketchError(f"{source}: format is {fmt!r}, expected {FORMAT!r}")
    version = doc.get("version", VERSION)
    if version != VERSION:
        raise SketchError(f"{source}: sketch version {version!r} is not supported (this tool reads {VERSION})")


def _header(doc: dict[str, Any], source: str) -> tuple[list[str] | None, Any, dict[str, Any]]:
    """A sketch document's columns, view and info, checked."""
    columns = doc.get("columns")
    if columns is not None and (not isinstance(columns, list) or not all(isinstance(c, str) for c in columns)):
        raise SketchError(f"{source}: 'columns' must be a list of column names")
    view = doc.get("view")
    if view is not None and not _valid_view(view):
        raise SketchError(
            f"{source}: 'view' must be a view name, a camera prim path, or {{\"matrix\": [16 numbers]}}"
        )
    info = doc.get("info") if isinstance(doc.get("info"), dict) else {}
    return columns, view, info


def _valid_view(view: Any) -> bool:
    if isinstance(view, str):
        return 0 < len(view) < 4096
    if isinstance(view, dict) and set(view) == {"matrix"}:
        m = view["matrix"]
        return (
            isinstance(m, list)
            and len(m) == 16
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in m)
        )
    return False


def read_sketch(path: str | os.PathLike[str]) -> Sketch:
    """Read a sketch file (``.json``, or ``.csv`` with a header row naming the columns)."""
    p = Path(path)
    _check_sketch_file(p)
    if p.suffix.lower() == ".json":
        try:
            with p.open(encoding="utf-8-sig") as f:
                streamed = _read_as_written(f, str(p))
        except (UnicodeDecodeError, OSError):
            streamed = None  # read whole below, which says what is wrong
        if streamed is not None:
            return streamed
    text = _sketch_text(p)
    if p.suffix.lower() == ".csv" or (p.suffix.lower() != ".json" and not text.lstrip().startswith(("{", "["))):
        return _read_csv(text, str(p))
    try:
        doc = json.loads(text, parse_constant=_reject_constant)
    except ValueError as e:
        raise SketchError(f"{p}: not valid JSON ({e}); give a usdretime sketch") from None
    except RecursionError:
        raise SketchError(f"{p}: JSON nested too deeply; give a usdretime sketch") from None
    return sketch_from_dict(doc, str(p))


def _check_sketch_file(p: Path) -> None:
    """Refuse a sketch path that is missing, unreadable, not a file, or larger than MAX_BYTES."""
    try:
        size = p.stat().st_size
    except FileNotFoundError:
        raise SketchError(f"{p}: no such sketch file") from None
    except OSError as e:
        raise SketchError(f"{p}: cannot read the sketch ({e.strerror})") from None
    if not p.is_file():
        raise SketchError(f"{p}: not a file; give a sketch .json or .csv")
    if size > MAX_BYTES:
        raise SketchError(f"{p}: {size} bytes is too large for a sketch (limit {MAX_BYTES})")


def _sketch_text(p: Path) -> str:
    """The sketch file's whole text, refused before it is parsed when it holds more rows than a sketch may."""
    try:
        data = p.read_bytes()
    except OSError as e:
        raise SketchError(f"{p}: cannot read the sketch ({e.strerror})") from None
    rows = max(data.count(b"["), data.count(b"\n"))  # at least the samples it holds, whichever form it takes
    if rows > MAX_ROWS:  # counted on the bytes: parsed, each sample costs ~8 times its text
        raise SketchError(_too_many_rows(str(p), rows, about=True))
    try:
        return data.decode("utf-8-sig")  # spreadsheets save UTF-8 with a byte-order mark
    except UnicodeDecodeError:
        raise SketchError(f"{p}: not a text file; give a sketch .json or .csv") from None


SAMPLES_OPEN = ', "samples": ['
"""Where :func:`dumps_sketch`'s first line ends: the document's other keys before it, one sample a line after it."""

STREAM_CHUNK = 8192
"""Samples parsed at a time from a sketch laid out as :func:`dumps_sketch` writes it. Parsed whole, a million-sample
sketch's text and its rows as Python lists took 0.45 KB a sample at their peak; a chunk at a time, its columns as
arrays take 0.04 KB and its text is never held whole."""


def _read_as_written(f: Any, source: str) -> Sketch | None:
    """The sketch in the open file ``f`` when it is laid out as :func:`dumps_sketch` writes it, read STREAM_CHUNK
    samples at a time; None when it is laid out otherwise or is not valid JSON there (the caller then reads it whole,
    and says what is wrong). Every check the whole-file reader makes is made, in the same order, with the same words."""
    header = _written_header(f.readline(), source)
    if header is None:
        return None
    columns, view, info = header
    parts: list[dict[str, np.ndarray]] = []
    pending: list[str] = []
    count = 0

    def parse(lines: list[str], last: bool) -> bool:
        nonlocal count
        text = "".join(lines)
        if not last:
            if not text.endswith(","):
                return False
            text = text[:-1]
        try:
            rows = json.loads("[" + text + "]", parse_constant=_reject_constant)
        except (ValueError, RecursionError):
            return False
        parts.append(_columns(rows, columns, source, count))
        count += len(rows)
        if count > MAX_ROWS:
            raise SketchError(_too_many_rows(source, count))
        return True

    closed = False
    for line in f:
        stripped = line.strip()
        if stripped == "]}":
            closed = True
            break
        pending.append(stripped)
        if len(pending) > STREAM_CHUNK:  # a line held back: the body's last line, unlike the others, has no comma
            if not parse(pending[:STREAM_CHUNK], False):
                return None
            pending = pending[STREAM_CHUNK:]
    if not closed or f.read().strip() or not parse(pending, True) or not count:
        return None
    data = {c: np.concatenate([part.pop(c) for part in parts]) for c in columns}  # each column's chunks freed as it is joined
    return make_sketch(**data, source=source, view=view, info=info)  # type: ignore[arg-type]


def _written_header(first: str, source: str) -> tuple[list[str], Any, dict[str, Any]] | None:
    """The columns, view and info of a sketch whose ``first`` line is laid out as :func:`dumps_sketch` writes it,
    checked as the whole-file reader checks them; None when the line is laid out otherwise or is not valid JSON."""
    if not first.endswith(SAMPLES_OPEN + "\n"):
        return None
    try:
        doc = json.loads(first[: -len(SAMPLES_OPEN) - 1] + "}", parse_constant=_reject_constant)
    except (ValueError, RecursionError):
        return None
    if not isinstance(doc, dict) or "samples" in doc or not isinstance(doc.get("columns"), list):
        return None
    _check_format(doc, source)
    columns, view, info = _header(doc, source)
    assert columns is not None
    return _checked_columns(columns, source), view, info


def _too_many_rows(source: str, rows: int, about: bool = False) -> str:
    return (f"{source}: {'about ' if about else 'over '}{rows:,} samples is more than a sketch may hold ({MAX_ROWS:,}); "
            "record a shorter stroke, or only the part of the motion to retime (--range)")


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def _read_csv(text: str, source: str) -> Sketch:
    reader = csv.reader(io.StringIO(text))
    try:
        rows = [r for r in reader if r and any(cell.strip() for cell in r)]
    except csv.Error as e:
        raise SketchError(f"{source}: not a readable CSV file ({e})") from None
    if not rows:
        raise SketchError(f"{source}: the CSV file is empty; it needs a header row naming t,x,y")
    header, body = rows[0], rows[1:]
    return _from_rows([tuple(c.strip() for c in r) for r in body], header, source)


def dumps_sketch(sketch: Sketch) -> str:
    """The sketch as JSON text (one sample per line, so diffs of recorded sketches stay readable)."""
    doc = sketch.to_dict()
    samples = doc.pop("samples")
    head = json.dumps(doc)[:-1]
    body = ",\n  ".join(json.dumps(s) for s in samples)
    return f'{head}, "samples": [\n  {body}\n]}}\n'


def write_sketch(path: str | os.PathLike[str], sketch: Sketch, *, force: bool = False) -> Path:
    """Write a sketch as JSON (or CSV for a ``.csv`` name), whole or not at all, under the one output
    rule (usdretime.io.atomic.check_output: never to a ``.usd*`` or other non-sketch name)."""
    p = Path(path)
    if p.suffix.lower() == ".csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(sketch.columns())
        w.writerows([[_num(v) for v in row] for row in sketch.rows().tolist()])
        text = buf.getvalue()
    else:
        text = dumps_sketch(sketch)
    atomic_write_text(p, text, force=force)
    return p


def check_sketch_output(path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Refuse, before anything is recorded, a name :func:`write_sketch` would refuse (the one output rule:
    a sketch's extension, no link out of the folder, no existing file without ``force``); the devices call
    this so a wrong ``-o`` is said before the device opens (they use the sketch layer, not io)."""
    p = Path(path)
    check_output(p, "sketch", force=force)
    return p


def atomic_write_text(path: Path, text: str, *, force: bool = False) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename, so it appears whole or not at all
    (:func:`usdretime.io.atomic.write_text`, which also cleans temporaries of dead writers)."""
    write_text(Path(path), text, force=force, kind="sketch")
