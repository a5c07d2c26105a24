"""``@frozen_dataclass``: ``@dataclass(frozen=True)`` with its methods made without ``exec``.

Written by hand on purpose: ``dataclasses`` writes each class's ``__init__``, ``__repr__``,
``__eq__``, ``__hash__``, ``__setattr__`` and ``__delattr__`` as source text and compiles it, ~0.75 ms
a class on Python 3.11-3.13. The core's 52 frozen results made that ~30 ms (170 M of the 450 M
instructions a ``retime`` of the ball runs above ``import pxr.Usd, numpy``), at every start of every
command. Here ``dataclasses`` still reads the class (fields, defaults, ``field()`` options, the checks
on mutable defaults, ``__match_args__``), so ``fields``, ``replace``, ``asdict`` and ``is_dataclass``
work unchanged; the six methods are closures over its fields, with the same behaviour
(tests/core/test_frozen.py compares them with ``dataclass(frozen=True)`` on random classes).

What it does not take (``InitVar``, ``ClassVar``, ``kw_only``, ``order``, ``slots``, a base class with
fields) is refused when the class is made, never half-supported.
"""

from __future__ import annotations

import dataclasses
import inspect
import reprlib
from typing import Any, Callable, TypeVar, dataclass_transform, overload

T = TypeVar("T")

_MISSING = dataclasses.MISSING


class _Factory:
    """How a default made by a factory shows in the signature, as dataclasses shows it."""

    def __repr__(self) -> str:
        return "<factory>"


_FACTORY = _Factory()


@overload
def frozen_dataclass(cls: type[T], /) -> type[T]: ...


@overload
def frozen_dataclass(*, eq: bool = True) -> Callable[[type[T]], type[T]]: ...


@dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field, dataclasses.Field))
def frozen_dataclass(cls: type[T] | None = None, /, *, eq: bool = True) -> Any:
    """``@dataclass(frozen=True)`` (``eq=False``: identity equality and hash, as there)."""

    def wrap(c: type[T]) -> type[T]:
        return _make(c, eq)

    return wrap if cls is None else wrap(cls)


def _make(cls: Any, eq: bool) -> Any:
    bases = [b.__qualname__ for b in cls.__mro__[1:] if "__dataclass_fields__" in b.__dict__]
    if bases:
        raise TypeError(f"{cls.__qualname__}: frozen_dataclass takes no dataclass base ({bases[0]})")
    for name in ("__setattr__", "__delattr__"):
        if name in cls.__dict__:
            raise TypeError(f"Cannot overwrite attribute {name} in class {cls.__name__}")
    documented = bool(cls.__dict__.get("__doc__"))
    # dataclasses reads the fields and writes no method: init, repr and eq off, not frozen (that would add two)
    cls = dataclasses.dataclass(cls, init=False, repr=False, eq=False)
    fields = dataclasses.fields(cls)
    if len(fields) != len(cls.__dict__["__dataclass_fields__"]):  # fields() leaves out ClassVar and InitVar pseudo-fields
        raise TypeError(f"{cls.__qualname__}: frozen_dataclass takes no ClassVar or InitVar")
    for f in fields:
        if f.kw_only is True:
            raise TypeError(f"{cls.__qualname__}.{f.name}: frozen_dataclass takes no kw_only field")
    _set(cls, "__init__", _init(cls, fields))
    if not documented:  # as dataclasses writes it, from the __init__ it would have made
        cls.__doc__ = cls.__name__ + str(inspect.signature(cls)).replace(" -> None", "")
    _set(cls, "__repr__", _repr(cls, tuple(f.name for f in fields if f.repr)))
    if eq:
        compared = tuple(f.name for f in fields if f.compare)
        hashed = tuple(f.name for f in fields if (f.compare if f.hash is None else f.hash))
        _set(cls, "__eq__", _eq(cls, compared))
        if "__hash__" not in cls.__dict__ or cls.__dict__["__hash__"] is None:  # None: what a class with __eq__ gets
            h = _hash(cls, hashed)
            h.__qualname__ = f"{cls.__qualname__}.__hash__"
            type.__setattr__(cls, "__hash__", h)
    names = frozenset(f.name for f in fields)
    type.__setattr__(cls, "__setattr__", _frozen_setattr(cls, names))
    type.__setattr__(cls, "__delattr__", _frozen_delattr(cls, names))
    return cls


def _set(cls: type, name: str, fn: Callable[..., Any]) -> None:
    """Add ``fn`` as ``name`` unless the class defines its own (as dataclasses does)."""
    if name in cls.__dict__:
        return
    fn.__qualname__ = f"{cls.__qualname__}.{name}"
    fn.__name__ = name
    setattr(cls, name, fn)


