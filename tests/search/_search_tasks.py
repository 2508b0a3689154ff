"""A synthetic, picklable episode for the search tests: no physics, milliseconds.

Its landing error grows with the wind and the start's north offset, so its
failures lie in one small corner of the space (strong wind from a northern
start: about 2 % of the box the tests search), and the margin grows smoothly
toward it, as a real episode's pad margin does with the wind; its seed stream adds a little
scatter, as a real episode's noise does.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

from harness.campaign.executors import run_task
from harness.episode.result import empty_metrics, provenance_columns, spec_columns
from harness.seeding import Streams, episode_seed

PAD_HALF_M = 0.5


def corner_episode(spec) -> SimpleNamespace:
    rng = Streams(episode_seed(spec.root_seed, spec.index)).rng("sensor")
    # off the pad where wind_speed_mps * (start_north_m + 3) > 48: about 2 % of the tests' box
    drift_m = PAD_HALF_M * spec.wind.speed_mps * (spec.start.north_m + 3.0) / 48.0 + rng.normal(0.0, 0.01)
    err = abs(drift_m)
    on_pad = err <= PAD_HALF_M
    row = spec_columns(spec, spec.illumination)
    m = empty_metrics()
    m.update(outcome="LANDED_ON_PAD" if on_pad else "LANDED_OFF_PAD", reason="touchdown", success=on_pad,
             verdict_reason="" if on_pad else "landed off the pad", on_pad=on_pad, pad_margin_m=PAD_HALF_M - err,
             landing_error_m=err, landing_error_north_m=err, landing_error_east_m=0.0, heading_error_rad=0.0,
             touchdown_speed_mps=0.3, mean_descent_speed_mps=0.25, landing_time_s=40.0, frames=10,
             sim_time_s=40.0, wall_time_s=0.001)
    row.update(m)
    row.update(provenance_columns(spec))
    return SimpleNamespace(row=row, telemetry=None)


corner_task = functools.partial(run_task, episode_fn=corner_episode)
