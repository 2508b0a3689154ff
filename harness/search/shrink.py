"""Distinct failures and their shrinking toward the campaign's nominal values.

Distinct: two failures are the same failure when they fail the same way
(``failure_kind``: the outcome of an episode that did not land, the verdict's
reason with its figures taken out for one that did) and their parameters lie
within DISTINCT_DISTANCE of each other on every dimension (scaled to the
dimension's range; two different categories are 1 apart). The failures are
taken worst margin first, so each distinct failure is represented by its
lowest-margin episode.

Shrinking (``Shrinker``): one dimension at a time, in the space's order, the
parameter moves toward its nominal value (harness.search.space): first all
the way; if the episode then no longer fails the same way, by bisection
between the nominal (passes) and the value that still fails, ``steps``
episodes in all for that dimension. A change is kept only while the episode
still fails the same way. Each step is an ordinary episode with its own
index (and so its own seeds): the minimal counterexample fails in its own
right, not only under the noise draws of the episode it came from.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator
from typing import Any

from harness.search.space import Dimension, SearchSpace
from harness.types import Outcome

#: Chosen here: failures closer than a quarter of every dimension's range are
#: one failure; a quarter keeps a cluster of TPE's neighbouring trials as one,
#: while failures in different corners of the space stay apart.
DISTINCT_DISTANCE = 0.25
#: Chosen here: episodes a dimension may spend while shrinking: the jump to
#: nominal, then two halvings (within a quarter of the distance to nominal).
DEFAULT_STEPS_PER_DIMENSION = 3


def failure_kind(row: dict) -> str:
    """How an episode failed, without its figures: "TIMEOUT", "landed off the
    pad", "touchdown at # m/s, over the # m/s limit" ..."""
    outcome = Outcome(row["outcome"])
    if not outcome.landed:
        return str(outcome)
    return re.sub(r"\d+(\.\d+)?", "#", str(row.get("verdict_reason") or outcome))


def values_of(space: SearchSpace, row: dict) -> dict:
    """The dimension values of a stored search row (its ``search_values``, JSON)."""
    vals = row["search_values"]
    vals = json.loads(vals) if isinstance(vals, str) else vals
    return {d.name: vals[d.name] for d in space.dims}


def distinct_failures(space: SearchSpace, failures: list[dict]) -> list[dict]:
    """The failing rows (each with ``search_values`` and ``robustness_margin``)
    that stand for a distinct failure, lowest margin first."""
    kept: list[dict] = []
    for row in sorted(failures, key=lambda r: (r["robustness_margin"], r["index"])):
        kind = failure_kind(row)
        if not any(failure_kind(k) == kind and space.distance(values_of(space, k), values_of(space, row)) <= DISTINCT_DISTANCE
                   for k in kept):
            kept.append(row)
    return kept


def _same(dim: Dimension, a: Any, b: Any) -> bool:
    if dim.kind == "float":
        return math.isclose(float(a), float(b), rel_tol=0.0, abs_tol=1e-9 * (dim.hi - dim.lo))
    return a == b


class Shrinker:
    """Shrinks one failure: ``next()`` gives the next candidate values (None when
    done), ``tell(row)`` the row its episode produced.

    ``current`` and ``current_row`` are the smallest failing values so far and
    their row (the original until a step is kept).
    """

    def __init__(self, space: SearchSpace, row: dict, steps: int = DEFAULT_STEPS_PER_DIMENSION):
        if steps < 1:
            raise ValueError("steps must be >= 1")
        self.space, self.steps = space, steps
        self.original = row
        self.kind = failure_kind(row)
        self.current = values_of(space, row)
        self.current_row = row
        self.episodes = 0
        self._gen = self._plan()
        self._pending: dict | None = None
        self._last: dict | None = None
        self.done = False

    def still_fails(self, row: dict) -> bool:
        m = row.get("robustness_margin")
        return m is not None and m < 0 and failure_kind(row) == self.kind

    def _plan(self) -> Iterator[dict]:
        nominal = self.space.nominal()
        for dim in self.space.dims:
            x, n = self.current[dim.name], nominal[dim.name]
            if _same(dim, x, n):
                continue
            if (yield {**self.current, dim.name: n}):
                continue
            if dim.kind != "float":
                continue
            lo, hi = float(n), float(x)  # lo passes, hi fails
            for _ in range(self.steps - 1):
                mid = 0.5 * (lo + hi)
                if (yield {**self.current, dim.name: mid}):
                    hi = mid
                else:
                    lo = mid

    def next(self) -> dict | None:
        """The next candidate's values, or None when shrinking is over."""
        if self.done:
            return None
        try:
            self._pending = next(self._gen) if self._last is None else self._gen.send(self._last)
        except StopIteration:
            self.done = True
            return None
        return self._pending

    def tell(self, row: dict | None) -> None:
        """The row of the last candidate's episode (None: it could not fly)."""
        self.episodes += 1
        ok = row is not None and self.still_fails(row)
        if ok:
            self.current, self.current_row = dict(self._pending), row
        self._last = ok

    def changed(self) -> dict:
        """{dimension: (original, shrunk, nominal)} for every dimension the shrunk
        counterexample does not have at its nominal value."""
        nominal = self.space.nominal()
        orig = values_of(self.space, self.original)
        return {d.name: (orig[d.name], self.current[d.name], nominal[d.name])
                for d in self.space.dims if not _same(d, self.current[d.name], nominal[d.name])}
