"""A multirotor in steady flight through moving air: the thrust and attitude
at which it holds its velocity against its drag, and the autopilot's
velocity-loop integrators that command them.

Why: a vehicle that matched a moving carrier's speed on its approach flies
through the air at the carrier's speed (less the wind), tilted against its
drag, its velocity loop's integrators holding that tilt. Started level with
empty integrators instead, it is braked by the drag in its first second
(2.4 m/s^2 at 13 m/s of air) and tilts 20-37 deg to catch up, and its
fixed downward camera swings off the pad (measured on development seeds of
the moving campaign, never a reported run). On a moving carrier the episode
therefore starts from this trim (harness.dynamics.flight).

Frames and units: NED, m/s and m/s^2; R_WB maps body FRD to NED. Newton in
the carrier's frame (harness.dynamics.carrier), at rest in it:
thrust + drag + m g = m a_frame, so the thrust per unit mass is
a_frame - g - drag / m. The drag is the aircraft's own (its FCS's ``drag``
channel): rotor drag linear in the body-axis air velocity and scaled by
thrust over weight, plus quadratic body drag.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from harness import frames

#: Fixed-point iterations of the thrust direction (chosen here: the drag
#: changes with the attitude by a few percent of itself; 8 passes settle it
#: to far below a micro-radian).
TRIM_ITERATIONS = 8


@dataclasses.dataclass(frozen=True)
class DragModel:
    """The aircraft's drag parameters (its FCS's ``ap/param/*``): rotor drag
    N per m/s at hover thrust, body drag areas m^2, air density kg/m^3, mass kg."""

    rotor_drag_nspm: float
    body_cda_xy_m2: float
    body_cda_z_m2: float
    air_density_kgpm3: float
    mass_kg: float

    def force_body_n(self, air_vel_body_mps: np.ndarray, thrust_n: float) -> np.ndarray:
        """Drag (N, body FRD) at the vehicle's velocity through the air ``air_vel_body_mps`` (body FRD)."""
        u, v, w = (float(x) for x in air_vel_body_mps)
        k = self.rotor_drag_nspm * thrust_n / (self.mass_kg * frames.G_MPS2)
        q_xy, q_z = 0.5 * self.air_density_kgpm3 * self.body_cda_xy_m2, 0.5 * self.air_density_kgpm3 * self.body_cda_z_m2
        return np.array([-u * (k + q_xy * abs(u)), -v * (k + q_xy * abs(v)), -q_z * w * abs(w)])


def thrust_attitude(f_ned: np.ndarray, yaw: float) -> np.ndarray:
    """(n, 3, 3) R_WB of a multirotor whose thrust (body -z) opposes the
    specific force ``f_ned`` (n, 3), at heading ``yaw`` (rad)."""
    z_b = -f_ned / np.linalg.norm(f_ned, axis=1, keepdims=True)
    x_c = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    y_b = np.cross(z_b, x_c)
    y_b /= np.linalg.norm(y_b, axis=1, keepdims=True)
    x_b = np.cross(y_b, z_b)
    return np.stack([x_b, y_b, z_b], axis=2)


@dataclasses.dataclass(frozen=True)
class Trim:
    """A steady state: thrust per unit mass (NED, m/s^2, along body -z), its
    attitude R_WB and Euler angles (rad), the total thrust (N)."""

    thrust_accel_ned_mps2: np.ndarray
    R_WB: np.ndarray
    euler_rad: np.ndarray
    thrust_n: float


def steady_flight(drag: DragModel, air_vel_ned_mps, frame_acc_ned_mps2, yaw_rad: float) -> Trim:
    """The Trim that holds a vehicle at rest in a frame accelerating at
    ``frame_acc_ned_mps2`` while it moves through the air at ``air_vel_ned_mps``
    (its velocity less the air's, NED), heading ``yaw_rad``."""
    v_air = np.asarray(air_vel_ned_mps, float).reshape(3)
    base = np.asarray(frame_acc_ned_mps2, float).reshape(3) - np.array([0.0, 0.0, frames.G_MPS2])
    thrust_acc = base
    for _ in range(TRIM_ITERATIONS):
        R = thrust_attitude(thrust_acc[None, :], yaw_rad)[0]
        thrust_n = drag.mass_kg * float(np.linalg.norm(thrust_acc))
        d_ned = R @ drag.force_body_n(R.T @ v_air, thrust_n)
        thrust_acc = base - d_ned / drag.mass_kg
    R = thrust_attitude(thrust_acc[None, :], yaw_rad)[0]
    return Trim(thrust_acc, R, frames.euler_from_R_WB(R), drag.mass_kg * float(np.linalg.norm(thrust_acc)))


def velocity_loop_integrators(trim: Trim, g_mps2: float = frames.G_MPS2) -> tuple[float, float, float]:
    """(north, east, down) acceleration integrators of the autopilot's
    velocity loop (aircraft/f450/Systems/f450_autopilot.xml) that command
    ``trim`` with no velocity error: the inverse of its tilt set-points
    (pitch = -atan(a_fwd / g), roll = atan(a_right cos(pitch) / g)) and of its
    collective (thrust = m (g - a_down) / (cos(roll) cos(pitch)))."""
    roll, pitch, yaw = (float(x) for x in trim.euler_rad)
    a_fwd = -g_mps2 * math.tan(pitch)
    a_right = g_mps2 * math.tan(roll) / math.cos(pitch)
    a_n = math.cos(yaw) * a_fwd - math.sin(yaw) * a_right
    a_e = math.sin(yaw) * a_fwd + math.cos(yaw) * a_right
    mass_kg = trim.thrust_n / float(np.linalg.norm(trim.thrust_accel_ned_mps2))
    a_d = g_mps2 - trim.thrust_n * math.cos(roll) * math.cos(pitch) / mass_kg
    return a_n, a_e, a_d
