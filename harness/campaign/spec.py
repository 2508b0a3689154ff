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

An external stack (harness.external: a process that talks MAVLink to the
vehicle and reads its camera as a stream) is named by ``stack`` instead of
detectors, estimators and controllers, in ``[campaign]`` or in a group, so a
campaign can fly it beside a built-in stack at the same conditions::

    [[campaign.groups]]
    sites = ["aruco"]
    stack = {process = ["python", "examples/external/aruco_precland.py"], autopilot = "px4"}

Distributions (one per parameter): a plain value (fixed), ``{choice = [...]}``,
``{uniform = [lo, hi]}``, ``{normal = [mu, sigma], clip = [lo, hi]}`` (``clip``
defaults to the parameter's own allowed range) or ``{grid = [...]}``. Every
value a distribution can produce is checked against the parameter's range
when the spec is loaded. Parameters, their units, ranges, defaults and docs:
``harness.campaign.params`` (``harness campaign --explain SPEC`` prints them).

A detector/estimator/controller entry is a built-in name or an import path
``module:Class`` (harness.plugins); it is imported and its options validated
at load time, so a bad plug-in is one ConfigError before anything runs.

Loading is two steps. The document's shape (unknown keys, types, ranges, the
name-or-table entries, the distributions) is a pydantic model
(``CampaignTable``, harness.validation); what needs the world is checked
after it: that every site exists, every plug-in imports and takes its
options, and every stack builds and passes its preflight. The result is a
``CampaignSpec``, the frozen value the sampler, the runner and the run
manifest use (its hash names the campaign). Whether every sampled episode can
fly is the sampler's check (``harness.campaign.sampler.sample_episodes``).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, Discriminator, Field, StrictInt, StrictStr, Tag, create_model

from harness.campaign.params import PARAMS, Distribution, check_one_name_per_field, params_table, params_table_for
from harness.config import ConfigError, config_hash, read_toml
from harness.plugins import resolve_class, validate_options
from harness.validation import FiniteFloat, Table, choice_of, fail, table_of, validate
from harness.verdict import SuccessCriteria

ROLES = {"detectors": "detector", "estimators": "estimator", "controllers": "controller"}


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
    """A Monte-Carlo campaign, as loaded (``campaign_from_dict``; the TOML form,
    its defaults and limits: ``campaign_table()``).

    name: label of the campaign and default run-folder name.
    root_seed: the campaign's root seed; episode i is seeded SeedSequence(root_seed, (i,)).
    episodes: episodes per cell (site x detector x estimator x controller x grid point).
    timeout_s: simulated time limit of each episode, s.
    success: what a successful landing is (``[campaign.success]``, harness.verdict).
    params: parameter name -> Distribution (harness.campaign.params).
    groups: the StackGroups beyond the top-level product.
    """

    name: str
    root_seed: int
    episodes: int
    sites: tuple[str, ...]
    detectors: tuple[ImplSpec, ...]
    estimators: tuple[ImplSpec, ...]
    controllers: tuple[ImplSpec, ...]
    timeout_s: float
    success: SuccessCriteria
    gl: str
    params: dict[str, Distribution]
    groups: tuple[StackGroup, ...]
    source: str = field(default="<spec>", compare=False)
    #: (site, checkpoint path) of every detector checkpoint the campaign flies, found by its preflight
    checkpoints: tuple[tuple[str, str], ...] = field(default=(), compare=False)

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
        """The campaign's content hash: every compared field (not where it was read from, nor what its preflight found)."""
        return config_hash({f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.compare})


# --- the TOML form (pydantic, harness.validation) -------------------------------

class ImplTable(Table):
    """A role's entry as a table: ``{name = "module:Class", options = {...}}``."""

    name: StrictStr = Field(description="a built-in name or an import path module:Class")
    options: dict[str, Any] = Field(default_factory=dict, description="the implementation's Options")


def _entry(raw: Any) -> Any:
    if not isinstance(raw, (str, dict)):
        raise fail(f"expected a name or a table {{name = ..., options = {{...}}}}, got {raw!r}")
    return raw


#: one role entry, tagged by its TOML type: a name, or a table with options
ImplEntry = Annotated[Annotated[StrictStr, Tag("<name>")] | Annotated[ImplTable, Tag("<table>")],
                      Discriminator(lambda raw: "<name>" if isinstance(raw, str) else "<table>"),
                      BeforeValidator(_entry)]


