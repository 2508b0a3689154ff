"""A landing pad on a moving carrier (a truck bed, a ship's deck): its solid
parts, and the frame JSBSim flies in while the carrier moves.

Frames and units: world NED (origin at the site centre on the ground or the
mean sea level), metres, seconds, radians. The carrier frame C has its origin
at the pad's centre on the carrier's surface (under the pad), its axes the
pad's (x along the pad's length, y along its width, z down) and moves as
``harness.dynamics.platform_motion`` says; a point q of C is ``P + R q`` in
the world, P the pose's position and R its rotation (R_WB of its Euler angles).

Why a moving frame: JSBSim's ground cannot move (its default ground callback
reports no terrain velocity), so skids on a moving bed would feel friction
against a world-fixed ground. JSBSim therefore integrates the vehicle in a
frame that translates with the pad (its axes stay north, east, down: no
rotation, so no Coriolis or centrifugal terms), the frame's acceleration
entering as the inertial force -m a at the CG (JSBSimVehicle.set_frame). In
that frame the pad's surface is where JSBSim's terrain is, and friction,
springs and dampers act relative to the pad, as on the real carrier. What
the frame does not carry: the carrier's rotation. A turning bed or a rolling
deck does not turn or tilt JSBSim's level ground under a vehicle at rest; the
deck's tilt is judged instead (``Carrier.tip_reason``) and the rows record the
deck's attitude at touchdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness import frames
from harness.dynamics.platform_motion import PlatformMotion, PlatformPose

#: Truck, chosen here: a flatbed of a 7.5 t delivery truck (2.4 m wide, 6.0 m
#: long) with its cab ahead; the pad centred on the bed.
TRUCK_BED_M = (6.0, 2.4)
TRUCK_CAB_M = (2.0, 2.4, 1.6)  # length, width, height above the bed
#: Ship, chosen here: a 40 m patrol vessel's hull (8 m beam) with its
#: helideck aft; the pad is 15 m aft of the hull's centre (as in
#: platform_motion's vessel) and the superstructure 10 m forward of the centre.
SHIP_HULL_M = (40.0, 8.0)
SHIP_PAD_AFT_M = 15.0
SHIP_HOUSE_M = (10.0, 6.0, 5.0)  # length, width, height above the deck
SHIP_HOUSE_FWD_M = 8.0
#: Tip-over on a tilted deck: the angle of the apparent gravity (gravity less
#: the deck's acceleration) from the deck's normal past which a vehicle at
#: rest tips. Chosen here from the F450's skids: half their 0.20 m spacing
#: over the CG's 0.17 m height above their feet, atan(0.10 / 0.17) = 30 deg.
TIP_ANGLE_RAD = math.atan(0.10 / 0.17)


@dataclass(frozen=True)
class CarrierBox:
    """A solid box of the carrier in the carrier frame: centre (x, y), m;
    length along its own x, width along its y, m; its bottom and top heights
    above the frame's origin (up), m; its yaw in the frame (the carrier's
    direction of travel relative to the pad), rad; whether its top is the pad's."""

    name: str
    x_m: float
    y_m: float
    length_m: float
    width_m: float
    bottom_m: float
    top_m: float
    is_pad: bool = False
    yaw_rad: float = 0.0

    def contains(self, x_m: float, y_m: float) -> bool:
        dx, dy = x_m - self.x_m, y_m - self.y_m
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        u, v = c * dx + s * dy, -s * dx + c * dy
        return abs(u) <= 0.5 * self.length_m and abs(v) <= 0.5 * self.width_m


def carrier_boxes(kind: str, pad_size_m: tuple[float, float], pad_top_m: float, surface_height_m: float,
                  travel_yaw_rad: float) -> tuple[CarrierBox, ...]:
    """The carrier's solid parts in the carrier (pad) frame: the pad on top
    of the truck's bed and cab, or of the ship's hull and superstructure.
    ``travel_yaw_rad``: the carrier's direction of travel relative to the
    pad's x axis (its heading less the pad's yaw); the parts are laid out
    along it. Heights above the frame's origin (the surface under the pad)."""
    L, W = pad_size_m
    pad = CarrierBox("pad", 0.0, 0.0, L, W, 0.0, pad_top_m, is_pad=True)
    if kind == "truck":
        parts = [("bed", 0.0, TRUCK_BED_M[0], TRUCK_BED_M[1], -surface_height_m, 0.0),
                 ("cab", 0.5 * (TRUCK_BED_M[0] + TRUCK_CAB_M[0]), TRUCK_CAB_M[0], TRUCK_CAB_M[1],
                  -surface_height_m, TRUCK_CAB_M[2])]
    elif kind == "ship":
        parts = [("hull", SHIP_PAD_AFT_M, SHIP_HULL_M[0], SHIP_HULL_M[1], -surface_height_m, 0.0),
                 ("house", SHIP_PAD_AFT_M + SHIP_HOUSE_FWD_M, SHIP_HOUSE_M[0], SHIP_HOUSE_M[1], 0.0, SHIP_HOUSE_M[2])]
    else:
        return (pad,)
    c, s = math.cos(travel_yaw_rad), math.sin(travel_yaw_rad)
    return (pad,) + tuple(CarrierBox(name, fwd * c, fwd * s, length, width, bottom, top, yaw_rad=travel_yaw_rad)
                          for name, fwd, length, width, bottom, top in parts)


