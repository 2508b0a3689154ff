"""What the Flight and the episode loop ask of a navigation: the harness's
counterpart of ECL's ``EstimatorInterface``.

The harness has four navigations: the error-process levels ``ideal``,
``typical`` and ``poor`` (``harness.dynamics.navigation.Navigation``) and
PX4's EKF2 on simulated sensors (``harness.dynamics.ekf2.Ekf2Navigation``).
Both classes implement ``NavigationModel``; the Flight
(harness/dynamics/flight.py) and the loop (harness/episode/) use only what it
names, so a fifth navigation is a class with these members, and
``tests/dynamics/test_nav_interface.py`` runs one contract over all four.

Frames and units: NED world frame, m, m/s, s, as in harness/types.py.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from harness.types import NavState, VehicleState


@runtime_checkable
class NavigationModel(Protocol):
    """The autopilot's estimate of the vehicle, one ``NavState`` per control step."""

    @property
    def velocity_error_ned_mps(self) -> np.ndarray | None:
        """The velocity error (estimate minus truth, NED, m/s) the Flight writes
        into the autopilot's velocity loop before each control step; None where
        the navigation writes its own error from its per-physics-step hook
        (``bind``), as EKF2 does."""

    @property
    def status(self) -> dict:
        """The filter's own status flags and test ratios for telemetry (ECL's
        names); empty for a navigation that has none."""

    @property
    def host_s(self) -> float:
        """Host wall time spent in this navigation during flight, s, timed
        apart from the physics stage (0.0: it is not split off, and its time
        stays in the physics stage)."""

    @property
    def clock_reads(self) -> int:
        """How many times the navigation read the host clock for ``host_s``
        (the loop's timing subtracts their cost)."""

    def bind(self, vehicle, steps_per_control: int) -> Callable[[], None] | None:
        """Attach to ``vehicle`` (a JSBSimVehicle) at its start pose, with
        ``steps_per_control`` physics steps per control step (the control
        period is that many of ``vehicle.dt_s``). Returns a hook the Flight
        calls after every physics step, or None for none."""

    def start_moving(self, velocity_ned_mps: np.ndarray, thrust_accel_ned_mps2: np.ndarray) -> None:
        """On a moving carrier, called before ``bind``: the vehicle starts at
        this world velocity (m/s) in a trim of this thrust per unit mass (NED,
        m/s^2), so a navigation with a warm-up warms up moving with it."""

    def estimate(self, state: VehicleState, ground_height_m: float = 0.0) -> NavState:
        """The estimate at ``state.t_s`` (the truth, which only the navigation
        sees), called once per control step in time order; a call at the same
        time as the last returns the same estimate. ``ground_height_m``: the
        ground's height under the vehicle, m up, for range sensors."""
