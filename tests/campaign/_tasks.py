"""A small real, picklable episode function for executor and store tests.

``seeded_episode`` computes a row from the episode's own random stream (no
physics), so determinism across executors, errors and kills can be tested in
milliseconds. ``HARNESS_TEST_HOLD="K:PATH"`` holds every episode of index K
or more until it gets a shared lock on file PATH (kill tests: the test holds
the exclusive lock, so exactly episodes 0..K-1 can finish, whatever the
timing); ``HARNESS_TEST_RAISE="3,5"`` makes those episode indices raise.
_gated.GatedPaperController is the paper's controller behind the same gate,
for kill tests of real episodes.
"""

from __future__ import annotations

import fcntl
import functools
import os
from types import SimpleNamespace

import numpy as np
import pandas as pd

from harness.campaign.executors import run_task
from harness.episode.result import empty_metrics, provenance_columns, spec_columns
from harness.seeding import Streams, episode_seed


def gate_spec() -> tuple[int, str] | None:
    k, sep, path = os.environ.get("HARNESS_TEST_HOLD", "").partition(":")
    return (int(k), path) if sep else None


def wait_at(path: str) -> None:
    """Block until the exclusive flock the test holds on ``path`` is released
    (a blocking wait on an event, no clock; once released, every later call
    passes at once)."""
    with open(path) as f:
        fcntl.flock(f, fcntl.LOCK_SH)


def hold(index: int) -> None:
    """Under ``HARNESS_TEST_HOLD="K:PATH"``, hold an episode of index >= K at the gate."""
    gate = gate_spec()
    if gate and index >= gate[0]:
        wait_at(gate[1])


def seeded_episode(spec) -> SimpleNamespace:
    hold(spec.index)
    if spec.index in {int(i) for i in os.environ.get("HARNESS_TEST_RAISE", "").split(",") if i}:
        raise RuntimeError(f"episode {spec.index} asked to fail")
    rng = Streams(episode_seed(spec.root_seed, spec.index)).rng("sensor")
    err_n, err_e = rng.normal(0.0, 0.1 + 0.02 * spec.wind.speed_mps, 2)
    landed = bool(rng.random() < 0.85)
    row = spec_columns(spec, spec.illumination)
    m = empty_metrics()
    err = float(np.hypot(err_n, err_e))
    on_pad = landed and err < 0.25  # as if the pad were a 0.5 m disc
    outcome = "LANDED_ON_PAD" if on_pad else "LANDED_OFF_PAD" if landed else "TIMEOUT"
    m.update(
        outcome=outcome, reason="touchdown" if landed else "time limit", success=on_pad,
        verdict_reason="" if on_pad else outcome.lower().replace("_", " "), on_pad=on_pad if landed else None,
        pad_margin_m=0.25 - err if landed else None,
        landing_error_m=err, landing_error_north_m=float(err_n),
        landing_error_east_m=float(err_e), heading_error_rad=float(rng.normal(0, 0.05)),
        touchdown_speed_mps=float(rng.uniform(0.1, 0.4)), mean_descent_speed_mps=float(rng.uniform(0.2, 0.3)),
        landing_time_s=float(rng.uniform(35, 50)), detection_accuracy=float(rng.uniform(0.85, 1.0)), detection_accuracy_paper=float(rng.uniform(0.8, 1.0)),
        false_detections=0, frames=800, frames_visible=790, mean_frame_ms=1.0, cpu_percent=50.0,
        sim_time_s=40.0, wall_time_s=0.01,
    )
    row.update(m)
    row.update(provenance_columns(spec))
    t = np.arange(0.0, 2.0, 0.05)
    tel = pd.DataFrame({
        "t_s": t,
        "pos_n_m": spec.start.north_m * (1 - t / 2) + err_n * t / 2,
        "pos_e_m": spec.start.east_m * (1 - t / 2) + err_e * t / 2,
        "alt_m": spec.start.alt_m * (1 - t / 2) + 0.3,
        "vel_n_mps": 0.0, "vel_e_mps": 0.0, "vel_d_mps": spec.start.alt_m / 2,
        "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": np.radians(spec.start.yaw_deg),
    })
    return SimpleNamespace(row=row, telemetry=tel)


seeded_task = functools.partial(run_task, episode_fn=seeded_episode)
