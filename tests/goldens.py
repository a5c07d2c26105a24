"""Goldens compared as data: two USD layers match when their structure matches and their numbers agree.

A golden compared as text pins the last bit of floating-point arithmetic (which varies with the numpy
build and the CPU's vector instructions, not with the tool). Here both layers are opened with
``pxr.Sdf.Layer`` and walked spec by spec: prim and property specs, their metadata, the layer's
metadata and customLayerData; strings, tokens, paths and enums must be equal, while every number —
time-sample times and values, defaults, and the record's knots, features and sketch nested in
customLayerData — must agree within ``ABS_TOL`` absolute or ``REL_TOL`` relative
(``math.isclose``). A failure lists each difference by prim path, property and key, e.g.

    /Hop/Ball.xformOp:translate timeSamples[12.0][1]: 3.0000001 != 3.0      (got != expected)

A test only compares. After an intended change the goldens are remade by one explicit command,
``python scripts/update_goldens.py``, which prints every difference and refuses (exit 1, nothing
written) when ``CI`` is set; each golden is also held by its own test to the truth it stands for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pxr import Gf, Sdf

ABS_TOL = 1e-9
"""Absolute tolerance on every number (frames, for times)."""

REL_TOL = 1e-12
"""Relative tolerance on every number."""

LAYER = "<layer>"
"""How the layer's own metadata (the pseudo-root) is named in a difference."""

_LIST_OP_FIELDS = ("isExplicit", "explicitItems", "prependedItems", "appendedItems", "deletedItems", "orderedItems")


def open_layer(layer: Sdf.Layer | str | Path) -> Sdf.Layer:
    """A private copy of the layer at ``layer`` (anonymous: never the registry's cached, possibly stale, one)."""
    if isinstance(layer, Sdf.Layer):
        return layer
    opened = Sdf.Layer.OpenAsAnonymous(str(layer))
    if opened is None:
        raise AssertionError(f"{layer}: cannot be opened as a USD layer")
    return opened


def set_record_fields(layer: Sdf.Layer, placeholders: Mapping[tuple[str, ...], Any]) -> Sdf.Layer:
    """Replace the customLayerData values at each key path (e.g. ``("usdretime", "created")``) that exists.

    The creation time and the shot's path differ per run and per machine; a golden stores placeholders.
    """
    data = _plain(dict(layer.customLayerData))
    for keys, value in placeholders.items():
        d = data
        for k in keys[:-1]:
            d = d.get(k) if isinstance(d, dict) else None
            if d is None:
                break
        if isinstance(d, dict) and keys[-1] in d:
            d[keys[-1]] = value
    layer.customLayerData = data
    return layer


def _plain(v: Any) -> Any:
    """Nested dicts as plain, mutable dicts (VtDictionary values come back as dicts already)."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def layer_differences(
    got: Sdf.Layer | str | Path,
    expected: Sdf.Layer | str | Path,
    *,
    abs_tol: float = ABS_TOL,
    rel_tol: float = REL_TOL,
) -> list[str]:
    """Every difference between two layers, one line each: ``<where> <field><key>: <got> != <expected>``."""
    g, e = open_layer(got), open_layer(expected)
    out: list[str] = []
    cmp = _Comparer(abs_tol, rel_tol, out)

    cmp.value(f"{LAYER} subLayers", list(g.subLayerPaths), list(e.subLayerPaths))
    cmp.value(f"{LAYER} subLayerOffsets", [(o.offset, o.scale) for o in g.subLayerOffsets],
              [(o.offset, o.scale) for o in e.subLayerOffsets])

    gp, ep = _spec_paths(g), _spec_paths(e)
    for path in sorted(gp | ep, key=str):  # the pseudo-root "/" sorts first, then each prim before its properties
        if path not in gp:
            out.append(f"{_where(path)}: expected {_kind(e.GetObjectAtPath(path))} is missing")
        elif path not in ep:
            out.append(f"{_where(path)}: unexpected {_kind(g.GetObjectAtPath(path))}")
        else:
            cmp.spec(path, g.GetObjectAtPath(path), e.GetObjectAtPath(path))
    return out


def assert_layers_match(got: Sdf.Layer | str | Path, expected: Sdf.Layer | str | Path, **tol: float) -> None:
    """Raise AssertionError listing every difference (see ``layer_differences``) when the layers differ."""
    diffs = layer_differences(got, expected, **tol)
    if diffs:
        name = expected if not isinstance(expected, Sdf.Layer) else expected.identifier
        raise AssertionError(f"{len(diffs)} difference(s) from {name} (got != expected, "
                             f"numbers within {ABS_TOL:g} abs / {REL_TOL:g} rel):\n  " + "\n  ".join(diffs))


def check_golden(got_file: str | Path, golden_file: str | Path, placeholders: Mapping[tuple[str, ...], Any] = {}) -> None:
    """Compare the layer ``got_file`` (its run-specific record fields set to ``placeholders``) with a golden; never writes."""
    assert_layers_match(set_record_fields(open_layer(got_file), placeholders), golden_file)


GOLDENS = Path(__file__).resolve().parent / "core" / "goldens"
HOP_PASS = GOLDENS / "hop.pass.usda"
HOP_PLACEHOLDERS = {("usdretime", "created"): "<created>", ("usdretime", "shot"): "<shot>", ("usdretime", "stack", "root"): "<root>"}
HOP_INTENDED = (0.0, 4.0, 13.0, 19.0, 30.0)
"""The hop sketch's timing (frames): the performer meant the keys at 0, 6, 12, 18, 24 to land here."""
HOP_TOLERANCE = 0.1
"""Frames a hop pass key may be from ``HOP_INTENDED`` (0.02 at most when the golden was made)."""


