"""Campaign parameters: the table of what may vary, and the distributions that vary it.

``PARAMS`` maps each campaign parameter (a key of ``[campaign.params]``) to the
spec dataclass that owns it, its field there and where that dataclass sits in
an EpisodeSpec ("" for the EpisodeSpec itself). Units are the owning field's,
carried in the parameter's name (``_m``, ``_mps``, ``_deg``, ``_s``, ``_ms``).
A ``Distribution`` is how one parameter varies across a campaign's episodes;
``parse_distribution`` builds one from its TOML value and checks that every
value it can produce lies in the owning field's range.

Why a module of its own: the campaign spec (harness.campaign.spec) parses with
it, the sampler (harness.campaign.sampler) builds episodes with it and the
result row (harness.episode.result) derives its spec columns from it, and none
of these needs the others.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from typing import Any

from harness.camera.sensor import CameraSpec
from harness.config import ConfigError, check_value
from harness.dynamics.navigation import NavSpec
from harness.dynamics.wind import WindSpec
from harness.faults import FaultSpec
from harness.perception.timing import LatencySpec
from harness.episode.spec import EpisodeSpec, StartSpec

# Campaign parameter -> (dataclass that owns it, field name in it, where it sits in EpisodeSpec).
PARAMS: dict[str, tuple[type, str, str]] = {
    "illumination": (EpisodeSpec, "illumination", ""),          # 1 (dark) .. 10 (bright)
    "occlusion": (EpisodeSpec, "occlusion", ""),                # share of the pad hidden, 0..0.9
    "pad_scale": (EpisodeSpec, "pad_scale", ""),                # multiplies pad length and width
    "wind_speed_mps": (WindSpec, "speed_mps", "wind"),
    "wind_from_deg": (WindSpec, "from_deg", "wind"),            # blows from, deg clockwise from north
    "turbulence": (WindSpec, "turbulence", "wind"),             # none | light | moderate | severe
    "gust_mps": (WindSpec, "gust_mps", "wind"),
    "gust_start_s": (WindSpec, "gust_start_s", "wind"),
    "wind_profile": (WindSpec, "profile", "wind"),              # log | power | uniform
    "wind_ref_height_m": (WindSpec, "ref_height_m", "wind"),    # height of wind_speed_mps
    "wind_roughness_m": (WindSpec, "roughness_m", "wind"),      # log-law roughness length
    "wind_power_exponent": (WindSpec, "power_exponent", "wind"),
    "start_alt_m": (StartSpec, "alt_m", "start"),
    "start_north_m": (StartSpec, "north_m", "start"),
    "start_east_m": (StartSpec, "east_m", "start"),
    "start_yaw_deg": (StartSpec, "yaw_deg", "start"),
    "nav": (NavSpec, "level", "nav"),                           # ideal | typical | poor
    "latency_ms": (LatencySpec, "latency_ms", "latency"),       # detector processing latency, ms
    "latency_jitter_ms": (LatencySpec, "jitter_ms", "latency"),
    "device": (LatencySpec, "device", "latency"),               # a target computer's frame time as latency
    "fault": (FaultSpec, "kind", "fault"),                      # one fault in flight (harness.faults)
    "fault_start_s": (FaultSpec, "start_s", "fault"),
    "fault_start_below_m": (FaultSpec, "start_below_m", "fault"),
    "fault_duration_s": (FaultSpec, "duration_s", "fault"),
    "fault_magnitude": (FaultSpec, "magnitude", "fault"),
}
# the camera's sensor (harness.camera.sensor): the four of the camera issue by
# their short names, and every field as camera_<field>
PARAMS.update({
    "exposure": (CameraSpec, "exposure", "camera"),                # auto | fixed
    "noise": (CameraSpec, "noise", "camera"),                      # scale of shot and read noise
    "blur": (CameraSpec, "blur", "camera"),                        # motion blur on/off
    "distortion": (CameraSpec, "distortion_k1", "camera"),         # radial k1
})
PARAMS.update({f"camera_{f.name}": (CameraSpec, f.name, "camera") for f in dataclasses.fields(CameraSpec)})
# every figure of the navigation level is a parameter too: nav_<figure> (harness.dynamics.navigation.NavSpec)
PARAMS.update({f"nav_{f.name}": (NavSpec, f.name, "nav") for f in dataclasses.fields(NavSpec) if f.name != "level"})
DISTRIBUTIONS = ("choice", "uniform", "normal", "grid")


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


def _check_support(name: str, values: list, source: str, path: str) -> list:
    owner, fname, _ = PARAMS[name]
    return [check_value(owner, fname, v, source, path) for v in values]


def _field_range(name: str) -> tuple[float, float]:
    owner, fname, _ = PARAMS[name]
    meta = {f.name: f for f in dataclasses.fields(owner)}[fname].metadata
    lo, hi = meta.get("lo"), meta.get("hi")
    return (-math.inf if lo is None else lo, math.inf if hi is None else hi)


def parse_distribution(name: str, raw: Any, source: str, path: str) -> Distribution:
    """A Distribution for parameter ``name`` from its TOML value, fully checked."""
    if not isinstance(raw, dict):
        return Distribution("fixed", tuple(_check_support(name, [raw], source, path)))
    kinds = [k for k in raw if k in DISTRIBUTIONS]
    extra = [k for k in raw if k not in DISTRIBUTIONS and k != "clip"]
    if extra:
        hint = difflib.get_close_matches(extra[0], DISTRIBUTIONS + ("clip",), n=1)
        more = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise ConfigError(source, f"{path}.{extra[0]}", f"unknown distribution{more}; use one of {', '.join(DISTRIBUTIONS)}")
    if len(kinds) != 1:
        raise ConfigError(source, path, f"expected exactly one of {', '.join(DISTRIBUTIONS)}, got {sorted(raw) or 'an empty table'}")
    kind = kinds[0]
    args = raw[kind]
    p = f"{path}.{kind}"
    if "clip" in raw and kind != "normal":
        raise ConfigError(source, f"{path}.clip", "clip applies only to a normal distribution")
    if not isinstance(args, list) or not args:
        raise ConfigError(source, p, f"expected a non-empty list, got {args!r}")
    if kind in ("choice", "grid"):
        vals = _check_support(name, args, source, p)
        if kind == "grid" and len(set(map(repr, vals))) != len(vals):
            raise ConfigError(source, p, "grid values must be distinct")
        return Distribution(kind, tuple(vals))
    if len(args) != 2:
        raise ConfigError(source, p, f"expected 2 numbers, got {len(args)}")
    a, b = (_check_number(v, source, f"{p}[{i}]") for i, v in enumerate(args))
    if kind == "uniform":
        if a > b:
            raise ConfigError(source, p, f"lower bound {a} is above upper bound {b}")
        _check_support(name, [a, b], source, p)
        return Distribution("uniform", lo=a, hi=b)
    if b < 0:
        raise ConfigError(source, p, f"sigma must be >= 0, got {b}")
    lo, hi = _field_range(name)
    if "clip" in raw:
        clip = raw["clip"]
        if not isinstance(clip, list) or len(clip) != 2:
            raise ConfigError(source, f"{path}.clip", f"expected [lo, hi], got {clip!r}")
        lo, hi = (_check_number(v, source, f"{path}.clip[{i}]") for i, v in enumerate(clip))
        if lo > hi:
            raise ConfigError(source, f"{path}.clip", f"lower bound {lo} is above upper bound {hi}")
        _check_support(name, [lo, hi], source, f"{path}.clip")
    elif not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError(source, path, "a normal distribution of an unbounded parameter needs clip = [lo, hi]")
    _check_support(name, [min(max(a, lo), hi)], source, p)
    return Distribution("normal", lo=lo, hi=hi, mu=a, sigma=b)


def _check_number(v: Any, source: str, path: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(source, path, f"expected a finite number, got {v!r}")
    return float(v)
