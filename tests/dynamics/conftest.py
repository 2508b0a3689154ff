"""Shared helpers for the flight-dynamics tests (real JSBSim, no mocks)."""

import numpy as np
import pytest

from harness.dynamics.flight import Flight
from harness.dynamics.wind import WindSpec
from harness.seeding import Streams


@pytest.fixture
def make_flight():
    made = []

    def _make(alt_m=10.0, control_hz=240, wind=None, seed=1, vel=(0.0, 0.0, 0.0), yaw_rad=0.0):
        f = Flight(
            "f450", physics_hz=240, control_hz=control_hz, init_pos_ned_m=np.array([0.0, 0.0, -alt_m]),
            init_yaw_rad=yaw_rad, init_vel_ned_mps=np.array(vel), wind=wind or WindSpec(),
            streams=Streams.from_seed(seed),
        )
        made.append(f)
        return f

    yield _make
    for f in made:
        f.close()