class Carrier:
    """A moving carrier in one episode: its motion, its parts and the frame
    JSBSim flies in (module docstring).

    ``pose(t_s)``: the pad's PlatformPose; ``offset_ned_m(pose)``: the frame's
    offset from the world (the pad's displacement since t = 0, NED, m);
    ``surface_height_m``: the height of the carrier's (or the ground's)
    surface under a world point; ``tip_reason``: the deck's tilt judged.
    """

    def __init__(self, motion: PlatformMotion, boxes: tuple[CarrierBox, ...]):
        self.motion = motion
        self.kind = motion.kind
        self.boxes = boxes
        self.pose0 = motion.pose(0.0)
        self._last: tuple[float, PlatformPose] = (0.0, self.pose0)

    def pose(self, t_s: float) -> PlatformPose:
        """The pad's pose at ``t_s`` (the last one asked for is kept: a control
        step's flight, render and truth ask for the same time in turn)."""
        t, pose = self._last
        if t_s != t:
            pose = self.motion.pose(t_s)
            self._last = (t_s, pose)
        return pose

    def offset_ned_m(self, pose: PlatformPose) -> np.ndarray:
        return np.asarray(pose.pos_ned_m, float) - np.asarray(self.pose0.pos_ned_m, float)

    def box_below(self, pose: PlatformPose, north_m: float, east_m: float) -> CarrierBox | None:
        """The highest part of the carrier over a world north-east point, or None."""
        R = frames.R_WB_from_euler(*pose.euler_rad)
        q = R.T @ (np.array([north_m, east_m, 0.0]) - np.asarray(pose.pos_ned_m, float))
        best = None
        for b in self.boxes:
            if b.contains(float(q[0]), float(q[1])) and (best is None or b.top_m > best.top_m):
                best = b
        return best

    def surface_height_m(self, pose: PlatformPose, north_m: float, east_m: float) -> tuple[float, CarrierBox | None]:
        """World height (up, m) of what lies below a world north-east point
        (the top of the carrier's part there, a tilted plane, else the ground
        or the mean sea at 0), and that part (None off the carrier)."""
        box = self.box_below(pose, north_m, east_m)
        if box is None:
            return 0.0, None
        R = frames.R_WB_from_euler(*pose.euler_rad)
        p0 = np.asarray(pose.pos_ned_m, float) + R @ np.array([0.0, 0.0, -box.top_m])
        n = R[:, 2]  # the carrier's down axis in the world
        z = p0[2] - (n[0] * (north_m - p0[0]) + n[1] * (east_m - p0[1])) / n[2]
        return -float(z), box

    def tip_reason(self, pose: PlatformPose) -> str:
        """Why a vehicle at rest on the deck would tip now, or '': the apparent
        gravity (gravity less the deck's acceleration) in the deck's axes, past
        TIP_ANGLE_RAD from its normal."""
        R = frames.R_WB_from_euler(*pose.euler_rad)
        g_app = R.T @ (np.array([0.0, 0.0, frames.G_MPS2]) - np.asarray(pose.acc_ned_mps2, float))
        angle = math.atan2(math.hypot(g_app[0], g_app[1]), g_app[2])
        if angle <= TIP_ANGLE_RAD:
            return ""
        return (f"tipped over on the {self.kind}'s moving surface: the apparent gravity {math.degrees(angle):.0f} deg "
                f"from its normal, over the {math.degrees(TIP_ANGLE_RAD):.0f} deg the skids hold")


def make_carrier(platform, pad_ne_m, pad_yaw_rad: float, pad_size_m: tuple[float, float], pad_top_m: float,
                 rng: np.random.Generator) -> Carrier:
    """The Carrier of a moving PlatformSpec (harness.dynamics.platform_spec)
    for a pad of ``pad_size_m`` whose top is ``pad_top_m`` above the carrier's
    surface, centred at ``pad_ne_m`` at yaw ``pad_yaw_rad`` at t = 0; the
    ship's waves are drawn from ``rng`` (the episode's "platform" stream)."""
    from harness.dynamics.platform_motion import make_platform_motion

    motion = make_platform_motion(
        platform.kind, pad_pos_ned_m=np.array([pad_ne_m[0], pad_ne_m[1], 0.0]), pad_yaw_rad=pad_yaw_rad,
        surface_height_m=platform.surface_m, speed_mps=platform.speed_mps, heading_deg=platform.heading_deg,
        turn_rate_dps=platform.turn_rate_dps, accel_mps2=platform.accel_mps2, max_speed_mps=platform.max_speed_mps,
        sea_state=platform.sea_state, wave_height_m=platform.wave_height_m, wave_period_s=platform.wave_period_s,
        wave_heading_deg=platform.wave_heading_deg, rng=rng)
    travel = math.radians(platform.heading_deg) - pad_yaw_rad
    return Carrier(motion, carrier_boxes(platform.kind, pad_size_m, pad_top_m, platform.surface_m, travel))


def path_extent_m(carrier: Carrier, duration_s: float, step_s: float = 1.0) -> float:
    """The largest horizontal distance from the origin the pad reaches within ``duration_s``, m."""
    ts = np.arange(0.0, duration_s + step_s, step_s)
    return max(math.hypot(*carrier.pose(float(t)).pos_ned_m[:2]) for t in ts)
