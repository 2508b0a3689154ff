"""The search space of a campaign: its parameter distributions as bounds.

Every campaign parameter that can take more than one value is a dimension:

- ``uniform = [lo, hi]``: a float in [lo, hi]; nominal: the midpoint;
- ``normal = [mu, sigma]`` with its clip range [lo, hi]: a float in
  [lo, hi] (the search treats the clip range as the box; it does not weigh
  the tails less, it looks for failures, not their frequency); nominal: mu;
- ``choice`` and ``grid``: categorical over the listed values; nominal: the
  first listed value (campaigns list the baseline first, as
  ``wind_speed_mps = {choice = [0, 2, 4]}`` or ``nav = {grid = ["ideal", ...]}``);
- the stacks: one categorical dimension ``stack`` over the campaign's
  (site, detector, estimator, controller) combinations, every group's
  included, when there is more than one; nominal: the first.

Fixed values (and a uniform with lo = hi, a choice of one) are no dimension.
``SearchSpace.episode(values, index)`` builds the EpisodeSpec exactly as the
campaign sampler does (harness.campaign.sampler.build_episode): a searched
episode is an ordinary one, seeded from the campaign's root seed and its index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from harness.campaign.sampler import build_episode, start_problem
from harness.campaign.spec import CampaignSpec
from harness.episode.spec import EpisodeSpec
from harness.errors import HarnessError

STACK = "stack"


@dataclass(frozen=True)
class Dimension:
    """One searched parameter. kind: "float" (lo..hi) or "categorical" (choices)."""

    name: str
    kind: str
    nominal: Any
    lo: float = math.nan
    hi: float = math.nan
    choices: tuple = ()

    def distribution(self):
        """The Optuna distribution of this dimension."""
        import optuna

        if self.kind == "float":
            return optuna.distributions.FloatDistribution(self.lo, self.hi)
        return optuna.distributions.CategoricalDistribution(self.choices)

    def unit(self, value: Any) -> float:
        """Position of ``value`` on this dimension scaled to 0..1 (categorical: its
        rank among the choices), for distances between parameter sets."""
        if self.kind == "float":
            return (float(value) - self.lo) / (self.hi - self.lo)
        return self.choices.index(value) / max(1, len(self.choices) - 1)

    def differs(self, a: Any, b: Any) -> float:
        """How far apart two values are, 0..1: the scaled difference of floats,
        1 for two different categories."""
        if self.kind == "float":
            return abs(self.unit(a) - self.unit(b))
        return 0.0 if a == b else 1.0


def _stack_label(cell: dict) -> str:
    return f"{cell['site']} {cell['detector'].name}/{cell['estimator'].name}/{cell['controller'].name}"


class SearchSpace:
    """The dimensions of campaign ``spec`` and the builder of its episodes."""

    def __init__(self, spec: CampaignSpec):
        self.spec = spec
        self.cells: dict[str, dict] = {}
        for group in spec.stack_groups:
            for site in group.sites:
                for det in group.detectors:
                    for est in group.estimators:
                        for ctl in group.controllers:
                            cell = {"site": site, "detector": det, "estimator": est, "controller": ctl, "grid": {}}
                            label = _stack_label(cell)
                            if label in self.cells:  # same names, other options, in another group
                                label = f"{label} #{len(self.cells)}"
                            self.cells[label] = cell
        dims: list[Dimension] = []
        labels = tuple(self.cells)
        if len(labels) > 1:
            dims.append(Dimension(STACK, "categorical", labels[0], choices=labels))
        self.fixed: dict[str, Any] = {}
        for name in sorted(spec.params):
            d = spec.params[name]
            if d.kind == "fixed":
                self.fixed[name] = d.values[0]
            elif d.kind in ("choice", "grid"):
                if len(d.values) == 1:
                    self.fixed[name] = d.values[0]
                else:
                    dims.append(Dimension(name, "categorical", d.nominal, choices=tuple(d.values)))
            elif d.lo == d.hi:
                self.fixed[name] = d.lo
            else:  # uniform; normal: its clip range is the box
                dims.append(Dimension(name, "float", d.nominal, lo=d.lo, hi=d.hi))
        self.dims = tuple(dims)
        if not self.dims:
            raise HarnessError(f"{spec.source}: nothing to search: every parameter and stack of the campaign is fixed; "
                               "give a parameter a distribution (uniform, normal, choice, grid)")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.dims)

    def nominal(self) -> dict:
        return {d.name: d.nominal for d in self.dims}

    def distributions(self) -> dict:
        return {d.name: d.distribution() for d in self.dims}

    def episode(self, values: dict, index: int) -> EpisodeSpec:
        """The EpisodeSpec with these dimension values; ValueError where the
        combination cannot fly (turbulence with no mean wind, say; a start
        inside an obstacle: harness.campaign.sampler.start_problem)."""
        cell = self.cells[values[STACK]] if STACK in values else next(iter(self.cells.values()))
        params = dict(self.fixed)
        params.update({k: v for k, v in values.items() if k != STACK})
        ep = build_episode(self.spec, cell, params, index)
        problem = start_problem(ep)
        if problem:
            raise ValueError(problem)
        return ep

    def distance(self, a: dict, b: dict) -> float:
        """The largest scaled difference over the dimensions, 0..1."""
        return max(d.differs(a[d.name], b[d.name]) for d in self.dims)
