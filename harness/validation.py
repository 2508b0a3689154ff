"""TOML tables on pydantic: strict models whose errors read like the harness's own.

A spec that is more than a flat dataclass (a name-or-table entry, a tagged
union of distributions) is declared as pydantic models (``Table`` subclasses)
and checked with ``validate``; the first problem is one ``ConfigError``
naming the file and the dotted key path, worded as ``harness.config`` words
it for the dataclass specs::

    quick.toml: campaign.episods: unknown key (did you mean 'episodes'?)
    quick.toml: campaign.params.occlusion.choice: out of range: 0.95 (must be <= 0.9)

Conventions of the models built on this module:

- ``Table`` forbids unknown keys and names the closest known one.
- Scalars are strict (no "3" for 3; an integer is accepted for a float and
  becomes one); floats are finite.
- ``field_type(cls, name)`` is the pydantic type of one field of a
  ``spec_field`` dataclass: its range and choices become constraints, its
  ``doc`` the description, so a dataclass stays the one source of its limits.
- A union member's tag is written ``<tag>``; tags are left out of the path.
- A validator that rejects a value raises ``fail(message, at=key)``: ``at``
  names the key of the table the message is about.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictInt,
    StrictStr,
    ValidationError,
    model_validator,
)
from pydantic_core import PydanticCustomError

from harness.config import ConfigError

#: a finite number; an integer is accepted and becomes a float
FiniteFloat = Annotated[float, Field(strict=True, allow_inf_nan=False)]


def fail(message: str, at: str | int | None = None) -> PydanticCustomError:
    """The error a validator raises: ``message`` as it is, about key ``at`` of
    the value being validated (None: the value itself)."""
    return PydanticCustomError("harness", message, {"at": at})


def did_you_mean(word: str, known: typing.Iterable[str], otherwise: str = "") -> str:
    """' (did you mean 'x'?)' for the closest known word, else ``otherwise``."""
    hint = difflib.get_close_matches(str(word), [str(k) for k in known], n=1)
    return f" (did you mean {hint[0]!r}?)" if hint else otherwise


class Table(BaseModel):
    """A TOML table: unknown keys are an error that names the closest known
    key (or ``unknown_hint``, where none is close); a missing table that is
    required is "missing required table"."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    unknown_hint: ClassVar[str] = ""

    @classmethod
    def known_keys(cls) -> typing.Iterable[str]:
        """The keys this table admits (its fields; a table built for the keys a document sets admits more)."""
        return cls.model_fields

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = cls.known_keys()
            for key in data:
                if key not in known:
                    raise fail(f"unknown key{did_you_mean(key, known, cls.unknown_hint)}", at=key)
            for key, f in cls.model_fields.items():
                if f.is_required() and key not in data and isinstance(f.annotation, type) \
                        and issubclass(f.annotation, Table):
                    raise fail("missing required table", at=key)
        return data


def choice_of(values: typing.Iterable[Any], base: Any = StrictStr) -> Any:
    """A value that must be one of ``values`` (its message suggests the closest)."""
    allowed = tuple(values)

    def check(v):
        if v not in allowed:
            raise fail(f"unknown value {v!r}; choose from {', '.join(map(str, allowed))}{did_you_mean(v, allowed)}")
        return v

    return Annotated[base, AfterValidator(check), Field(json_schema_extra={"enum": list(allowed)})]


