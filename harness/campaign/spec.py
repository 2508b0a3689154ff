"""Campaign spec: which landings to fly, how many, and how their parameters vary.

A campaign TOML has one ``[campaign]`` table::

    [campaign]
    name = "quick"
    root_seed = 1
    episodes = 8                      # per cell (see below)
    sites = ["L3", "L4"]
    detectors = ["oracle", {name = "mypkg.det:MyDet", options = {thresh = 0.4}}]
    estimators = ["kalman"]           # optional, default ["kalman"]
    controllers = ["paper"]
    timeout_s = 120.0                 # simulated time limit per episode, s
    [campaign.success]                # optional; these are the defaults
    on_pad = true                     # the CG at rest over the pad's footprint
    max_touchdown_mps = 1.0           # vertical speed at first skid contact, m/s
    # max_error_m = 0.3               # optional: CG within this of the pad centre, m
    # max_heading_deg = 10            # optional: heading error to the pad's axes, deg
    [campaign.params]
    illumination = {uniform = [2, 9]}
    wind_speed_mps = {choice = [0, 2, 4]}
    occlusion = {grid = [0.0, 0.3]}

Cells and counting: a *cell* is one combination of site x detector x
estimator x controller x every ``grid`` value (grids are crossed with each
other). ``episodes`` is the number of episodes **per cell**; the campaign has
``episodes * cells`` episodes in total, indexed 0.. in cell order.

Groups: where not every detector fits every site (the ArUco baseline needs a
marked pad), ``[[campaign.groups]]`` tables add further products; each may set
sites / detectors / estimators / controllers and inherits the rest from
``[campaign]``. Cells are the top-level product, then each group's, in order::

    [[campaign.groups]]
    sites = ["aruco"]
    detectors = ["aruco"]

Distributions (one per parameter): a plain value (fixed), ``{choice = [...]}``,
``{uniform = [lo, hi]}``, ``{normal = [mu, sigma], clip = [lo, hi]}`` (``clip``
defaults to the parameter's own allowed range) or ``{grid = [...]}``. Every
value a distribution can produce is checked against the parameter's range in
EpisodeSpec / WindSpec / StartSpec when the spec is loaded.

Parameters and units: see PARAMS. A detector/estimator/controller entry is a
built-in name or an import path ``module:Class`` (harness.plugins); it is
imported and its options validated at load time, so a bad plug-in is one
ConfigError before anything runs.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.config import ConfigError, check_value, config_hash, from_dict, read_toml, spec_field
from harness.camera.sensor import CameraSpec
from harness.dynamics.navigation import NavSpec
from harness.dynamics.wind import WindSpec
from harness.faults import FaultSpec
from harness.perception.timing import LatencySpec
from harness.plugins import resolve_class, validate_options
from harness.scenario import EpisodeSpec, StartSpec
from harness.verdict import SuccessCriteria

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
class ImplSpec:
    """One implementation of a role: built-in name or 'module:Class', and its options."""

    name: str
    options: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name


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


@dataclass(frozen=True)
class StackGroup:
    """One product of sites x detectors x estimators x controllers."""

    sites: tuple[str, ...]
    detectors: tuple[ImplSpec, ...]
    estimators: tuple[ImplSpec, ...]
    controllers: tuple[ImplSpec, ...]

    @property
    def n_cells(self) -> int:
        return len(self.sites) * len(self.detectors) * len(self.estimators) * len(self.controllers)


@dataclass(frozen=True)
class CampaignSpec:
    """A Monte-Carlo campaign (see the module docstring for the TOML form).

    name: label of the campaign and default run-folder name.
    root_seed: the campaign's root seed; episode i is seeded SeedSequence(root_seed, (i,)).
    episodes: episodes per cell (site x detector x estimator x controller x grid point).
    timeout_s: simulated time limit of each episode, s.
    success: what a successful landing is (``[campaign.success]``, harness.verdict).
    """

    name: str = spec_field("campaign")
    root_seed: int = spec_field(0, lo=0)
    episodes: int = spec_field(1, lo=1, hi=1_000_000)
    sites: tuple[str, ...] = ("L3",)
    detectors: tuple[ImplSpec, ...] = (ImplSpec("frcnn"),)
    estimators: tuple[ImplSpec, ...] = (ImplSpec("kalman"),)
    controllers: tuple[ImplSpec, ...] = (ImplSpec("paper"),)
    timeout_s: float = spec_field(120.0, lo=1.0, hi=3600.0)
    success: SuccessCriteria = field(default_factory=SuccessCriteria)
    gl: str = spec_field("osmesa", choices=("osmesa", "egl"))
    params: dict = field(default_factory=dict)  # name -> Distribution
    groups: tuple = ()  # extra StackGroups beyond the top-level product
    source: str = field(default="<spec>", compare=False)

    @property
    def stack_groups(self) -> list[StackGroup]:
        return [StackGroup(self.sites, self.detectors, self.estimators, self.controllers), *self.groups]

    @property
    def grid_params(self) -> list[str]:
        return [k for k in sorted(self.params) if self.params[k].kind == "grid"]

    @property
    def n_cells(self) -> int:
        n = sum(g.n_cells for g in self.stack_groups)
        for k in self.grid_params:
            n *= len(self.params[k].values)
        return n

    @property
    def n_episodes(self) -> int:
        return self.n_cells * self.episodes

    def hash(self) -> str:
        return config_hash({f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "source"})


def _impl_list(raw: Any, role: str, source: str, path: str) -> tuple[ImplSpec, ...]:
    if isinstance(raw, (str, dict)):
        raw = [raw]
    if not isinstance(raw, list) or not raw:
        raise ConfigError(source, path, f"expected a non-empty list of {role} names or tables")
    out = []
    for i, item in enumerate(raw):
        p = f"{path}[{i}]"
        name_path = p if isinstance(item, str) else f"{p}.name"
        if isinstance(item, str):
            item = {"name": item}
        if not isinstance(item, dict):
            raise ConfigError(source, p, f"expected a name or a table {{name = ..., options = {{...}}}}, got {item!r}")
        impl = from_dict(ImplSpec, item, source=source, path=p)
        cls = resolve_class(role, impl.name, source, name_path)
        validate_options(cls, impl.options, source, f"{p}.options")
        out.append(impl)
    labels = [i.name for i in out]
    dup = sorted({n for n in labels if labels.count(n) > 1})
    if dup:
        raise ConfigError(source, path, f"{role} {dup[0]!r} is listed twice")
    return tuple(out)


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


def campaign_from_dict(data: dict, source: str = "<spec>") -> CampaignSpec:
    """Build and validate a CampaignSpec from a parsed TOML document."""
    if set(data) - {"campaign"}:
        extra = sorted(set(data) - {"campaign"})[0]
        hint = difflib.get_close_matches(extra, ["campaign"], n=1)
        more = f" (did you mean {hint[0]!r}?)" if hint else " (expected only [campaign])"
        raise ConfigError(source, extra, f"unknown key{more}")
    if "campaign" not in data:
        raise ConfigError(source, "campaign", "missing required table")
    if not isinstance(data["campaign"], dict):
        raise ConfigError(source, "campaign", "expected a table")
    raw = dict(data["campaign"])
    roles = {"detectors": "detector", "estimators": "estimator", "controllers": "controller"}
    special = {k: raw.pop(k) for k in list(raw) if k in roles or k in ("params", "groups")}
    if "source" in raw:
        raise ConfigError(source, "campaign.source", "unknown key")
    base = from_dict(CampaignSpec, raw, source=source, path="campaign")
    _check_sites(base.sites, source, "campaign.sites")
    changes: dict[str, Any] = {"source": source}
    for key, role in roles.items():
        if key in special:
            changes[key] = _impl_list(special[key], role, source, f"campaign.{key}")
        else:
            default = getattr(base, key)
            for i, impl in enumerate(default):
                resolve_class(role, impl.name, source, f"campaign.{key}[{i}]")
    params_raw = special.get("params", {})
    if not isinstance(params_raw, dict):
        raise ConfigError(source, "campaign.params", "expected a table")
    params = {}
    for k, v in params_raw.items():
        if k not in PARAMS:
            hint = difflib.get_close_matches(k, list(PARAMS), n=1)
            more = f" (did you mean {hint[0]!r}?)" if hint else f"; known: {', '.join(PARAMS)}"
            raise ConfigError(source, f"campaign.params.{k}", f"unknown key{more}")
        params[k] = parse_distribution(k, v, source, f"campaign.params.{k}")
    changes["params"] = params
    top = dataclasses.replace(base, **changes)
    groups_raw = special.get("groups", [])
    if not isinstance(groups_raw, list) or not all(isinstance(g, dict) for g in groups_raw):
        raise ConfigError(source, "campaign.groups", "expected an array of tables [[campaign.groups]]")
    groups = []
    for i, g in enumerate(groups_raw):
        p = f"campaign.groups[{i}]"
        for k in g:
            if k not in ("sites",) + tuple(roles):
                hint = difflib.get_close_matches(k, ["sites", *roles], n=1)
                more = f" (did you mean {hint[0]!r}?)" if hint else "; a group sets sites, detectors, estimators, controllers"
                raise ConfigError(source, f"{p}.{k}", f"unknown key{more}")
        sites = top.sites
        if "sites" in g:
            if not isinstance(g["sites"], list) or not all(isinstance(x, str) for x in g["sites"]):
                raise ConfigError(source, f"{p}.sites", "expected a list of site names")
            sites = tuple(g["sites"])
            _check_sites(sites, source, f"{p}.sites")
        impls = {key: _impl_list(g[key], role, source, f"{p}.{key}") if key in g else getattr(top, key)
                 for key, role in roles.items()}
        groups.append(StackGroup(sites, impls["detectors"], impls["estimators"], impls["controllers"]))
    spec = dataclasses.replace(top, groups=tuple(groups))
    _check_episodes(spec, source)
    _preflight_stacks(spec, source)
    return spec


def _preflight_stacks(spec: CampaignSpec, source: str) -> None:
    """Build every detector, estimator and controller once and run its
    preflight for every site it will fly (harness.plugins): a
    missing or corrupt checkpoint, or a plug-in whose constructor raises, is
    one ConfigError now, before the first episode."""
    from harness.camera.site import load_site
    from harness.plugins import build, preflight

    roles = {"detectors": "detector", "estimators": "estimator", "controllers": "controller"}
    for gi, group in enumerate(spec.stack_groups):
        prefix = "campaign" if gi == 0 else f"campaign.groups[{gi - 1}]"
        for key, role in roles.items():
            for i, impl in enumerate(getattr(group, key)):
                path = f"{prefix}.{key}[{i}]"
                try:
                    obj = build(role, impl.name, impl.options, source, path)
                except ConfigError:
                    raise
                except Exception as e:
                    raise ConfigError(source, path, f"cannot build {impl.name!r}: {type(e).__name__}: {e}") from None
                for site in group.sites:
                    preflight(obj, load_site(site).name or site, source, path)


def _check_episodes(spec: CampaignSpec, source: str) -> None:
    """Sample every episode once: a combination of values that no episode can
    fly (turbulence with no mean wind, say) is a spec error now, not a HARNESS_ERROR
    row later. Sampling is cheap (tens of microseconds an episode)."""
    from harness.campaign.sampler import sample_episodes

    try:
        sample_episodes(spec)
    except (ValueError, TypeError) as e:
        msg = e.message if isinstance(e, ConfigError) else str(e)
        raise ConfigError(source, "campaign.params", f"a sampled episode is invalid: {msg}") from None


def _check_sites(sites: tuple[str, ...], source: str, path: str) -> None:
    if not sites:
        raise ConfigError(source, path, "expected at least one site")
    if len(set(sites)) != len(sites):
        raise ConfigError(source, path, "a site is listed twice")
    from harness.camera.site import load_site
    from harness.errors import HarnessError

    for i, site in enumerate(sites):
        try:
            load_site(site)
        except ConfigError:
            raise
        except HarnessError as e:
            raise ConfigError(source, f"{path}[{i}]", str(e)) from None


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign TOML file; any problem is one ConfigError."""
    p = Path(path)
    return campaign_from_dict(read_toml(p), source=p.name)
