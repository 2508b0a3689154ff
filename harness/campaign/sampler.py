"""Campaign spec + root seed -> one EpisodeSpec per episode.

Episode ``i`` gets ``root_seed`` = the campaign's root seed and ``index`` = i.
Its cell (site, detector, estimator, controller, grid point) follows from i
alone: cells are enumerated in a fixed order and ``episodes`` consecutive
indices share a cell. Every random draw of episode i comes from
``Streams(episode_seed(root_seed, i)).rng("scenario")``, in the sorted order of
parameter names, so an episode's parameters never depend on the others or on
the order in which episodes run.

``sample_episodes`` is also the check that every episode can be flown: a
combination of values that no episode can fly (turbulence with no mean wind,
fault_* parameters without a fault) is one ConfigError naming the spec, raised
before anything runs (the campaign and search commands sample first).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

from harness.campaign.params import group_values
from harness.campaign.spec import CampaignSpec
from harness.config import ConfigError
from harness.episode.spec import EpisodeSpec
from harness.faults import FaultSpec
from harness.seeding import Streams, episode_seed


def cells(spec: CampaignSpec) -> list[dict]:
    """The campaign's cells in index order: each a dict of its fixed choices."""
    grid = spec.grid_params
    out = []
    for group in spec.stack_groups:
        for site, det, est, ctl, *gvals in itertools.product(
            group.sites, group.detectors, group.estimators, group.controllers,
            *(spec.params[k].values for k in grid),
        ):
            out.append({"site": site, "detector": det, "estimator": est, "controller": ctl, "grid": dict(zip(grid, gvals))})
    return out


def episode_spec(spec: CampaignSpec, index: int, cell_table: list[dict] | None = None) -> EpisodeSpec:
    """The EpisodeSpec of episode ``index`` of campaign ``spec``."""
    if not 0 <= index < spec.n_episodes:
        raise IndexError(f"episode {index} is outside 0..{spec.n_episodes - 1}")
    cell = (cell_table or cells(spec))[index // spec.episodes]
    rng = Streams(episode_seed(spec.root_seed, index)).rng("scenario")
    values = dict(cell["grid"])
    for name in sorted(spec.params):
        dist = spec.params[name]
        if dist.kind != "grid":
            values[name] = dist.sample(rng)
    return build_episode(spec, cell, values, index)


def build_episode(spec: CampaignSpec, cell: dict, values: dict, index: int) -> EpisodeSpec:
    """The EpisodeSpec of one episode of ``spec`` from its cell (site and stack),
    its parameter values (every campaign parameter, grid ones included) and
    its index (which seeds it): one builder for the sampler and the failure
    search (harness.search), so a searched episode is an ordinary one."""
    parts = group_values(values)
    base = EpisodeSpec()
    fault = parts["fault"]
    if fault and "kind" not in fault:
        raise ValueError("fault_* parameters need the fault parameter (its kind)")
    return EpisodeSpec(
        site=cell["site"],
        detector=cell["detector"].name,
        detector_options=dict(cell["detector"].options),
        estimator=cell["estimator"].name,
        estimator_options=dict(cell["estimator"].options),
        controller=cell["controller"].name,
        controller_options=dict(cell["controller"].options),
        wind=dataclasses.replace(base.wind, **parts["wind"]),
        start=dataclasses.replace(base.start, **parts["start"]),
        nav=dataclasses.replace(base.nav, **parts["nav"]),
        latency=dataclasses.replace(base.latency, **parts["latency"]),
        faults=(FaultSpec(**fault),) if fault else (),
        camera=dict(parts["camera"]),
        platform=dict(parts["platform"]),
        obstacle=dataclasses.replace(base.obstacle, **parts["obstacle"]),
        timeout_s=spec.timeout_s,
        success=spec.success,
        gl=spec.gl,
        root_seed=spec.root_seed,
        index=index,
        **parts[""],
    )


def sample_episodes(spec: CampaignSpec) -> list[EpisodeSpec]:
    """All episodes of the campaign, in index order; an episode that cannot be
    built is a ConfigError of the spec (sampling is cheap: tens of
    microseconds an episode)."""
    table = cells(spec)
    try:
        episodes = [episode_spec(spec, i, table) for i in range(spec.n_episodes)]
        for ep in episodes:
            problem = start_problem(ep)
            if problem:
                raise ValueError(f"episode {ep.index}: {problem}")
        return episodes
    except (ValueError, TypeError) as e:
        msg = e.message if isinstance(e, ConfigError) else str(e)
        raise ConfigError(spec.source, "campaign.params", f"a sampled episode is invalid: {msg}") from None


def start_problem(ep: EpisodeSpec) -> str:
    """Why episode ``ep`` cannot start -- its airframe inside one of the
    site's or the campaign's obstacles (harness.dynamics.obstacles) -- or ''."""
    from harness.camera.site import load_site

    site = load_site(ep.site)
    if ep.obstacle.kind == "none" and not site.obstacles:
        return ""
    from harness.camera.scene import scene_obstacles
    from harness.dynamics import obstacles
    from harness.dynamics.vehicle import rotor_hubs_of

    placed = scene_obstacles(site, ep.obstacle if ep.obstacle.kind != "none" else None, ep.pad_scale)
    field = obstacles.ObstacleField(placed, obstacles.airframe_points_frd_m(rotor_hubs_of(ep.aircraft)))
    st = ep.start
    return obstacles.start_problem(field, (st.north_m, st.east_m, -st.alt_m), math.radians(st.yaw_deg))