def _scalar(tp: Any) -> Any:
    """The strict pydantic type of a dataclass field's annotation (Optional dropped:
    TOML has no null)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return _scalar(args[0])
    if typing.get_origin(tp) is Literal:
        return choice_of(typing.get_args(tp), Any)
    return {float: FiniteFloat, int: StrictInt, bool: StrictBool, str: StrictStr}.get(tp, tp)


def field_type(cls: type, name: str) -> Any:
    """The pydantic type of field ``name`` of ``spec_field`` dataclass ``cls``:
    its Python type, strict, with the field's range and choices as constraints
    and its doc as description."""
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    meta = f.metadata
    tp = _scalar(typing.get_type_hints(cls)[name])
    if meta.get("choices") is not None:
        tp = choice_of(meta["choices"], tp)
    limits = {}
    if meta.get("lo") is not None:
        limits["gt" if meta.get("lo_open") else "ge"] = meta["lo"]
    if meta.get("hi") is not None:
        limits["lt" if meta.get("hi_open") else "le"] = meta["hi"]
    return Annotated[tp, Field(description=meta.get("doc") or None, **limits)]


class DataclassTable(Table):
    """A Table made by ``table_of`` from a dataclass (``dataclass_type``)."""

    dataclass_type: ClassVar[type]

    def build(self) -> Any:
        """The dataclass of these values."""
        return self.dataclass_type(**{k: getattr(self, k) for k in type(self).model_fields})

    @model_validator(mode="after")
    def _post_init(self):
        try:  # the dataclass's own __post_init__ checks
            self.build()
        except (ValueError, TypeError) as e:
            raise fail(str(e)) from None
        return self


def table_of(cls: type) -> type[DataclassTable]:
    """A Table with the fields of ``spec_field`` dataclass ``cls`` (scalars
    only), its defaults and limits; ``.build()`` gives the dataclass, whose
    ``__post_init__`` checks run as part of validation."""
    annotations, defaults = {}, {}
    for f in dataclasses.fields(cls):
        annotations[f.name] = field_type(cls, f.name)
        if f.default is not dataclasses.MISSING:
            defaults[f.name] = f.default
    return type(f"{cls.__name__}Table", (DataclassTable,),
                {"__annotations__": annotations, "__doc__": cls.__doc__, "__module__": cls.__module__,
                 "dataclass_type": cls, **defaults})


# pydantic error type -> today's wording (harness.config): "expected ..., got <type> <value>"
_EXPECTED = {
    "int_type": "an integer", "float_type": "a number", "bool_type": "true or false", "string_type": "a string",
    "list_type": "a list", "tuple_type": "a list", "dict_type": "a table", "model_type": "a table",
}
_BOUNDS = {"greater_than_equal": ("ge", ">="), "greater_than": ("gt", ">"),
           "less_than_equal": ("le", "<="), "less_than": ("lt", "<")}
RANGE_ERRORS = frozenset(_BOUNDS)


def _shown(value: Any, bound: Any) -> Any:
    """The value as the harness shows it: an integer given for a float is a float."""
    if isinstance(bound, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def message(err: dict) -> str:
    """Today's wording of one pydantic error (``ValidationError.errors()`` item)."""
    kind, value, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    if kind in _EXPECTED:
        return f"expected {_EXPECTED[kind]}, got {type(value).__name__} {value!r}"
    if kind == "finite_number":
        return f"must be finite, got {value!r}"
    if kind in _BOUNDS:
        key, op = _BOUNDS[kind]
        return f"out of range: {_shown(value, ctx[key])!r} (must be {op} {ctx[key]})"
    if kind == "missing":
        return "missing required key"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    return err["msg"]


def dotted(loc: typing.Sequence[str | int], prefix: str = "") -> str:
    """``('campaign', 'sites', 1)`` -> ``campaign.sites[1]``; union tags (``<tag>``) left out."""
    out = prefix
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not (part.startswith("<") and part.endswith(">")):
            out = f"{out}.{part}" if out else part
    return out


def config_error(e: ValidationError, source: str, path: str = "") -> ConfigError:
    """The ConfigError of the first problem in ``e``; ``path`` prefixes its location."""
    err = e.errors(include_url=False)[0]
    loc = list(err["loc"])
    at = (err.get("ctx") or {}).get("at")
    if at is not None:
        loc.append(at)
    elif (err["type"] in RANGE_ERRORS or err["type"] == "harness") and loc and isinstance(loc[-1], int) \
            and any(isinstance(p, str) and p.startswith("<") for p in loc):
        # a value of a distribution's list (choice, grid, uniform bounds) out of
        # its parameter's range is named by the list, as the harness always has
        loc.pop()
    return ConfigError(source, dotted(loc, path) or "<root>", message(err))


def validate(model: type[BaseModel], data: Any, source: str = "<spec>", path: str = "") -> Any:
    """``model`` validated from ``data`` (a parsed TOML table); any problem is
    one ConfigError at ``source: path.key``."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise config_error(e, source, path) from None


def bounds(cls: type, name: str) -> tuple[float, float]:
    """(lo, hi) of a numeric ``spec_field``, -inf / inf where open-ended."""
    meta = {f.name: f for f in dataclasses.fields(cls)}[name].metadata
    lo, hi = meta.get("lo"), meta.get("hi")
    return (-math.inf if lo is None else lo, math.inf if hi is None else hi)
