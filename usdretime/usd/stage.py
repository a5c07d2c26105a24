"""Opening shots and finding prims, with one clear error for each way it can go wrong."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

from pxr import Sdf, Tf, Usd, UsdGeom

from usdretime.errors import PrimError, ShotError, UsageError
from usdretime.io.atomic import is_regular
from usdretime.usd.named import named_files, walk

LAYER_METADATA = ("timeCodesPerSecond", "framesPerSecond", "upAxis", "metersPerUnit", "defaultPrim")


def open_stage(path: str | os.PathLike[str]) -> Any:
    """Open a USD file as a stage for reading; the user's layers are never saved by this tool."""

    p = Path(path)
    if not p.exists():
        raise ShotError(f"{p}: no such USD file")
    if not p.is_file():
        raise ShotError(f"{p}: not a file; give a .usda, .usdc or .usd shot")
    if not os.access(p, os.R_OK):
        raise ShotError(f"{p}: cannot read the file (permission denied)")
    if not Sdf.FileFormat.FindByExtension(p.suffix.lstrip(".")):
        raise ShotError(f"{p}: '{p.suffix}' is not a USD file extension; give a .usda, .usdc or .usd shot")
    try:
        layer = Sdf.Layer.FindOrOpen(str(p))
    except Tf.ErrorException as e:
        why = usd_message(e, p)
        if why != NOT_UTF8:
            raise ShotError(f"{p}: not a readable USD file ({why})") from None
        raise ShotError(first_bad_utf8(p) or f"{p}: holds text that is not valid UTF-8 (a damaged file); re-export it") from None
    except UnicodeError:
        raise ShotError(first_bad_utf8(p) or f"{p}: holds text that is not valid UTF-8 (a damaged file); re-export it") from None
    if layer is None:
        raise ShotError(f"{p}: not a readable USD file")
    held = check_layer_files(layer)  # noqa: F841 - holds the layers open until the stage has them
    try:
        stage = Usd.Stage.Open(layer)
    except Tf.ErrorException as e:
        raise ShotError(f"{p}: cannot compose the stage ({usd_message(e, p)})") from None
    check_stage(stage, str(p))
    return stage


def check_layer_files(layer: Any) -> list[Any]:
    """Refuse, before USD opens it, any layer this one names (sublayers, references, payloads, value clips,
    packages, expression-variable and search-path assets, and so on down: :mod:`usdretime.usd.named`) that is
    not a regular file: a FIFO would block the open forever, a device or folder is no layer. Returns the
    layers opened on the way (hold them: the stage then finds them open)."""
    held: list[Any] = []
    for _ in walk(layer, held=held):
        pass
    return held


def check_stage(stage: Any, source: str) -> None:
    """Refuse stage metadata that would make retiming meaningless (e.g. ``timeCodesPerSecond`` of 0)."""
    tcps = stage.GetTimeCodesPerSecond()
    if not math.isfinite(tcps) or tcps <= 0:
        raise ShotError(f"{source}: timeCodesPerSecond is {tcps:g}; it must be a positive number")


NOT_UTF8 = "it holds text that is not valid UTF-8"
_USD_ERROR = re.compile(r"Error in '[^']*' at line \d+ in file \S+ : ")
_AT = re.compile(r"^'?(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<what>.*?)'?$", re.S)


def usd_message(e: BaseException, path: Path | None = None) -> str:
    """USD's own words for an error, in one line: a parse error as 'line L, column C: what' (its file named
    when it is not ``path``, the file the caller names itself); text that is not UTF-8 found and placed."""
    try:
        text = str(e)
    except UnicodeError:
        return NOT_UTF8
    parts = [p.strip().strip("'").strip() for p in _USD_ERROR.split(text)]
    messages = [" ".join(p.split()) for p in parts if p.strip("' \n\t")]
    if not messages:
        return _first_line(e)
    first = messages[0]
    m = _AT.match(first)
    if m:
        where = "" if path is not None and os.path.realpath(m.group("file")) == os.path.realpath(path) else f"{m.group('file')} "
        return f"{where}line {m.group('line')}, column {m.group('col')}: {m.group('what')}"[:300]
    return first[:300]