def _impls(role: str) -> Any:
    """The type of a role's list; a single entry stands for a list of one."""
    def listed(raw: Any) -> Any:
        raw = [raw] if isinstance(raw, (str, dict)) else raw
        if not isinstance(raw, list) or not raw:
            raise fail(f"expected a non-empty list of {role} names or tables")
        return raw

    return Annotated[list[ImplEntry], BeforeValidator(listed)]


Detectors, Estimators, Controllers = (_impls(role) for role in ROLES.values())
GlBackend = choice_of(("osmesa", "egl"))


def _site_list(raw: Any) -> Any:
    if not isinstance(raw, list):
        raise fail(f"expected a list of site names, got {type(raw).__name__} {raw!r}")
    return raw


def _sites_distinct(sites: list[str]) -> list[str]:
    if not sites:
        raise fail("expected at least one site")
    if len(set(sites)) != len(sites):
        raise fail("a site is listed twice")
    return sites


Sites = Annotated[list[StrictStr], BeforeValidator(_site_list), AfterValidator(_sites_distinct),
                  Field(description="site names (scenes/) or paths to site TOMLs")]


StackEntry = dict[StrictStr, Any]
_STACK_DOC = ("an external stack (a process over MAVLink) in place of detectors, estimators and controllers: "
              "{process = [...], autopilot = \"px4\" | \"ardupilot\", ...} (harness.external.session)")


class GroupTable(Table):
    """``[[campaign.groups]]``: one more product; what it leaves out is the campaign's."""

    unknown_hint = "; a group sets sites, detectors, estimators, controllers, stack"
    sites: Sites | None = None
    stack: StackEntry | None = Field(None, description=_STACK_DOC)
    detectors: Detectors | None = None
    estimators: Estimators | None = None
    controllers: Controllers | None = None


def _groups(raw: Any) -> Any:
    if not isinstance(raw, list) or not all(isinstance(g, dict) for g in raw):
        raise fail("expected an array of tables [[campaign.groups]]")
    return raw


SuccessTable = table_of(SuccessCriteria)


class CampaignFields(Table):
    """``[campaign]`` less its params (``CampaignTable`` adds them: see ``campaign_table``)."""

    name: StrictStr = Field("campaign", description="label of the campaign and default run-folder name")
    root_seed: Annotated[StrictInt, Field(ge=0)] = Field(
        0, description="episode i is seeded SeedSequence(root_seed, spawn_key=(i,))")
    episodes: Annotated[StrictInt, Field(ge=1, le=1_000_000)] = Field(1, description="episodes per cell")
    sites: Sites = ["L3"]
    detectors: Detectors = Field(["frcnn"], description="detectors to fly (harness.plugins)")
    estimators: Estimators = Field(["kalman"], description="estimators to fly")
    controllers: Controllers = Field(["paper"], description="controllers to fly")
    stack: StackEntry | None = Field(None, description=_STACK_DOC)
    timeout_s: Annotated[FiniteFloat, Field(ge=1.0, le=3600.0)] = Field(
        120.0, description="simulated time limit of each episode, s")
    success: SuccessTable = Field(default_factory=SuccessTable, description="what a successful landing is")
    gl: GlBackend = Field("osmesa", description="the renderer's GL backend")
    groups: Annotated[list[GroupTable], BeforeValidator(_groups)] = Field(
        default_factory=list, description="further products of sites x stacks")


def campaign_table(data: Any = None) -> type[Table]:
    """The pydantic model of a campaign TOML document (``{campaign = {...}}``)
    with the parameter table (harness.campaign.params) for the parameters
    ``data`` (the parsed document) sets."""
    campaign = data.get("campaign") if isinstance(data, dict) else None
    params = campaign.get("params") if isinstance(campaign, dict) else None
    return _campaign_table(params_table_for(params) if params is not None else params_table(frozenset()))


@functools.cache
def _campaign_table(params: type[Table]) -> type[Table]:
    table = create_model("CampaignTable", __base__=CampaignFields,
                         params=(params, Field(default_factory=params, description="how the parameters vary")))

    class CampaignDocument(Table):
        unknown_hint = " (expected only [campaign])"
        campaign: table

    return CampaignDocument


# --- from the TOML form to a CampaignSpec ---------------------------------------

