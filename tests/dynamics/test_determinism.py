"""Same seed -> bit-identical trajectories; another turbulence seed -> another one."""

import numpy as np

from harness.dynamics.flight import Flight
from harness.dynamics.wind import WindSpec
from harness.seeding import Streams, episode_seed
from harness.types import Setpoint


def _trajectory(streams: Streams) -> np.ndarray:
    f = Flight(
        "f450", 240, 20, init_pos_ned_m=np.array([1.0, -2.0, -8.0]), init_yaw_rad=0.3,
        wind=WindSpec(speed_mps=4.0, from_deg=200.0, turbulence="moderate", gust_mps=1.0, gust_start_s=1.0),
        streams=streams,
    )
    rows = []
    for k in range(20 * 6):
        sp = Setpoint(np.array([0.5, 0.2, 0.3 if k > 40 else 0.0]), yaw_rate_rps=0.1)
        s = f.step(sp)
        rows.append(np.concatenate([[s.t_s], s.pos_ned_m, s.vel_ned_mps, s.euler_rad, s.rates_frd_rps]))
    f.close()
    return np.array(rows)


def test_same_seed_bit_identical():
    a = _trajectory(Streams(episode_seed(7, 3)))
    b = _trajectory(Streams(episode_seed(7, 3)))
    assert a.tobytes() == b.tobytes()


def test_different_turbulence_seed_differs():
    a = _trajectory(Streams(episode_seed(7, 3)))
    b = _trajectory(Streams(episode_seed(7, 4)))
    assert Streams(episode_seed(7, 3)).int_seed("turbulence") != Streams(episode_seed(7, 4)).int_seed("turbulence")
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() > 1e-3
