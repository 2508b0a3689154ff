"""Campaign parameters: the table of what may vary, and the distributions that vary it.

``PARAMS`` maps each campaign parameter (a key of ``[campaign.params]``) to a
``Param``: the spec dataclass that owns it, its field there and where that
dataclass sits in EpisodeSpec. The field's ``spec_field`` (type, range,
choices, default, doc) is the parameter's, read from there and nowhere else;
the table adds a unit where the name carries none and a doc where the field
has none. One source, three readers: the validation of ``[campaign.params]``
(``params_table()``, pydantic), the sampler (``Distribution``) and
``harness campaign --explain``.

A parameter's value in TOML is one of (a tagged union, tagged by its key)::

    wind_from_deg = 90                                 # fixed
    turbulence = {choice = ["none", "light"]}           # one per episode, equally likely
    illumination = {uniform = [2, 9]}                   # numeric parameters only
    start_yaw_deg = {normal = [0, 60], clip = [-90, 90]}  # clip defaults to the range
    occlusion = {grid = [0.0, 0.3]}                     # a cell per value

Every value a distribution can produce is checked against the parameter's
range when the spec is loaded.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from dataclasses import dataclass
from typing import Annotated, Any, NamedTuple, Optional, Union

from pydantic import BeforeValidator, Discriminator, Field, Tag, create_model, model_validator

from harness.camera.sensor import CameraSpec
from harness.dynamics import ekf2_params
from harness.dynamics.navigation import NavSpec
from harness.dynamics.obstacles import ObstaclePlacement
from harness.dynamics.platform_spec import PlatformSpec
from harness.dynamics.wind import WindSpec
from harness.episode.spec import EpisodeSpec, StartSpec
from harness.faults import FaultSpec
from harness.perception.timing import LatencySpec
from harness.validation import FiniteFloat, Table, bounds, did_you_mean, fail, field_type

DISTRIBUTIONS = ("choice", "uniform", "normal", "grid")

#: units read from the end of a name (names carry units), longest first
UNIT_SUFFIXES = (("_per_m", "m/m"), ("_mps", "m/s"), ("_dps", "deg/s"), ("_deg", "deg"), ("_ms", "ms"),
                 ("_s", "s"), ("_m", "m"), ("_e", "electrons"))
#: units and docs the owning field's name and spec_field do not give; "1": dimensionless
UNITS = {
    (EpisodeSpec, "illumination"): "1", (EpisodeSpec, "occlusion"): "1", (EpisodeSpec, "pad_scale"): "1",
    (WindSpec, "power_exponent"): "1", (FaultSpec, "magnitude"): "m | deg",
    (PlatformSpec, "accel_mps2"): "m/s^2", (PlatformSpec, "sea_state"): "1", (ObstaclePlacement, "count"): "1",
    **{(NavSpec, name): ekf2_params.PX4_V112[px4][2] for name, px4 in ekf2_params.CAMPAIGN_NAMES.items()},
    **{(CameraSpec, f): "1" for f in ("exposure_target", "ae_rate", "max_gain", "noise", "gamma",
                                      "distortion_k1", "distortion_k2")},
}
DOCS = {  # EpisodeSpec's and StartSpec's fields carry their docs in their class docstrings
    (EpisodeSpec, "illumination"): "scene light, 1 (dark, 400 lx) .. 10 (bright, 100 klx)",
    (EpisodeSpec, "occlusion"): "share of the pad hidden by an extra occluder",
    (EpisodeSpec, "pad_scale"): "multiplies the pad's length and width",
    (EpisodeSpec, "depth_camera"): "the detector also gets a 64 x 48 downward depth image (0.5-18 m) with each frame",
    (StartSpec, "alt_m"): "start height above ground, m",
    (StartSpec, "north_m"): "start offset north of the pad centre, m",
    (StartSpec, "east_m"): "start offset east of the pad centre, m",
    (StartSpec, "yaw_deg"): "start heading, deg clockwise from north",
}


#: The pad's carrier (harness.dynamics.platform_spec), over the site's [platform] table:
#: its kind as ``platform``, the truck's path as platform_*, the ship's sea by its own names.
_PLATFORM_PARAMS = {
    "platform": (PlatformSpec, "kind", "platform"),
    **{f"platform_{f}": (PlatformSpec, f, "platform")
       for f in ("speed_mps", "heading_deg", "turn_rate_dps", "accel_mps2", "max_speed_mps", "surface_height_m")},
    **{f: (PlatformSpec, f, "platform") for f in ("sea_state", "wave_height_m", "wave_period_s", "wave_heading_deg")},
}


class Param(NamedTuple):
    """One campaign parameter: field ``field`` of dataclass ``owner``, which sits
    at ``where`` in EpisodeSpec ("" for EpisodeSpec itself; "camera": an entry
    of EpisodeSpec.camera, over the site's [camera] table). A tuple, so
    ``owner, field, where = PARAMS[name]`` reads it too."""

    owner: type
    field: str
    where: str

    @property
    def _meta(self):
        return {f.name: f for f in dataclasses.fields(self.owner)}[self.field]

    @property
    def doc(self) -> str:
        return self._meta.metadata.get("doc") or DOCS.get((self.owner, self.field), "")

    @property
    def choices(self) -> tuple | None:
        """The values a categorical parameter takes (None: numeric)."""
        if self._meta.metadata.get("choices") is not None:
            return tuple(self._meta.metadata["choices"])
        return (True, False) if self.type is bool else None

    @property
    def type(self) -> type:
        """The field's Python type (float, bool, str...; Optional dropped)."""
        tp = typing.get_type_hints(self.owner)[self.field]
        return next((a for a in typing.get_args(tp) if a is not type(None)), tp)

    @property
    def numeric(self) -> bool:
        return self.type in (int, float) and self.choices is None

    @property
    def unit(self) -> str:
        if (self.owner, self.field) in UNITS:
            return UNITS[self.owner, self.field]
        for suffix, unit in UNIT_SUFFIXES:
            if self.field.endswith(suffix):
                return unit
        return "-" if not self.numeric else ""

    @property
    def range(self) -> tuple[float, float]:
        """(lo, hi), -inf / inf where open-ended."""
        return bounds(self.owner, self.field)

    @property
    def range_text(self) -> str:
        if self.choices is not None:
            return " | ".join(map(value_text, self.choices))
        meta, (lo, hi) = self._meta.metadata, self.range
        left = "(" if meta.get("lo_open") or lo == -math.inf else "["
        right = ")" if meta.get("hi_open") or hi == math.inf else "]"
        return f"{left}{lo:g}, {hi:g}{right}"

    @property
    def default(self) -> Any:
        """The value an episode has where the campaign leaves the parameter
        unset (the owner's default; None: decided elsewhere, see ``default_text``)."""
        return self._meta.default

    @property
    def default_text(self) -> str:
        """The default in words: what an episode has where the campaign is silent."""
        shown = value_text(self.default)
        if self.where == "fault":
            return "no fault" if self.field == "kind" else f"{shown} (with a fault)"
        if self.where == "camera":
            return f"the site's [camera], else {shown}"
        if self.where == "platform":
            return f"the site's [platform], else {shown}"
        if self.default is None:
            if self.where == "obstacle":
                return "the kind's own"
            if self.field == "ekf2_aid_mask":
                return "1 with a GNSS receiver, 0 without, +2 with optical flow"
            if self.field in ekf2_params.CAMPAIGN_NAMES:
                return f"PX4's {ekf2_params.PX4_V112[ekf2_params.CAMPAIGN_NAMES[self.field]][0]:g}"
            return "the nav level's" if self.owner is NavSpec else "the site's"
        return shown


    @property
    def value_type(self) -> Any:
        """The pydantic type of one value: type, range and choices as constraints."""
        return field_type(self.owner, self.field)


def value_text(v: Any) -> str:
    """A parameter value as TOML writes it (floats to 6 significant digits)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "unset"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str):
        return f'"{v}"'
    return str(v)


def _params() -> dict[str, Param]:
    table = {
        "illumination": (EpisodeSpec, "illumination", ""),
        "occlusion": (EpisodeSpec, "occlusion", ""),
        "pad_scale": (EpisodeSpec, "pad_scale", ""),
        "depth_camera": (EpisodeSpec, "depth_camera", ""),
        "wind_speed_mps": (WindSpec, "speed_mps", "wind"),
        "wind_from_deg": (WindSpec, "from_deg", "wind"),
        "turbulence": (WindSpec, "turbulence", "wind"),
        "gust_mps": (WindSpec, "gust_mps", "wind"),
        "gust_start_s": (WindSpec, "gust_start_s", "wind"),
        "wind_profile": (WindSpec, "profile", "wind"),
        "wind_ref_height_m": (WindSpec, "ref_height_m", "wind"),
        "wind_roughness_m": (WindSpec, "roughness_m", "wind"),
        "wind_power_exponent": (WindSpec, "power_exponent", "wind"),
        **_PLATFORM_PARAMS,
        # solid obstacles around the pad (harness.dynamics.obstacles), beside the site's own
        "obstacle": (ObstaclePlacement, "kind", "obstacle"),
        **{f"obstacle_{f}": (ObstaclePlacement, f, "obstacle")
           for f in ("count", "distance_m", "bearing_deg", "height_m", "on_pad")},
        "start_alt_m": (StartSpec, "alt_m", "start"),
        "start_north_m": (StartSpec, "north_m", "start"),
        "start_east_m": (StartSpec, "east_m", "start"),
        "start_yaw_deg": (StartSpec, "yaw_deg", "start"),
        "nav": (NavSpec, "level", "nav"),
        "latency_ms": (LatencySpec, "latency_ms", "latency"),
        "latency_jitter_ms": (LatencySpec, "jitter_ms", "latency"),
        "device": (LatencySpec, "device", "latency"),
        "fault": (FaultSpec, "kind", "fault"),  # one fault in flight (harness.faults)
        "fault_start_s": (FaultSpec, "start_s", "fault"),
        "fault_start_below_m": (FaultSpec, "start_below_m", "fault"),
        "fault_duration_s": (FaultSpec, "duration_s", "fault"),
        "fault_magnitude": (FaultSpec, "magnitude", "fault"),
        # the camera's sensor (harness.camera.sensor): the four of the camera
        # issue by their short names, and every field as camera_<field>
        "exposure": (CameraSpec, "exposure", "camera"),
        "noise": (CameraSpec, "noise", "camera"),
        "blur": (CameraSpec, "blur", "camera"),
        "distortion": (CameraSpec, "distortion_k1", "camera"),
        **{f"camera_{f.name}": (CameraSpec, f.name, "camera") for f in dataclasses.fields(CameraSpec)},
        # the sensors EKF2 is given (harness.dynamics.sensors) and each of its parameters as ekf2_<name>
        # (harness.dynamics.ekf2_params: EKF2_GPS_V_NOISE is ekf2_gps_v_noise)
        "gnss": (NavSpec, "gnss", "nav"),
        "imu": (NavSpec, "imu", "nav"),
        "optical_flow": (NavSpec, "optical_flow", "nav"),
        **{name: (NavSpec, name, "nav") for name in ekf2_params.CAMPAIGN_NAMES},
        # every figure of the error-process navigation levels: nav_<figure> (harness.dynamics.navigation.NavSpec)
        **{f"nav_{f.name}": (NavSpec, f.name, "nav") for f in dataclasses.fields(NavSpec)
           if f.name not in ("level", "gnss", "imu", "optical_flow") and f.name not in ekf2_params.CAMPAIGN_NAMES},
    }
    params = {name: Param(*entry) for name, entry in table.items()}
    for name, p in params.items():  # a parameter without a unit or a doc is a bug of this table
        if not (p.unit and p.doc):
            raise TypeError(f"campaign parameter {name!r} needs a unit and a doc (UNITS, DOCS or its spec_field)")
    return params


PARAMS: dict[str, Param] = _params()


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies. kind: fixed | choice | uniform | normal | grid.

    values: the fixed value (1-tuple), the choices or the grid points;
    lo, hi: uniform bounds; mu, sigma, lo, hi: normal and its clip range.
    """

    kind: str
    values: tuple = ()
    lo: float = math.nan
    hi: float = math.nan
    mu: float = math.nan
    sigma: float = math.nan

    def sample(self, rng) -> Any:
        """One draw (not for grids, whose values come from the cell)."""
        if self.kind == "fixed":
            return self.values[0]
        if self.kind == "choice":
            return self.values[int(rng.integers(len(self.values)))]
        if self.kind == "uniform":
            return float(rng.uniform(self.lo, self.hi))
        if self.kind == "normal":
            return float(min(max(rng.normal(self.mu, self.sigma), self.lo), self.hi))
        raise ValueError(f"a {self.kind} distribution is not sampled")

    @property
    def nominal(self) -> Any:
        """The value a failure is shrunk toward (harness.search): a fixed value,
        the first choice or grid point, a uniform's midpoint, a normal's mean
        clipped into its range."""
        if self.kind in ("fixed", "choice", "grid"):
            return self.values[0]
        if self.kind == "uniform":
            return 0.5 * (self.lo + self.hi)
        return min(max(self.mu, self.lo), self.hi)

    @property
    def text(self) -> str:
        """As the TOML writes it: ``uniform [2, 9]``, ``choice ['none', 'light']``..."""
        if self.kind == "fixed":
            return value_text(self.values[0])
        if self.kind in ("choice", "grid"):
            return f"{self.kind} [{', '.join(map(value_text, self.values))}]"
        if self.kind == "uniform":
            return f"uniform [{self.lo:g}, {self.hi:g}]"
        return f"normal [{self.mu:g}, {self.sigma:g}] clip [{self.lo:g}, {self.hi:g}]"


# --- the TOML forms (pydantic) -------------------------------------------------

def _non_empty(v: Any) -> Any:
    if not isinstance(v, list) or not v:
        raise fail(f"expected a non-empty list, got {v!r}")
    return v


def _pair(v: Any) -> Any:
    _non_empty(v)
    if len(v) != 2:
        raise fail(f"expected 2 numbers, got {len(v)}")
    return v


def _ordered(lo: float, hi: float, at: str) -> None:
    if lo > hi:
        raise fail(f"lower bound {lo} is above upper bound {hi}", at=at)


class _Choice(Table):
    def distribution(self, param: Param) -> Distribution:
        return Distribution("choice", tuple(self.choice))


class _Grid(Table):
    @model_validator(mode="after")
    def _distinct(self):
        if len(set(map(repr, self.grid))) != len(self.grid):
            raise fail("grid values must be distinct", at="grid")
        return self

    def distribution(self, param: Param) -> Distribution:
        return Distribution("grid", tuple(self.grid))


class _Uniform(Table):
    @model_validator(mode="after")
    def _bounds(self):
        _ordered(*self.uniform, at="uniform")
        return self

    def distribution(self, param: Param) -> Distribution:
        return Distribution("uniform", lo=self.uniform[0], hi=self.uniform[1])


class _Normal(Table):
    """``normal = [mu, sigma]``; ``clip = [lo, hi]`` defaults to the parameter's range."""

    @model_validator(mode="after")
    def _spread(self):
        if self.normal[1] < 0:
            raise fail(f"sigma must be >= 0, got {self.normal[1]}", at="normal")
        if self.clip is not None:
            _ordered(*self.clip, at="clip")
        return self

    def distribution(self, param: Param) -> Distribution:
        lo, hi = self.clip if self.clip is not None else param.range
        return Distribution("normal", lo=lo, hi=hi, mu=self.normal[0], sigma=self.normal[1])


def _kind(raw: Any) -> str:
    """The union tag of a parameter's TOML value: its distribution's key."""
    if not isinstance(raw, dict):
        return "<fixed>"
    return next(f"<{k}>" for k in raw if k in DISTRIBUTIONS)


@functools.cache
def _distribution_type(pname: str) -> Any:
    """The pydantic type of parameter ``pname``'s TOML value (a tagged union),
    built once per process where a document sets it."""
    param = PARAMS[pname]
    V = param.value_type
    List = Annotated[list[V], BeforeValidator(_non_empty)]
    Pair = Annotated[tuple[V, V], BeforeValidator(_pair)]
    name = "".join(w.title() for w in pname.split("_"))
    members = [
        Annotated[V, Tag("<fixed>")],
        Annotated[create_model(f"{name}Choice", __base__=_Choice, choice=(List, ...)), Tag("<choice>")],
        Annotated[create_model(f"{name}Grid", __base__=_Grid, grid=(List, ...)), Tag("<grid>")],
    ]
    if param.numeric:
        members += [
            Annotated[create_model(f"{name}Uniform", __base__=_Uniform, uniform=(Pair, ...)), Tag("<uniform>")],
            Annotated[create_model(f"{name}Normal", __base__=_Normal,
                                   normal=(Annotated[tuple[FiniteFloat, FiniteFloat], BeforeValidator(_pair)], ...),
                                   clip=(Optional[Pair], None)), Tag("<normal>")],  # noqa: UP045 (a runtime type for pydantic)
        ]

    def check_table(raw: Any) -> Any:
        if not isinstance(raw, dict):
            return raw
        extra = [k for k in raw if k not in DISTRIBUTIONS and k != "clip"]
        if extra:
            raise fail(f"unknown distribution{did_you_mean(extra[0], DISTRIBUTIONS + ('clip',))}; "
                       f"use one of {', '.join(DISTRIBUTIONS)}", at=extra[0])
        kinds = [k for k in raw if k in DISTRIBUTIONS]
        if len(kinds) != 1:
            raise fail(f"expected exactly one of {', '.join(DISTRIBUTIONS)}, got {sorted(raw) or 'an empty table'}")
        if "clip" in raw and kinds[0] != "normal":
            raise fail("clip applies only to a normal distribution", at="clip")
        if kinds[0] in ("uniform", "normal") and not param.numeric:
            raise fail(f"a {kinds[0]} distribution needs a numeric parameter; {pname} is one of "
                       f"{param.range_text}: use choice or grid", at=kinds[0])
        if kinds[0] == "normal" and "clip" not in raw and not all(map(math.isfinite, param.range)):
            raise fail("a normal distribution of an unbounded parameter needs clip = [lo, hi]")
        return raw

    return Annotated[Union[tuple(members)], Discriminator(_kind), BeforeValidator(check_table),  # noqa: UP007 (a runtime union of models)
                     Field(description=param.doc, json_schema_extra={"unit": param.unit})]


class ParamsTable(Table):
    """``[campaign.params]``: one optional field per campaign parameter (see
    ``params_table``)."""

    unknown_hint = f"; known: {', '.join(PARAMS)}"

    @classmethod
    def known_keys(cls):
        return PARAMS

    def distributions(self, order: list[str]) -> dict[str, Distribution]:
        """The Distribution of every parameter set, in ``order`` (the TOML's)."""
        out = {}
        for name in order:
            value = getattr(self, name)
            out[name] = value.distribution(PARAMS[name]) if isinstance(value, Table) \
                else Distribution("fixed", (value,))
        return out


@functools.cache
def params_table(names: frozenset[str] | None = None) -> type[ParamsTable]:
    """The pydantic model of ``[campaign.params]``, built from PARAMS on first
    use (only where a spec is loaded: workers never need it).

    names: the parameters a document sets; the model then has a field for
    each of those only, and still knows every name of PARAMS (an unknown key
    is the same error with the same hint). Building all of them took about
    0.9 s of every command that reads a spec (some 600 pydantic models; one
    core here), where a spec sets a handful. None: every parameter.
    """
    chosen = PARAMS if names is None else [n for n in PARAMS if n in names]
    return create_model("CampaignParams", __base__=ParamsTable,
                        **{name: (Optional[_distribution_type(name)], None)  # noqa: UP045 (a runtime type)
                           for name in chosen})


def params_table_for(values: Any) -> type[ParamsTable]:
    """``params_table`` for a document's ``[campaign.params]`` value (anything
    but a table gets the full model, whose error then says what is wrong)."""
    if not isinstance(values, dict):
        return params_table()
    return params_table(frozenset(k for k in values if k in PARAMS))


def parse_settings(settings: typing.Iterable[str], source: str = "--set") -> dict[str, Any]:
    """``NAME=VALUE`` pairs (``harness run --set``) as fixed parameter values,
    validated as ``[campaign.params]`` validates them: VALUE is read as a TOML
    value (``2``, ``true``, ``"m8n"``; a bare word is taken as a string), NAME
    must be a campaign parameter (with a did-you-mean), the value its type
    and range. Bad input is one ConfigError."""
    import tomllib

    from harness.config import ConfigError
    from harness.validation import validate

    values: dict[str, Any] = {}
    for text in settings:
        name, sep, raw = str(text).partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(source, str(text), "expected NAME=VALUE, e.g. --set nav=ideal")
        try:
            value = tomllib.loads(f"v = {raw.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()
        values[name] = value
    validate(params_table_for(values), values, source=source)
    check_one_name_per_field(values, source, "params")
    return values


def aliases(name: str) -> list[str]:
    """The other parameter names that set the same field as ``name`` (``noise``
    and ``camera_noise``: the camera issue's short names beside camera_<field>)."""
    _, fname, where = PARAMS[name]
    return [n for n, p in PARAMS.items() if n != name and (p.field, p.where) == (fname, where)]


def check_one_name_per_field(names, source: str, path: str) -> None:
    """A ConfigError where two of ``names`` set one field (``noise`` and
    ``camera_noise``): neither would win silently."""
    from harness.config import ConfigError

    seen: dict[tuple[str, str], str] = {}
    for name in names:
        _, fname, where = PARAMS[name]
        if (where, fname) in seen:
            raise ConfigError(source, f"{path}.{name}", f"sets the same field as {seen[where, fname]!r} "
                                                         f"({where + '.' if where else ''}{fname}): give one of them")
        seen[where, fname] = name


def group_values(values: dict[str, Any]) -> dict[str, dict]:
    """Parameter values by where their field sits in an EpisodeSpec ("" for
    its own fields; wind, start, nav, latency, fault, camera, platform, obstacle), field -> value."""
    parts: dict[str, dict] = {"": {}, "wind": {}, "start": {}, "nav": {}, "latency": {}, "fault": {}, "camera": {},
                              "platform": {}, "obstacle": {}}
    for name, value in values.items():
        _, fname, where = PARAMS[name]
        parts[where][fname] = value
    return parts


def with_params(spec: Any, values: dict[str, Any]) -> Any:
    """``spec`` (an EpisodeSpec) with fixed parameter values applied, each to
    the field it names (``group_values``)."""
    parts = group_values(values)
    changes = {g: dataclasses.replace(getattr(spec, g), **parts[g])
               for g in ("wind", "start", "nav", "latency", "obstacle") if parts[g]}
    if parts["camera"]:
        changes["camera"] = {**dict(spec.camera), **parts["camera"]}
    if parts["platform"]:
        changes["platform"] = {**dict(spec.platform), **parts["platform"]}
    if parts["fault"]:
        if "kind" not in parts["fault"] and not spec.faults:
            raise ValueError("fault_* parameters need the fault parameter (its kind)")
        base = dataclasses.asdict(spec.faults[0]) if spec.faults else {}
        changes["faults"] = (FaultSpec(**{**base, **parts["fault"]}),)
    return dataclasses.replace(spec, **changes, **parts[""])