def _init(cls: type, fields: tuple[dataclasses.Field[Any], ...]) -> Callable[..., None]:  # noqa: C901 - builds the generated __init__ in one closure, for start-up speed
    params = [f for f in fields if f.init]
    names = tuple(f.name for f in params)
    allowed = frozenset(names)
    seen_default = False
    for f in params:
        has_default = f.default is not _MISSING or f.default_factory is not _MISSING
        if seen_default and not has_default:
            raise TypeError(f"non-default argument {f.name!r} follows default argument")
        seen_default = seen_default or has_default
    # per field, in declaration order: (name, passed as an argument, default, factory)
    plan = tuple((f.name, f.init, f.default, f.default_factory) for f in fields)
    post_init = hasattr(cls, "__post_init__")
    qual = f"{cls.__qualname__}.__init__"
    n = len(names)
    setattr_ = object.__setattr__

    required = frozenset(f.name for f in params if f.default is _MISSING and f.default_factory is _MISSING)
    takes = f"{n + 1}" if len(required) == n else f"from {len(required) + 1} to {n + 1}"

    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:  # noqa: C901 - every record's constructor: inline checks, no helper calls, for start-up speed
        # the checks in the order Python makes them for a function, so each error reads as dataclasses' would
        for k in kwargs:
            if k not in allowed:
                raise TypeError(f"{qual}() got an unexpected keyword argument {k!r}")
            if names.index(k) < len(args):
                raise TypeError(f"{qual}() got multiple values for argument {k!r}")
        if len(args) > n:
            raise TypeError(f"{qual}() takes {takes} positional argument{'s' if n else ''} but {len(args) + 1} were given")
        nargs, i = len(args), 0  # i: the next init field's place among the positional arguments
        for name, is_arg, default, factory in plan:
            if is_arg:
                i += 1
                if i <= nargs:
                    setattr_(self, name, args[i - 1])
                    continue
                if name in kwargs:
                    setattr_(self, name, kwargs[name])
                    continue
            if default is not _MISSING:
                setattr_(self, name, default)
            elif factory is not _MISSING:
                setattr_(self, name, factory())
            elif is_arg:
                given = set(names[:nargs]) | set(kwargs)
                missing = [repr(m) for m in names if m not in given and m in required]
                listed = missing[0] if len(missing) == 1 else ", ".join(missing[:-1]) + ("," if len(missing) > 2 else "") + " and " + missing[-1]
                raise TypeError(f"{qual}() missing {len(missing)} required positional argument{'s' if len(missing) > 1 else ''}: {listed}")
        if post_init:
            self.__post_init__()

    __init__.__signature__ = inspect.Signature(  # type: ignore[attr-defined]  # what inspect and help show
        [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
        + [inspect.Parameter(f.name, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                             default=f.default if f.default is not _MISSING else
                             (inspect.Parameter.empty if f.default_factory is _MISSING else _FACTORY),
                             annotation=f.type) for f in params],
        return_annotation=None,
    )
    return __init__


def _repr(cls: type, shown: tuple[str, ...]) -> Callable[[Any], str]:
    @reprlib.recursive_repr()
    def __repr__(self: Any) -> str:
        return f"{self.__class__.__qualname__}(" + ", ".join(f"{k}={getattr(self, k)!r}" for k in shown) + ")"

    return __repr__


def _eq(cls: type, compared: tuple[str, ...]) -> Callable[[Any, Any], Any]:
    def __eq__(self: Any, other: Any) -> Any:
        if other.__class__ is self.__class__:
            return tuple([getattr(self, k) for k in compared]) == tuple([getattr(other, k) for k in compared])
        return NotImplemented

    return __eq__


def _hash(cls: type, hashed: tuple[str, ...]) -> Callable[[Any], int]:
    def __hash__(self: Any) -> int:
        return hash(tuple([getattr(self, k) for k in hashed]))

    return __hash__


def _frozen_setattr(cls: Any, names: frozenset[str]) -> Callable[[Any, str, Any], None]:
    def __setattr__(self: Any, name: str, value: Any) -> None:
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    __setattr__.__qualname__ = f"{cls.__qualname__}.__setattr__"
    return __setattr__


def _frozen_delattr(cls: Any, names: frozenset[str]) -> Callable[[Any, str], None]:
    def __delattr__(self: Any, name: str) -> None:
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    __delattr__.__qualname__ = f"{cls.__qualname__}.__delattr__"
    return __delattr__
