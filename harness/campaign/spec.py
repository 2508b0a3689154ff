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
EpisodeSpec / WindSpec / StartSpec when the spec is loaded; a combination of
values no episode can fly (turbulence with no mean wind, say) is caught when
the episodes are sampled (harness.campaign.sampler.sample_episodes), still
before anything runs.

Parameters and units: see harness.campaign.params.PARAMS. A
detector/estimator/controller entry is a built-in name or an import path
``module:Class`` (harness.plugins); it is imported and its options validated
at load time, so a bad plug-in is one ConfigError before anything runs.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.campaign.params import PARAMS, parse_distribution
from harness.config import ConfigError, config_hash, from_dict, read_toml, spec_field
from harness.plugins import resolve_class, validate_options
from harness.verdict import SuccessCriteria


@dataclass(frozen=True)
class ImplSpec:
    """One implementation of a role: built-in name or 'module:Class', and its options."""

    name: str
    options: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name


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
    _preflight_stacks(spec, source)
    return spec


def _preflight_stacks(spec: CampaignSpec, source: str) -> None:
    """Build every detector, estimator and controller once and run its
    preflight for every site it will fly (harness.plugins): a
    missing or corrupt checkpoint, or a plug-in whose constructor raises, is
    one ConfigError now, before the first episode."""
    from harness.camera.scene import load_site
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


def _check_sites(sites: tuple[str, ...], source: str, path: str) -> None:
    if not sites:
        raise ConfigError(source, path, "expected at least one site")
    if len(set(sites)) != len(sites):
        raise ConfigError(source, path, "a site is listed twice")
    from harness.camera.scene import load_site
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