def _impl_specs(entries: list, role: str, source: str, path: str) -> tuple[ImplSpec, ...]:
    """ImplSpecs of a role's validated entries, each class imported and its options checked."""
    out = []
    for i, entry in enumerate(entries):
        p = f"{path}[{i}]"
        impl = ImplSpec(entry) if isinstance(entry, str) else ImplSpec(entry.name, dict(entry.options))
        cls = resolve_class(role, impl.name, source, p if isinstance(entry, str) else f"{p}.name")
        validate_options(cls, impl.options, source, f"{p}.options")
        out.append(impl)
    labels = [i.name for i in out]
    dup = sorted({n for n in labels if labels.count(n) > 1})
    if dup:
        raise ConfigError(source, path, f"{role} {dup[0]!r} is listed twice")
    return tuple(out)


def _stack_impls(table, raw: dict, source: str, path: str) -> dict | None:
    """The roles of a table's external ``stack`` (all three "external", its
    options the detector's), or None where it names none. A stack beside
    detectors, estimators or controllers in the same table is an error."""
    if table.stack is None:
        return None
    both = [key for key in ROLES if key in raw]
    if both:
        raise ConfigError(source, f"{path}.{both[0]}", "an external stack replaces detectors, estimators and "
                                                     "controllers: set stack or them, not both")
    cls = resolve_class("detector", "external", source, f"{path}.stack")
    validate_options(cls, dict(table.stack), source, f"{path}.stack")
    ext = ImplSpec("external", dict(table.stack))
    return {"detectors": (ext,), "estimators": (ImplSpec("external"),), "controllers": (ImplSpec("external"),)}


def campaign_from_dict(data: dict, source: str = "<spec>") -> CampaignSpec:
    """Build and validate a CampaignSpec from a parsed TOML document."""
    table = validate(campaign_table(data), data, source).campaign
    _check_sites(table.sites, source, "campaign.sites")
    impls = _stack_impls(table, data["campaign"], source, "campaign")
    if impls is None:
        impls = {key: _impl_specs(getattr(table, key), role, source, f"campaign.{key}") for key, role in ROLES.items()}
    groups = []
    for i, g in enumerate(table.groups):
        p = f"campaign.groups[{i}]"
        sites = table.sites
        if g.sites is not None:
            sites = g.sites
            _check_sites(sites, source, f"{p}.sites")
        mine = _stack_impls(g, data["campaign"]["groups"][i], source, p) or {
            key: impls[key] if getattr(g, key) is None else _impl_specs(getattr(g, key), role, source, f"{p}.{key}")
            for key, role in ROLES.items()}
        groups.append(StackGroup(tuple(sites), mine["detectors"], mine["estimators"], mine["controllers"]))
    order = [k for k in data["campaign"].get("params", {}) if k in PARAMS]
    check_one_name_per_field(order, source, "campaign.params")
    spec = CampaignSpec(
        name=table.name, root_seed=table.root_seed, episodes=table.episodes, sites=tuple(table.sites), **impls,
        timeout_s=table.timeout_s, success=table.success.build(), gl=table.gl,
        params=table.params.distributions(order), groups=tuple(groups), source=source)
    return dataclasses.replace(spec, checkpoints=_preflight_stacks(spec, source))


def _preflight_stacks(spec: CampaignSpec, source: str) -> tuple[tuple[str, str], ...]:
    """Build every detector, estimator and controller once and run its
    preflight for every site it will fly (harness.plugins): a
    missing or corrupt checkpoint, or a plug-in whose constructor raises, is
    one ConfigError now, before the first episode. Returns the (site,
    checkpoint) pairs of the detectors that name theirs (``checkpoint_for``)."""
    from harness.camera.site import load_site
    from harness.plugins import build, preflight

    found: dict[tuple[str, str], None] = {}
    for gi, group in enumerate(spec.stack_groups):
        prefix = "campaign" if gi == 0 else f"campaign.groups[{gi - 1}]"
        for key, role in ROLES.items():
            for i, impl in enumerate(getattr(group, key)):
                path = f"{prefix}.{key}[{i}]"
                try:
                    obj = build(role, impl.name, impl.options, source, path)
                except ConfigError:
                    raise
                except Exception as e:
                    raise ConfigError(source, path, f"cannot build {impl.name!r}: {type(e).__name__}: {e}") from None
                for site in group.sites:
                    name = load_site(site).name or site
                    preflight(obj, name, source, path)
                    if role == "detector" and hasattr(obj, "checkpoint_for"):
                        found[(name, str(obj.checkpoint_for(name)))] = None
    return tuple(found)


def _check_sites(sites: list[str], source: str, path: str) -> None:
    """Every site exists (its TOML loads); the list's shape is CampaignTable's."""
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
