"""Typed specs: dataclasses loaded from TOML with strict validation.

Every spec in the harness is a dataclass whose fields carry their type, unit
(in the name or docstring) and allowed range. ``from_dict`` builds one from a
parsed TOML table; an unknown key, a wrong type or an out-of-range value raises
one ``ConfigError`` naming the file and the dotted key path, e.g.::

    quick.toml: campaign.wind.sped: unknown key (did you mean 'speed'?)

Range and choice limits are declared with ``spec_field``::

    @dataclass
    class WindSpec:
        speed_mps: float = spec_field(0.0, lo=0.0, hi=20.0, doc="mean wind speed, m/s")
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import functools
import hashlib
import json
import math
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

from harness.errors import HarnessError

T = TypeVar("T")


class ConfigError(HarnessError, ValueError):
    """A bad spec: names the source file, the dotted key path and what is wrong."""

    def __init__(self, source: str, path: str, message: str):
        self.source, self.path, self.message = source, path, message
        where = f"{source}: {path}" if path else source
        super().__init__(f"{where}: {message}")


def spec_field(
    default: Any = dataclasses.MISSING,
    *,
    default_factory: Any = dataclasses.MISSING,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: typing.Iterable[Any] | None = None,
    doc: str = "",
    since: str = "",
) -> Any:
    """A dataclass field with validation limits (inclusive unless *_open).
    ``since``: the feature that added it (HASH_SINCE: out of hashes at its default)."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc}
    if since:
        meta[HASH_SINCE] = since
    if choices is not None:
        meta["choices"] = tuple(choices)
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp).replace("typing.", ""))


def _got(value: Any) -> str:
    """How an error names the value it was given: its type and repr."""
    return f"{type(value).__name__} {value!r}"


def _coerce(value: Any, tp: Any, source: str, path: str) -> Any:
    """``value`` checked against (and converted to) type hint ``tp``; a
    ConfigError at ``path`` if it does not fit."""
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        return _coerce_union(value, tp, source, path)
    if origin is Literal:
        allowed = get_args(tp)
        if value not in allowed:
            raise ConfigError(source, path, f"must be one of {', '.join(map(repr, allowed))}, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, dict):
            raise ConfigError(source, path, f"expected a table, got {_got(value)}")
        return from_dict(tp, value, source=source, path=path)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        try:
            return tp(value)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in tp)
            raise ConfigError(source, path, f"must be one of {allowed}, got {value!r}") from None
    if origin in (list, tuple):
        return _coerce_sequence(value, tp, source, path)
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(source, path, f"expected a table, got {_got(value)}")
        kt, vt = get_args(tp) or (str, Any)
        return {k: _coerce(v, vt, source, _join(path, k)) for k, v in value.items()}
    return _coerce_scalar(value, tp, source, path)


def _coerce_union(value: Any, tp: Any, source: str, path: str) -> Any:
    """The first member of union ``tp`` that ``value`` fits (None for an
    Optional); a lone member's own error, or one naming every member."""
    args = get_args(tp)
    if value is None and type(None) in args:
        return None
    errors = []
    for arg in args:
        if arg is type(None):
            continue
        try:
            return _coerce(value, arg, source, path)
        except ConfigError as e:
            errors.append(e)
    if len(errors) == 1:
        raise errors[0]
    names = " or ".join(_type_name(a) for a in args if a is not type(None))
    raise ConfigError(source, path, f"expected {names}, got {_got(value)}")


