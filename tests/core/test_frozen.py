"""``@frozen_dataclass`` behaves as ``@dataclass(frozen=True)``: the same methods, made without exec.

Random classes (required fields, defaults, factories, fields left out of ``__init__``, ``repr``/``compare``/
``hash`` options, a ``__post_init__``) are made both ways and used the same ways: construction with random
arguments (the same error, word for word, when it fails), repr, equality, hash, assignment and deletion,
``replace``, ``asdict``, ``fields``, the signature and the docstring.
"""

from __future__ import annotations

import dataclasses
import inspect
from dataclasses import FrozenInstanceError, dataclass, field
from typing import Any, Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usdretime.frozen import frozen_dataclass

KINDS = ("required", "default", "factory", "late_default", "late_factory", "late_post")


@st.composite
def specs(draw: st.DrawFn) -> dict[str, Any]:
    n = draw(st.integers(0, 5))
    fields = [
        {
            "kind": draw(st.sampled_from(KINDS)),
            "repr": draw(st.booleans()),
            "compare": draw(st.booleans()),
            "hash": draw(st.sampled_from((None, True, False))),
            "default": draw(st.integers(-3, 3)),
        }
        for _ in range(n)
    ]
    return {"fields": fields, "doc": draw(st.booleans()), "eq": draw(st.booleans())}


def make(spec: dict[str, Any], decorate: Callable[[type], type]) -> type:
    """The class ``spec`` describes, made by ``decorate``."""
    ns: dict[str, Any] = {"__annotations__": {}, "__qualname__": "Made", "__module__": __name__}
    late_post = []
    for i, f in enumerate(spec["fields"]):
        name = f"f{i}"
        ns["__annotations__"][name] = "int"
        opts = {"repr": f["repr"], "compare": f["compare"], "hash": f["hash"]}
        kind = f["kind"]
        if kind == "default":
            ns[name] = field(default=f["default"], **opts)
        elif kind == "factory":
            ns[name] = field(default_factory=tuple, **opts)
        elif kind == "late_default":
            ns[name] = field(init=False, default=f["default"], **opts)
        elif kind == "late_factory":
            ns[name] = field(init=False, default_factory=tuple, **opts)
        elif kind == "late_post":
            ns[name] = field(init=False, **opts)
            late_post.append(name)
        else:
            ns[name] = field(**opts)
    if late_post:
        def __post_init__(self: Any) -> None:
            for k in late_post:
                object.__setattr__(self, k, 7)

        ns["__post_init__"] = __post_init__
    if spec["doc"]:
        ns["__doc__"] = "A made class."
    return decorate(type("Made", (), ns))


def outcome(fn: Callable[[], Any]) -> tuple[str, Any]:
    try:
        return ("ok", fn())
    except Exception as e:  # the same exception type and message, both ways
        return (type(e).__name__, str(e))


@settings(max_examples=300, deadline=None)
@given(spec=specs(), data=st.data())
def test_a_frozen_dataclass_behaves_as_dataclass_frozen_true(spec: dict[str, Any], data: st.DataObject) -> None:
    ours = outcome(lambda: make(spec, frozen_dataclass(eq=spec["eq"])))
    theirs = outcome(lambda: make(spec, dataclass(frozen=True, eq=spec["eq"])))
    assert ours[0] == theirs[0]
    if ours[0] != "ok":
        assert ours == theirs  # a required field after a defaulted one: the same TypeError
        return
    A, B = ours[1], theirs[1]
    assert [f.name for f in dataclasses.fields(A)] == [f.name for f in dataclasses.fields(B)]
    assert str(inspect.signature(A)) == str(inspect.signature(B))
    assert A.__doc__ == B.__doc__
    assert A.__match_args__ == B.__match_args__
    assert (A.__hash__ is object.__hash__) == (B.__hash__ is object.__hash__)

    names = [f"f{i}" for i in range(len(spec["fields"]))] + ["nope"]
    for _ in range(3):
        n_pos = data.draw(st.integers(0, len(names)))
        pos = data.draw(st.lists(st.integers(-3, 3), min_size=n_pos, max_size=n_pos))
        kw = data.draw(st.dictionaries(st.sampled_from(names), st.integers(-3, 3), max_size=3))
        a, b = outcome(lambda: A(*pos, **kw)), outcome(lambda: B(*pos, **kw))
        assert a[0] == b[0]
        if a[0] != "ok":
            assert a[1] == b[1]
            continue
        x, y = a[1], b[1]
        assert outcome(lambda: repr(x)) == outcome(lambda: repr(y))
        assert outcome(lambda: dataclasses.asdict(x)) == outcome(lambda: dataclasses.asdict(y))
        assert outcome(lambda: hash(x))[0] == outcome(lambda: hash(y))[0]
        if spec["eq"]:
            assert outcome(lambda: hash(x)) == outcome(lambda: hash(y))
        x2, y2 = outcome(lambda: A(*pos, **kw))[1], outcome(lambda: B(*pos, **kw))[1]
        assert outcome(lambda: x == x2) == outcome(lambda: y == y2)
        assert (x == y) is False  # different classes: NotImplemented both ways, then identity
        for name in names:
            assert outcome(lambda: setattr(x, name, 1)) == outcome(lambda: setattr(y, name, 1))
            assert outcome(lambda: delattr(x, name)) == outcome(lambda: delattr(y, name))
        change = data.draw(st.dictionaries(st.sampled_from(names), st.integers(-3, 3), max_size=2))
        rx, ry = outcome(lambda: dataclasses.replace(x, **change)), outcome(lambda: dataclasses.replace(y, **change))
        assert rx[0] == ry[0]
        if rx[0] == "ok":
            assert repr(rx[1]).replace("Made", "") == repr(ry[1]).replace("Made", "")
        else:
            assert rx[1] == ry[1]


def test_assigning_to_a_frozen_dataclass_field_raises_frozen_instance_error() -> None:
    @frozen_dataclass
    class P:
        """A point."""

        x: int
        y: int = 2

    p = P(1)
    with pytest.raises(FrozenInstanceError, match="cannot assign to field 'x'"):
        p.x = 3  # type: ignore[misc]
    assert (p, hash(p), repr(p)) == (P(1, 2), hash((1, 2)), "test_assigning_to_a_frozen_dataclass_field_raises_frozen_instance_error.<locals>.P(x=1, y=2)")
    assert dataclasses.replace(p, y=5) == P(1, 5)


@pytest.mark.parametrize(
    "body",
    [
        "x: ClassVar[int] = 1",
        "x: InitVar[int] = 1",
        "x: int = field(default=1, kw_only=True)",
    ],
    ids=["classvar", "initvar", "kw_only"],
)
def test_what_frozen_dataclass_does_not_take_is_refused_when_the_class_is_made(body: str) -> None:
    src = f"@frozen_dataclass\nclass C:\n    {body}\n"
    ns = {"frozen_dataclass": frozen_dataclass, "field": field, "ClassVar": __import__("typing").ClassVar,
          "InitVar": dataclasses.InitVar}
    with pytest.raises(TypeError, match="frozen_dataclass takes no"):
        exec(compile(src, "made", "exec", dont_inherit=True), ns)  # annotations evaluated: the real ClassVar, InitVar


def test_a_frozen_dataclass_base_is_refused() -> None:
    @frozen_dataclass
    class Base:
        """A base."""

        x: int

    with pytest.raises(TypeError, match="takes no dataclass base"):
        @frozen_dataclass
        class Child(Base):
            """A child."""

            y: int