def first_bad_utf8(path: str | os.PathLike[str]) -> str:
    """'FILE: line L, column C holds bytes that are not UTF-8 ...' for the first text USD file among ``path``
    and the layers it names whose bytes are not UTF-8; '' when there is none (or ``path`` is no USD file)."""
    p = Path(path)
    if p.suffix.lower() not in (".usda", ".usd", ".usdc", ".usdz") or not is_regular(p):
        return ""
    for f in named_files(p):
        if not f.lower().endswith((".usda", ".usd")) or not is_regular(f):
            continue
        try:
            data = Path(f).read_bytes()
        except OSError:
            continue
        where = "" if data.startswith(b"PXR-USDC") else _bad_utf8_at(data)
        if where:
            return f"{f}: {where} holds bytes that are not UTF-8 text (USD reads only UTF-8); re-save the file as UTF-8"
    if p.suffix.lower() == ".usdz":
        return _bad_utf8_in_package(p) or f"{p}: the package holds text that is not valid UTF-8 (a damaged usdz); re-export it"
    return ""


def _bad_utf8_in_package(p: Path) -> str:
    """first_bad_utf8 for the text layers inside a usdz (a zip of stored files)."""
    import zipfile

    try:
        with zipfile.ZipFile(p) as z, open(p, "rb") as f:
            for info in z.infolist():
                if not info.filename.lower().endswith(".usda") or info.compress_type != zipfile.ZIP_STORED or info.file_size > 1 << 30:
                    continue
                # read as USD does, from the stored bytes (a damaged entry fails zipfile's CRC check)
                f.seek(info.header_offset)
                head = f.read(30)
                start = info.header_offset + 30 + int.from_bytes(head[26:28], "little") + int.from_bytes(head[28:30], "little")
                f.seek(start)
                where = _bad_utf8_at(f.read(info.file_size))
                if where:
                    return f"{p}[{info.filename}]: {where} holds bytes that are not UTF-8 text (a damaged usdz); re-export it"
    except (OSError, zipfile.BadZipFile, ValueError):
        pass
    return ""


def _bad_utf8_at(data: bytes) -> str:
    """'line L, column C' of the first bytes of ``data`` that are not UTF-8; '' when all are."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        col = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1
        return f"line {line}, column {col}"
    return ""


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    for line in text:
        line = line.strip()
        if line and not line.startswith(("Error in", "Traceback")):
            return line[:200]
    return "unknown error"


def get_prim(stage: Any, path: str, what: str = "prim") -> Any:
    """The prim at ``path``, or a clear error for bad syntax or a path that names nothing."""

    if not isinstance(path, str) or not Sdf.Path.IsValidPathString(path) or not path.startswith("/"):
        raise UsageError(f"{what} {path!r} is not an absolute prim path (like /World/Ball)")
    sdf_path = Sdf.Path(path)
    if sdf_path == Sdf.Path.absoluteRootPath:
        raise UsageError(f"{what} '/' is the stage's root (the pseudo-root), not a prim; name a prim under it, like /World")
    if not sdf_path.IsPrimPath():
        raise UsageError(f"{what} {path!r} names a property, not a prim")
    prim = stage.GetPrimAtPath(sdf_path)
    if not prim or not prim.IsValid():
        raise PrimError(f"{what} {path}: no such prim in {_stage_name(stage)}")
    return prim


def _stage_name(stage: Any) -> str:
    ident = stage.GetRootLayer().identifier
    return Path(ident).name if ident else "the stage"


def shot_metadata(stage: Any) -> dict[str, Any]:
    """The root layer's metadata that every layer the tool writes must copy (DESIGN.md)."""

    root = stage.GetRootLayer()
    meta: dict[str, Any] = {
        "timeCodesPerSecond": stage.GetTimeCodesPerSecond(),
        "framesPerSecond": stage.GetFramesPerSecond(),
        "upAxis": str(UsdGeom.GetStageUpAxis(stage)),
        "metersPerUnit": UsdGeom.GetStageMetersPerUnit(stage),
    }
    if root.defaultPrim:
        meta["defaultPrim"] = root.defaultPrim
    return meta


def apply_metadata(layer: Any, meta: dict[str, Any]) -> None:
    """Write shot metadata onto a new layer (pseudo-root fields)."""
    layer.timeCodesPerSecond = float(meta["timeCodesPerSecond"])
    layer.framesPerSecond = float(meta["framesPerSecond"])
    if meta.get("defaultPrim"):
        layer.defaultPrim = meta["defaultPrim"]
    layer.pseudoRoot.SetInfo("upAxis", meta["upAxis"])
    layer.pseudoRoot.SetInfo("metersPerUnit", float(meta["metersPerUnit"]))