def _coerce_sequence(value: Any, tp: Any, source: str, path: str) -> Any:
    """A list or tuple hint: a fixed-length tuple item by item, otherwise every
    item against the one item type; a TOML array either way."""
    if not isinstance(value, (list, tuple)):
        raise ConfigError(source, path, f"expected a list, got {_got(value)}")
    origin, args = get_origin(tp), get_args(tp)
    if origin is tuple and args and args[-1] is not Ellipsis:
        if len(value) != len(args):
            raise ConfigError(source, path, f"expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(v, a, source, _join(path, i)) for i, (v, a) in enumerate(zip(value, args)))
    item = args[0] if args else Any
    items = [_coerce(v, item, source, _join(path, i)) for i, v in enumerate(value)]
    return tuple(items) if origin is tuple else items


def _coerce_scalar(value: Any, tp: Any, source: str, path: str) -> Any:
    """float (finite; an int becomes a float), int, bool, str (no bool passes
    for a number), or any other class by isinstance."""
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(source, path, f"expected a number, got {_got(value)}")
        if not math.isfinite(float(value)):
            raise ConfigError(source, path, f"must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(source, path, f"expected an integer, got {_got(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(source, path, f"expected true or false, got {_got(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(source, path, f"expected a string, got {_got(value)}")
        return value
    if isinstance(tp, type) and not isinstance(value, tp):
        raise ConfigError(source, path, f"expected {tp.__name__}, got {_got(value)}")
    return value


def _check_limits(value: Any, meta: typing.Mapping, source: str, path: str) -> None:
    choices = meta.get("choices")
    if choices is not None:
        vals = value if isinstance(value, (list, tuple)) else [value]
        for v in vals:
            if v not in choices:
                hint = difflib.get_close_matches(str(v), [str(c) for c in choices], n=1)
                extra = f" (did you mean {hint[0]!r}?)" if hint else ""
                raise ConfigError(source, path, f"unknown value {v!r}; choose from {', '.join(map(str, choices))}{extra}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is None and hi is None:
        return
    vals = value if isinstance(value, (list, tuple)) else [value]
    for v in vals:
        if v is None or not isinstance(v, (int, float)):
            continue
        if lo is not None and (v <= lo if meta.get("lo_open") else v < lo):
            op = ">" if meta.get("lo_open") else ">="
            raise ConfigError(source, path, f"out of range: {v!r} (must be {op} {lo})")
        if hi is not None and (v >= hi if meta.get("hi_open") else v > hi):
            op = "<" if meta.get("hi_open") else "<="
            raise ConfigError(source, path, f"out of range: {v!r} (must be {op} {hi})")


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)``, once per class (read only): it evaluates
    every annotation string anew, a millisecond per episode's specs."""
    return typing.get_type_hints(cls)


def check_value(cls: type, name: str, value: Any, source: str = "<spec>", path: str | None = None) -> Any:
    """Coerce and range-check one field value of dataclass ``cls``."""
    hints = _type_hints(cls)
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    p = path or name
    v = _coerce(value, hints[name], source, p)
    _check_limits(v, f.metadata, source, p)
    return v


def from_dict(cls: type[T], data: typing.Mapping[str, Any], source: str = "<spec>", path: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, rejecting unknown keys and bad values.

    A dataclass may define ``__post_init__`` raising ``ValueError``; its message
    is re-raised as a ConfigError at ``path``.
    """
    if not isinstance(data, typing.Mapping):
        raise ConfigError(source, path, f"expected a table, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    hints = _type_hints(cls)
    kwargs = {}
    for key, value in data.items():
        if key not in fields:
            hint = difflib.get_close_matches(key, list(fields), n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise ConfigError(source, _join(path, key), f"unknown key{extra}")
        sub = _join(path, key)
        v = _coerce(value, hints[key], source, sub)
        _check_limits(v, fields[key].metadata, source, sub)
        kwargs[key] = v
    missing = [
        n for n, f in fields.items()
        if n not in kwargs and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ConfigError(source, _join(path, missing[0]), "missing required key")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as e:
        raise ConfigError(source, path or "<root>", str(e)) from None


def read_text(path: str | Path) -> str:
    """A spec file's text; a missing, unreadable or non-UTF-8 file is a ConfigError."""
    p = Path(path)
    try:
        return p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(p.name, "", f"no such file: {p}") from None
    except IsADirectoryError:
        raise ConfigError(p.name, "", f"is a directory, not a file: {p}") from None
    except UnicodeDecodeError as e:
        raise ConfigError(p.name, "", f"not UTF-8 text (byte {e.start}: {e.object[e.start:e.start + 1]!r}); "
                                      "a spec must be a TOML text file") from None
    except OSError as e:
        raise ConfigError(p.name, "", f"cannot read: {e}") from None


def read_toml(path: str | Path) -> dict:
    """Parse a TOML file; a missing or non-text file or a syntax error is a ConfigError."""
    p = Path(path)
    text = read_text(p)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(p.name, "", f"malformed TOML: {e}") from None


def load_toml(cls: type[T], path: str | Path, table: str | None = None) -> T:
    """Load dataclass ``cls`` from a TOML file (or one of its top-level tables)."""
    p = Path(path)
    data = read_toml(p)
    if table is not None:
        if set(data) - {table}:
            extra = sorted(set(data) - {table})[0]
            raise ConfigError(p.name, extra, f"unknown key (expected only [{table}])")
        if table not in data:
            raise ConfigError(p.name, table, "missing required table")
        return from_dict(cls, data[table], source=p.name, path=table)
    return from_dict(cls, data, source=p.name)


def to_dict(spec: Any) -> Any:
    """A dataclass (possibly nested) to plain TOML/JSON-able values."""
    if dataclasses.is_dataclass(spec) and not isinstance(spec, type):
        return {f.name: to_dict(getattr(spec, f.name)) for f in dataclasses.fields(spec)}
    if isinstance(spec, enum.Enum):
        return spec.value
    if isinstance(spec, (list, tuple)):
        return [to_dict(v) for v in spec]
    if isinstance(spec, dict):
        return {k: to_dict(v) for k, v in spec.items()}
    return spec


#: A field's metadata key: a field added to a spec after specs were hashed
#: and recorded (a campaign's hash names its recordings and baselines) is left
#: out of the hash while it holds its default, so every spec that does not use
#: it keeps the hash it had.
HASH_SINCE = "hash_since"


def hashed_dict(spec: Any) -> Any:
    """``to_dict`` for hashing: fields marked HASH_SINCE are left out at their default."""
    if dataclasses.is_dataclass(spec) and not isinstance(spec, type):
        out = {}
        for f in dataclasses.fields(spec):
            v = getattr(spec, f.name)
            if f.metadata.get(HASH_SINCE) and v == _default_of(f):
                continue
            out[f.name] = hashed_dict(v)
        return out
    if isinstance(spec, (list, tuple)):
        return [hashed_dict(v) for v in spec]
    if isinstance(spec, dict):
        return {k: hashed_dict(v) for k, v in spec.items()}
    return to_dict(spec)


def _default_of(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory() if f.default_factory is not dataclasses.MISSING else dataclasses.MISSING


def config_hash(spec: Any) -> str:
    """A short stable hash of a spec's content, for provenance (fields marked
    HASH_SINCE count only where they are set)."""
    blob = json.dumps(hashed_dict(spec), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]