def make_hop_pass(directory: Path) -> Path:
    """``usdretime retime`` on the hop shot and its sketch, the way a user runs it: the pass it wrote in ``directory``."""
    import subprocess
    import sys

    out = directory / "hop.pass.usda"
    p = subprocess.run([sys.executable, "-m", "usdretime.cli", "retime", str(GOLDENS / "hop.usda"), "--target", "/Hop/Ball",
                        "--sketch", str(GOLDENS / "hop.sketch.json"), "-o", str(out), "--root", str(directory / "hop.root.usda")],
                       capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        raise AssertionError(f"usdretime retime on the hop shot exited {p.returncode}: {p.stderr.strip()}")
    return out


def hop_key_times(layer: Sdf.Layer | str | Path) -> list[float]:
    """The time samples of the hop ball's translate in a pass."""
    return sorted(open_layer(layer).ListTimeSamplesForPath("/Hop/Ball.xformOp:translate"))


REMADE = {HOP_PASS: (make_hop_pass, HOP_PLACEHOLDERS)}
"""Every golden layer, with how it is made and the record fields set to placeholders (scripts/update_goldens.py)."""


def _spec_paths(layer: Sdf.Layer) -> set[Sdf.Path]:
    paths: list[Sdf.Path] = []
    layer.Traverse(Sdf.Path.absoluteRootPath, paths.append)
    # target and connection paths (/A.rel[/B]) are walked too; they are compared as the property's list op
    return {p for p in paths if p != Sdf.Path.absoluteRootPath and layer.GetObjectAtPath(p) is not None} | {
        Sdf.Path.absoluteRootPath}


def _where(path: Sdf.Path) -> str:
    return LAYER if path == Sdf.Path.absoluteRootPath else str(path)


def _kind(spec: Any) -> str:
    name = type(spec).__name__.removesuffix("Spec")
    return {"Prim": "prim", "Attribute": "attribute", "Relationship": "relationship"}.get(name, name)


def _key(k: Any) -> str:
    return f".{k}" if isinstance(k, str) and k.isidentifier() else f"[{k!r}]"


class _Comparer:
    def __init__(self, abs_tol: float, rel_tol: float, out: list[str]) -> None:
        self.abs_tol, self.rel_tol, self.out = abs_tol, rel_tol, out

    def spec(self, path: Sdf.Path, g: Any, e: Any) -> None:
        where = _where(path)
        if type(g) is not type(e):
            self.out.append(f"{where}: a {_kind(g)} where a {_kind(e)} was expected")
            return
        gk, ek = self._info_keys(g), self._info_keys(e)
        for k in sorted(gk | ek):
            if k not in gk:
                self.out.append(f"{where} {k}: missing (expected {self._info(e, k)!r})")
                continue
            if k not in ek:
                self.out.append(f"{where} {k}: unexpected (got {self._info(g, k)!r})")
                continue
            gv, ev = self._info(g, k), self._info(e, k)
            if k == "timeSamples":
                self.samples(f"{where} {k}", gv, ev)
            else:
                self.value(f"{where} {k}", gv, ev)
        if isinstance(g, (Sdf.PrimSpec, Sdf.VariantSpec)) or path == Sdf.Path.absoluteRootPath:
            prim_g = g.primSpec if isinstance(g, Sdf.VariantSpec) else g
            prim_e = e.primSpec if isinstance(e, Sdf.VariantSpec) else e
            self.order(f"{where} children order", list(prim_g.nameChildren.keys()), list(prim_e.nameChildren.keys()))
            self.order(f"{where} properties order", list(prim_g.properties.keys()), list(prim_e.properties.keys()))

    def order(self, where: str, g: list[str], e: list[str]) -> None:
        """Children in another order (which children exist is the path walk's to report)."""
        if set(g) == set(e) and g != e:
            self.out.append(f"{where}: {g} != {e}")

    @staticmethod
    def _info_keys(spec: Any) -> set[str]:
        # the pseudo-root's sublayer fields have no Python converter; they are compared from the layer
        return set(spec.ListInfoKeys()) - {"subLayers", "subLayerOffsets"}

    @staticmethod
    def _info(spec: Any, key: str) -> Any:
        return spec.GetInfo(key)

    def samples(self, where: str, g: Mapping[float, Any], e: Mapping[float, Any]) -> None:
        gt, et = sorted(g), sorted(e)
        if len(gt) == len(et):
            pairs = list(zip(gt, et))
            for i, (a, b) in enumerate(pairs):
                self.value(f"{where} times[{i}]", a, b)
        else:
            self.out.append(f"{where}: {len(gt)} samples where {len(et)} were expected")
            pairs, used = [], set()
            for b in et:
                a = next((a for a in gt if a not in used and self._close(a, b)), None)
                if a is None:
                    self.out.append(f"{where}[{b!r}]: missing")
                else:
                    used.add(a)
                    pairs.append((a, b))
            for a in gt:
                if a not in used:
                    self.out.append(f"{where}[{a!r}]: unexpected")
        for a, b in pairs:
            self.value(f"{where}[{b!r}]", g[a], e[b])

    def _close(self, a: float, b: float) -> bool:
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return math.isclose(a, b, rel_tol=self.rel_tol, abs_tol=self.abs_tol)

    def value(self, where: str, g: Any, e: Any) -> None:
        g, e = _normal(g), _normal(e)
        if isinstance(e, dict) and isinstance(g, dict):
            for k in e:
                if k not in g:
                    self.out.append(f"{where}{_key(k)}: missing (expected {e[k]!r})")
                else:
                    self.value(f"{where}{_key(k)}", g[k], e[k])
            for k in g:
                if k not in e:
                    self.out.append(f"{where}{_key(k)}: unexpected (got {g[k]!r})")
        elif isinstance(e, list) and isinstance(g, list):
            if len(g) != len(e):
                self.out.append(f"{where}: {len(g)} items where {len(e)} were expected")
                return
            for i, (a, b) in enumerate(zip(g, e)):
                self.value(f"{where}[{i}]", a, b)
        elif _is_number(g) and _is_number(e):
            if isinstance(g, bool) != isinstance(e, bool) or (isinstance(e, bool) and g != e):
                self.out.append(f"{where}: {g!r} != {e!r}")
            elif not self._close(float(g), float(e)):
                self.out.append(f"{where}: {g!r} != {e!r}")
        elif type(g) is not type(e) or g != e:
            self.out.append(f"{where}: {g!r} != {e!r}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float))


def _normal(v: Any) -> Any:
    """A value as dicts, lists, numbers and comparable scalars: Gf/Vt containers become lists, list ops dicts."""
    if isinstance(v, (str, bytes, bool, int, float, dict)) or v is None:
        return v
    if isinstance(v, (Sdf.Path, Sdf.AssetPath)):
        return v
    if all(hasattr(v, a) for a in _LIST_OP_FIELDS):
        return {a: (getattr(v, a) if a == "isExplicit" else list(getattr(v, a))) for a in _LIST_OP_FIELDS}
    if hasattr(v, "GetReal") and hasattr(v, "GetImaginary"):  # Gf.Quat*: not iterable
        return [v.GetReal(), *v.GetImaginary()]
    if isinstance(v, (Gf.Range1d, Gf.Range1f)):
        return [v.min, v.max]
    if hasattr(v, "min") and hasattr(v, "max") and hasattr(v, "GetSize"):  # Gf.Range2/3
        return [list(v.min), list(v.max)]
    if hasattr(v, "__len__") and hasattr(v, "__getitem__"):  # Vt arrays, Gf vectors and matrices (rows), tuples
        return list(v)
    return v
