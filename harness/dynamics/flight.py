"""One flight: the JSBSim vehicle with its PX4-like autopilot, wind, land
detector and outcome, stepped one control period at a time.

Frames and units (docs/architecture.md): NED world frame with its origin at the pad
centre on the ground, positions of the centre of gravity (CG) in metres,
velocities in m/s, angles in rad, times in s.

    flight = Flight("f450", physics_hz=240, control_hz=20, init_pos_ned_m=np.array([0, 0, -10.0]),
                    wind=WindSpec(speed_mps=3.0), streams=Streams.from_seed(1))
    state = flight.step(Setpoint(np.array([0.5, 0.0, 0.0])))   # 1/20 s, 12 physics steps
    flight.status.phase    # a FlightPhase: FLYING | LANDED | CRASHED ("flying" | "landed" | "crashed")
    flight.nav_state       # what the autopilot believes (harness/dynamics/navigation.py)

Navigation (``navigation=Navigation(...)`` or ``Ekf2Navigation(...)``): the
navigation is bound to the vehicle (``navigation.bind``); an EKF2 navigation
returns a hook that feeds its IMU after every physics step and writes its
velocity and attitude errors into the FCS; an error-process navigation
returns none, and its velocity error is written before each control step.
Either way the autopilot's loops close on the estimate (a velocity bias makes
the vehicle drift at minus it); after each control step the navigation
estimates the new truth state (``nav_state``).
Without one, or with an ideal one, the flight is bit-identical to the truth.
``step`` still returns the truth state (telemetry and metrics); the landing
stack must be given ``nav_state``.

Landing (``Setpoint.land``, like PX4 AUTO.LAND): hold the commanded horizontal
velocity and yaw rate, descend at ``vel_ned_mps[2]`` if > 0 else
DEFAULT_LAND_DESCENT_MPS. On skid contact the autopilot freezes its horizontal loop (keeping
the tilt that held off the wind), scales its motor outputs down to
GROUND_CONTACT_SPOOL and lets its vertical loop wind thrust down; the
land detector (LAND_MIN_SKIDS skids touching and |v_down| < LAND_MAX_VSPEED_MPS
for LAND_DWELL_S) then declares "landed", spools the motors down and disarms.
The same ground handling applies whenever the vehicle touches down while
commanded to descend; a climb command (without ``land``) before the land
detector fires lifts off again. Crash: tilt over CRASH_TILT_RAD, any crash contact (motor
pods, top of the body) touching, or a first skid contact faster than
CRASH_TOUCHDOWN_SPEED_MPS; the motors are cut. Once landed or crashed the
status is final; further steps keep simulating the vehicle where it lies.

Solid pads (``surfaces``): a box pad is a Surface; before each step the
terrain JSBSim's skids stand on is set to the top of the surface below the
CG (0 elsewhere), so the vehicle lands on the box's top and its touchdown is
measured there; a vehicle at rest astride an edge tips (``_tipped``, a
crash). The navigation's rangefinder and the truth height ``alt_m`` of an
ideal navigation see the height above that surface. Mean wind
(harness.dynamics.wind): set each step to the wind at the CG's height on the
wind's profile.

Solid obstacles (``obstacles``, harness.dynamics.obstacles): after every
physics step the airframe's rotor disks and body are tested against them;
the first touch in flight is a crash at that step (``obstacle_contact``),
and the smallest clearance and what it was to are kept. An obstacle's flat
top is one of the ``surfaces``, so a vehicle can come to rest on it.

A moving carrier (``carrier``, harness.dynamics.carrier.Carrier): JSBSim flies
in a frame that translates with the carrier's pad, the frame's acceleration an
inertial force (JSBSimVehicle.set_frame, updated every control step, its
acceleration taken at the period's middle); the terrain is the carrier's part
under the CG, the air the wind less the frame's velocity; touchdown, the land
detector and the fly-away distance are taken relative to the frame; a first
contact beside the carrier (the sea, or the road faster than
CRASH_TOUCHDOWN_SPEED_MPS over it) is a crash, and a vehicle at rest is judged
against the carrier's edges and its deck's tilt (``_tipped_on_carrier``).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
from dataclasses import dataclass

import numpy as np

from harness import frames
from harness.dynamics.atmosphere import configure_wind, set_mean_wind, start_gust
from harness.dynamics.navigation import Navigation
from harness.dynamics.vehicle import N_SKIDS, JSBSimVehicle, crash_contact, skid_contact, skids_touching
from harness.dynamics.wind import WindSpec
from harness.errors import HarnessError
from harness.seeding import Streams
from harness.types import FlightPhase, NavState, Setpoint, VehicleState

DEFAULT_LAND_DESCENT_MPS = 0.3
LAND_DWELL_S = 0.5
LAND_MAX_VSPEED_MPS = 0.1
LAND_MIN_SKIDS = 3
#: On touchdown the motor outputs are scaled down to this share (rate-limited)
#: so the skids carry the weight and friction holds the vehicle in wind.
GROUND_CONTACT_SPOOL = 0.4
CRASH_TILT_RAD = math.radians(60.0)
CRASH_TOUCHDOWN_SPEED_MPS = 1.0
#: Chosen here: a step under the skids lower than this (a 2 cm mat) only tilts
#: a resting vehicle (under 14 deg over its 0.2 m skid spacing), as uneven
#: ground would; from this height on, a vehicle astride the edge tips, m.
MIN_TIP_STEP_M = 0.05
#: Horizontal distance from the pad, or height, beyond which a flight has flown away, m.
FLY_AWAY_DISTANCE_M = 60.0


@dataclass(frozen=True)
class Surface:
    """A solid top the skids can stand on (a box pad, an obstacle's top): its
    outline in the world's north-east plane, (N, 2) m, convex, its height
    above the ground, m (up), and the obstacle it tops ("" for the pad)."""

    outline_ne_m: np.ndarray
    top_m: float
    obstacle: str = ""

    def contains(self, north_m: float, east_m: float) -> bool:
        return _inside_convex_xy(self._outline, float(north_m), float(east_m))

    @functools.cached_property
    def _outline(self) -> tuple[tuple[float, float], ...]:
        # plain floats: checked every control step, where numpy's per-call cost was most of the check
        return tuple((float(n), float(e)) for n, e in np.asarray(self.outline_ne_m, float))


def _inside_convex_xy(poly: tuple[tuple[float, float], ...], x: float, y: float) -> bool:
    """Whether (x, y) lies inside (or on) the convex polygon ``poly`` (its
    vertices as float pairs), in either winding: the sign of each edge's cross
    product, the same float operations as on arrays."""
    n = len(poly)
    pos = neg = True
    for i in range(n):
        ax, ay = poly[i][0] - x, poly[i][1] - y
        bx, by = poly[(i + 1) % n][0] - x, poly[(i + 1) % n][1] - y
        c = ax * by - ay * bx
        pos = pos and c >= -1e-12
        neg = neg and c <= 1e-12
    return pos or neg


def _inside_convex(poly: np.ndarray, p: np.ndarray) -> bool:
    """Whether ``p`` lies inside (or on) the convex polygon ``poly`` (N, 2),
    in either winding."""
    pts = tuple((float(a), float(b)) for a, b in np.asarray(poly, float))
    return _inside_convex_xy(pts, float(p[0]), float(p[1]))


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain; (M, 2) counter-clockwise."""
    pts = sorted(map(tuple, np.asarray(points, float)))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out: list = []
        for q in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


@dataclass(frozen=True)
class Touchdown:
    """First skid contact: time (s), CG position (NED, m), velocity (NED, m/s),
    yaw (rad); the velocity relative to the surface touched (NED, m/s: the
    carrier's pad point on a moving carrier, else the world's) and, on a
    carrier, its pose then (harness.dynamics.platform_motion.PlatformPose)."""

    t_s: float
    pos_ned_m: np.ndarray
    vel_ned_mps: np.ndarray
    yaw_rad: float
    rel_vel_ned_mps: np.ndarray | None = None
    carrier_pose: object = None

    @property
    def relative_vel_ned_mps(self) -> np.ndarray:
        return self.vel_ned_mps if self.rel_vel_ned_mps is None else self.rel_vel_ned_mps


@dataclass(frozen=True)
class ObstacleContact:
    """The airframe's first touch of an obstacle in flight: the physics step's
    time (s), the obstacle's name and kind, the CG's speed then (m/s)."""

    t_s: float
    name: str
    kind: str
    speed_mps: float


@dataclass(frozen=True)
class FlightStatus:
    """phase: FlightPhase.FLYING, LANDED (at rest on its skids, disarmed or
    spooling down) or CRASHED (harness.types); reason: why, in words; touchdown: the first skid
    contact, or None before it."""

    phase: FlightPhase
    reason: str = ""
    touchdown: Touchdown | None = None


def _check_rates(physics_hz, control_hz) -> int:
    for name, v in (("physics_hz", physics_hz), ("control_hz", control_hz)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise HarnessError(f"{name} must be a positive number, got {name}={v!r}")
    ratio = physics_hz / control_hz
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9:
        raise HarnessError(
            f"control rate must divide the physics rate: physics_hz={physics_hz} / control_hz={control_hz} = {ratio:g}"
        )
    return n


class Flight:
    """The vehicle, its autopilot and its wind for one episode (see module docstring)."""

    def __init__(
        self,
        aircraft: str = "f450",
        physics_hz: float = 240,
        control_hz: float = 20,
        init_pos_ned_m=(0.0, 0.0, -10.0),
        init_yaw_rad: float = 0.0,
        init_vel_ned_mps=(0.0, 0.0, 0.0),
        wind: WindSpec | None = None,
        streams: Streams | None = None,
        navigation: Navigation | None = None,
        surfaces: tuple[Surface, ...] = (),
        carrier=None,
        obstacles: tuple = (),
    ):
        self.steps_per_control = _check_rates(physics_hz, control_hz)
        self.physics_hz = float(physics_hz)
        self.control_hz = float(control_hz)
        self.control_dt_s = 1.0 / self.control_hz
        if streams is None:
            raise HarnessError("Flight needs the episode's Streams (streams=...) to seed turbulence")
        self.wind = wind if wind is not None else WindSpec()
        self.carrier = carrier
        if carrier is not None:  # JSBSim flies relative to the carrier's frame (harness.dynamics.carrier)
            if surfaces:
                raise HarnessError("a flight on a moving carrier takes its surfaces from the carrier, not surfaces=")
            init_vel_ned_mps = np.asarray(init_vel_ned_mps, float) - carrier.pose0.vel_ned_mps
        self.vehicle = JSBSimVehicle(aircraft, physics_hz, init_pos_ned_m, init_yaw_rad, init_vel_ned_mps)
        self.cg_height_on_ground_m = self.vehicle.cg_height_on_ground_m()
        configure_wind(self.vehicle.fdm, self.wind, streams.int_seed("turbulence"))
        self._profiled = self.wind.speed_mps > 0.0 and self.wind.profile != "uniform"
        if self._profiled:
            set_mean_wind(self.vehicle.fdm, self.wind, -float(init_pos_ned_m[2]))
        self._gust_step = (
            max(1, round(self.wind.gust_start_s * self.physics_hz)) if self.wind.gust_mps > 0.0 else -1
        )
        self._k = 0  # physics steps taken
        self._phase = FlightPhase.FLYING
        self._reason = ""
        self._touchdown: Touchdown | None = None
        self._crash_contact = False
        self._ground_mode = False
        self._vel_error_set = None  # the read-only velocity error last written (set again only when another)
        self._land_dwell_s = 0.0
        self._disarmed = False
        self.surfaces = tuple(surfaces)
        self._skids_frd_m = self.vehicle.skid_offsets_frd_m() if self.surfaces else None
        self._init_obstacles(obstacles)
        self._init_ground(navigation)
        self.navigation = navigation
        # an EKF navigation steps its IMU after every physics step (harness/dynamics/ekf2.py)
        self._nav_hook = navigation.bind(self.vehicle, self.steps_per_control) if navigation is not None else None
        self._nav_state = (navigation.estimate(self.vehicle.state(), self._ground_world_m)
                           if navigation is not None else None)

    def _init_obstacles(self, obstacles) -> None:
        """The obstacles against this vehicle's airframe (harness.dynamics.obstacles), checked at the physics rate."""
        self.obstacles = None
        self.obstacle_clearance_m = math.inf  # the smallest clearance so far, m, and to what
        self.obstacle_nearest = ""
        self.touchdown_clearance_m = None  # at the first skid contact
        self.obstacle_contact: ObstacleContact | None = None
        self.tipped_on = ""  # the obstacle whose top's edge it tipped over at rest ("" for none)
        self.obstacle_trace: list | None = None  # set to a list: (physics step, exact clearance m) of every step
        if obstacles:
            from harness.dynamics.obstacles import ObstacleField, airframe_points_frd_m

            self.obstacles = ObstacleField(obstacles, airframe_points_frd_m(self.vehicle.rotor_hubs_frd_m()))

    def _init_ground(self, navigation) -> None:
        """What the skids stand on at the start (module docstring), and on a
        moving carrier its frame; EKF2's warm-up then ends moving with the vehicle."""
        self._ground_m = 0.0
        self._ground_world_m = 0.0  # the height of what lies below in the world (differs from JSBSim's on a carrier)
        self._box_below = None  # the carrier's part under the CG
        self._carrier_pose = None
        self.start_trim = None  # on a moving carrier: the steady flight it starts in (harness.dynamics.trim)
        if self.surfaces:
            n0, e0, _ = self.vehicle.pos_ned_m()
            self._set_ground(self.ground_height_m(n0, e0))
            self._ground_world_m = self._ground_m
        if self.carrier is not None:
            self._skids_frd_m = self.vehicle.skid_offsets_frd_m()
            self._advance_frame()
            self._carrier_ground()
            # as a matched approach leaves it: trimmed against the drag of the carrier's speed through the air,
            # its camera's axis on the point the start put it over (on the surface below)
            depth_m = -float(self.vehicle.pos_ned_m()[2]) - self._ground_world_m
            self.start_trim = self.vehicle.start_trimmed(self.vehicle.frame_acc_ned_mps2, depth_m)
            self._carrier_ground()  # what lies below where it now is
            if navigation is not None:
                navigation.start_moving(np.array(self.vehicle.vel_ned_mps()), self.start_trim.thrust_accel_ned_mps2)

    # --- public -----------------------------------------------------------
    @property
    def t_s(self) -> float:
        return self._k / self.physics_hz

    @property
    def state(self) -> VehicleState:
        return self.vehicle.state()

    @property
    def nav_state(self) -> NavState:
        """What the vehicle's navigation believes now (the latest estimate,
        made after the last step); without a navigation, the truth exactly."""
        if self.navigation is None:
            truth = NavState.from_truth(self.vehicle.state())
            g = self._ground_world_m
            return truth if g == 0.0 else dataclasses.replace(truth, alt_m=truth.alt_m - g)
        return self._nav_state

    def surface_below(self, north_m: float, east_m: float) -> Surface | None:
        """The highest surface containing a point of the north-east plane, or None (the ground)."""
        best = None
        for s in self.surfaces:
            if (best is None or s.top_m > best.top_m) and s.contains(north_m, east_m):
                best = s
        return best

    def ground_height_m(self, north_m: float, east_m: float) -> float:
        """Height of what lies below a point of the north-east plane above the
        ground, m: the highest surface containing it, else 0."""
        s = self.surface_below(north_m, east_m)
        return s.top_m if s is not None and s.top_m > 0.0 else 0.0

    @property
    def ground_below_m(self) -> float:
        """Height above the ground (or the mean sea) of what the skids stand on now, m."""
        return self._ground_world_m

    def _set_ground(self, h: float) -> None:
        if h != self._ground_m:
            self.vehicle.set_ground_height_m(h)
            self._ground_m = h

    @property
    def status(self) -> FlightStatus:
        return FlightStatus(self._phase, self._reason, self._touchdown)

    @property
    def phase(self) -> FlightPhase:
        """The flight's phase (``status.phase``, without building a FlightStatus: read every control step)."""
        return self._phase

    def step(self, setpoint: Setpoint) -> VehicleState:
        """Advance one control period (physics_hz / control_hz physics steps)."""
        v = self.vehicle
        descending = self._command(setpoint)
        if self.carrier is not None:
            self._carrier_ground()
        elif self._profiled or self.surfaces:
            pn, pe, pd = v.pos_ned_m()
            if self._profiled:  # the mean wind at this step's height (harness.dynamics.wind)
                set_mean_wind(v.fdm, self.wind, -pd)
            if self.surfaces:  # the skids stand on what is below the CG (the module docstring)
                self._set_ground(self.ground_height_m(pn, pe))
                self._ground_world_m = self._ground_m
        self._run_physics(descending)
        if self.carrier is not None:
            self._advance_frame()
        if self._phase == FlightPhase.FLYING:
            self._update_phase(descending)
        elif self._phase == FlightPhase.LANDED and not self._disarmed and v.spool <= 0.0:
            v.set_armed(False)
            self._disarmed = True
        state = v.state()
        if self.navigation is not None:
            self._nav_state = self.navigation.estimate(state, self._ground_world_m)
        return state

    # --- a moving carrier (harness.dynamics.carrier) ------------------------------
    def _advance_frame(self) -> None:
        """The carrier's frame at the current time for reading the state, and
        its acceleration over the next control period (taken at its middle)
        for JSBSim's inertial force."""
        c = self.carrier
        t = self.t_s
        pose = c.pose(t)
        mid = c.pose(t + 0.5 * self.control_dt_s)
        self._carrier_pose = pose
        self.vehicle.set_frame(c.offset_ned_m(pose), pose.vel_ned_mps, mid.acc_ned_mps2)

    def _carrier_ground(self) -> None:
        """JSBSim's terrain: the carrier's surface under the CG (or the
        ground, the sea), in JSBSim's frame; and the air relative to it."""
        v, c, pose = self.vehicle, self.carrier, self._carrier_pose
        pn, pe, pd = v.pos_ned_m()
        h_world, self._box_below = c.surface_height_m(pose, pn, pe)
        self._ground_world_m = h_world
        self._set_ground(h_world + float(v.frame_offset_ned_m[2]))
        set_mean_wind(v.fdm, self.wind, -pd, v.frame_vel_ned_mps)

    def close(self) -> None:
        self.vehicle.close()

    # --- internals ------------------------------------------------------------
    def _command(self, setpoint: Setpoint) -> bool:
        """Write the setpoint (a landing descends at its speed or the default)
        and the navigation's velocity error; leave or enter ground mode.
        Returns whether the vehicle is commanded down."""
        v = self.vehicle
        vel = setpoint.vel_ned_mps
        vd = float(vel[2])
        descending = vd > 0.0
        if setpoint.land:
            if not descending:
                vd = DEFAULT_LAND_DESCENT_MPS
            descending = True
        v.set_velocity_setpoint(float(vel[0]), float(vel[1]), vd, float(setpoint.yaw_rate_rps))
        nav = self.navigation
        if self.carrier is not None and self._nav_hook is None:
            # JSBSim's velocity is relative to the carrier's frame: the FCS is given the world's (set_velocity_error)
            en, ee, ed = nav.velocity_error_ned_mps if nav is not None else (0.0, 0.0, 0.0)
            v.set_velocity_error(float(en), float(ee), float(ed))
        elif nav is not None and self._nav_hook is None:  # the velocity loop closes on the estimate of the last step
            err = nav.velocity_error_ned_mps
            if err is not self._vel_error_set:  # a constant error (the same read-only array) is set once
                en, ee, ed = err
                v.set_velocity_error(float(en), float(ee), float(ed))
                self._vel_error_set = err if not err.flags.writeable else None
        if self._phase == FlightPhase.FLYING:
            if not self._ground_mode and descending and self._touchdown is not None:
                self._enter_ground_mode()
            elif self._ground_mode and not setpoint.land and vd < 0.0:
                # a climb command (not a landing) before the land detector fired: take off again
                self._ground_mode = False
                self._land_dwell_s = 0.0
                v.set_ground_mode(False)
                v.set_spool_target(1.0)
        return descending

    def _run_physics(self, descending: bool) -> None:
        """The control period's physics steps: the gust starts on its step;
        a crash point touching is remembered, a first skid contact recorded."""
        v = self.vehicle
        run_one = v.run_one
        gust_step = self._gust_step
        hook = self._nav_hook
        field = self.obstacles
        k = self._k
        for _ in range(self.steps_per_control):
            if k == gust_step:
                start_gust(v.fdm)
            c = run_one()
            if hook is not None:
                hook()
            k += 1
            if field is not None and self._phase is FlightPhase.FLYING:
                self._check_obstacles(field, k)
            if c != 0.0:
                if crash_contact(c):
                    self._crash_contact = True
                if self._touchdown is None and skid_contact(c):
                    self._k = k
                    self._on_first_contact(descending)
        self._k = k

    def _check_obstacles(self, field, k: int) -> None:
        """The airframe against the obstacles after physics step ``k``: the
        exact clearance only where a bound says it could be the smallest yet;
        a touch (clearance <= 0) in flight is a crash, at this step."""
        v = self.vehicle
        pos = v.pos_ned_m()
        if self.obstacle_trace is None and field.lower_bound_m(pos) >= self.obstacle_clearance_m:
            return
        c, name = field.clearance_m(pos, frames.R_WB_from_euler(*v.euler_rad()))
        if self.obstacle_trace is not None:
            self.obstacle_trace.append((k, c))
        if c < self.obstacle_clearance_m:
            self.obstacle_clearance_m, self.obstacle_nearest = c, name
        if c <= 0.0 and self.obstacle_contact is None:
            speed = math.hypot(*v.vel_in_frame_mps())
            kind = field.kind_of(name)
            self.obstacle_contact = ObstacleContact(k / self.physics_hz, name, kind, speed)
            self._crash(f"hit {name} (a {kind}) at {speed:.2f} m/s")

    def _on_first_contact(self, descending: bool) -> None:
        v = self.vehicle
        if self.obstacles is not None:
            self.touchdown_clearance_m = self.obstacles.clearance_m(
                v.pos_ned_m(), frames.R_WB_from_euler(*v.euler_rad()))[0]
        if self.carrier is not None:
            self._touchdown = self._carrier_touchdown()
        else:
            vel = np.array(v.vel_ned_mps())
            self._touchdown = Touchdown(self.t_s, np.array(v.pos_ned_m()), vel, v.state().yaw_rad)
        if descending and not self._ground_mode:
            self._enter_ground_mode()

    def _carrier_touchdown(self) -> Touchdown:
        """The first contact on a moving carrier, with the carrier's pose at
        that physics step: the world position and velocity, and the velocity
        relative to what was touched (the carrier's pad point; the world's
        ground or sea beside it)."""
        v = self.vehicle
        pose = self.carrier.pose(self.t_s)
        p = np.array(v.pos_in_frame_m()) + self.carrier.offset_ned_m(pose)
        rel = np.array(v.vel_in_frame_mps())
        vel = rel + np.asarray(pose.vel_ned_mps, float)
        if self._box_below is None:
            rel = vel
        return Touchdown(self.t_s, p, vel, v.state().yaw_rad, rel, pose)

    def _enter_ground_mode(self) -> None:
        self._ground_mode = True
        self.vehicle.set_ground_mode(True)
        self.vehicle.set_spool_target(GROUND_CONTACT_SPOOL)

    def _crash(self, reason: str) -> None:
        self._phase = FlightPhase.CRASHED
        self._reason = reason
        self.vehicle.set_armed(False)
        self._disarmed = True

    def _tipped(self) -> str:
        """Why the vehicle at rest would tip over a solid surface's edge, or ''.

        JSBSim stands every skid on one terrain height (the surface under the
        CG), so a vehicle straddling a box's edge is judged here: at rest on
        a top, it stays if its CG lies over the hull of the skid feet that are
        on the top; at rest beside a box with a foot over the top, it would
        stand on the edge and slide off. Either way it tips -- over a step of
        MIN_TIP_STEP_M or more.
        """
        if not any(s.top_m >= MIN_TIP_STEP_M for s in self.surfaces):
            return ""
        v = self.vehicle
        R = frames.R_WB_from_euler(*v.euler_rad())
        cg = np.array(v.pos_ned_m()[:2])
        feet = cg + (self._skids_frd_m @ R.T)[:, :2]
        heights = np.array([self.ground_height_m(*f) for f in feet])
        on_top = heights == self._ground_m
        if on_top.all() or np.ptp(np.append(heights, self._ground_m)) < MIN_TIP_STEP_M:
            return ""
        if self._ground_m > 0.0:
            held = on_top.sum() >= 3 and _inside_convex(_convex_hull(feet[on_top]), cg)
            if held:
                return ""
            top = self.surface_below(*cg)
            self.tipped_on = top.obstacle if top is not None else ""
            what = f"{self.tipped_on} ({self._ground_m:.2f} m)" if self.tipped_on else f"the {self._ground_m:.2f} m box"
            return f"tipped over the edge of {what}: {int((~on_top).sum())} of {N_SKIDS} skid feet off its top"
        highest = max((s for f in feet if (s := self.surface_below(*f)) is not None), key=lambda s: s.top_m)
        self.tipped_on = highest.obstacle
        what = f"{highest.obstacle} ({heights.max():.2f} m)" if highest.obstacle else f"a {heights.max():.2f} m box"
        return (f"came down on the edge of {what}: {int((~on_top).sum())} of "
                f"{N_SKIDS} skid feet over its top, the CG beside it")

    def _off_carrier_crash(self, td: Touchdown) -> bool:
        """A first contact beside a moving carrier: in the sea it ditched; on
        the ground, a touchdown faster than CRASH_TOUCHDOWN_SPEED_MPS over it
        (the skids catch) is a crash. JSBSim's ground moves with the carrier's
        frame, so the flight is judged at that contact. Returns whether it crashed."""
        if self._box_below is not None or self._phase != FlightPhase.FLYING:
            return False
        speed = float(np.linalg.norm(td.vel_ned_mps))
        if self.carrier.kind == "ship":
            self._crash(f"came down in the sea beside the ship at {speed:.2f} m/s")
            return True
        if speed > CRASH_TOUCHDOWN_SPEED_MPS:
            self._crash(f"touched the ground beside the moving {self.carrier.kind} at {speed:.2f} m/s over it")
            return True
        return False

    def _tipped_on_carrier(self) -> str:
        """Why the vehicle at rest on a moving carrier would tip, or '': over
        the edge of one of its parts (the pad on the bed, the bed's side: the
        skid feet on another part or off it, the CG outside the hull of those
        on its own part), or by the deck's tilt and acceleration (Carrier.tip_reason)."""
        c, pose = self.carrier, self._carrier_pose
        v = self.vehicle
        R = frames.R_WB_from_euler(*v.euler_rad())
        cg = np.array(v.pos_ned_m()[:2])
        feet = cg + (self._skids_frd_m @ R.T)[:, :2]
        below = [c.box_below(pose, *f) for f in feet]
        own = self._box_below
        on_top = np.array([b is own for b in below])
        heights = [(b.top_m if b is not None else -math.inf) for b in below]
        own_top = own.top_m if own is not None else -math.inf
        step = max(abs(h - own_top) for h in heights)
        if not on_top.all() and step >= MIN_TIP_STEP_M:
            if not (on_top.sum() >= 3 and _inside_convex(_convex_hull(feet[on_top]), cg)):
                where = own.name if own is not None else "ground"
                return (f"tipped over the edge of the {c.kind}'s {where}: {int((~on_top).sum())} of "
                        f"{N_SKIDS} skid feet off it")
        return c.tip_reason(pose) if own is not None else ""

    def _update_phase(self, descending: bool) -> None:
        v = self.vehicle
        roll, pitch, _ = v.euler_rad()
        tilt = math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))
        td = self._touchdown
        if self._crash_contact:
            self._crash("a crash contact (motor pod or top of the body) touched the ground")
        elif tilt > CRASH_TILT_RAD:
            self._crash(f"tilt {math.degrees(tilt):.0f} deg over the {math.degrees(CRASH_TILT_RAD):.0f} deg limit")
        elif td is not None and td.relative_vel_ned_mps[2] > CRASH_TOUCHDOWN_SPEED_MPS:
            self._crash(
                f"touchdown at {td.relative_vel_ned_mps[2]:.2f} m/s, over the {CRASH_TOUCHDOWN_SPEED_MPS:.2f} m/s limit"
            )
        elif td is not None and self.carrier is not None and self._off_carrier_crash(td):
            return
        elif self._ground_mode:
            skids = skids_touching(v.contact_code())
            if skids >= LAND_MIN_SKIDS and abs(v.vel_in_frame_mps()[2]) < LAND_MAX_VSPEED_MPS:
                self._land_dwell_s += self.control_dt_s
            else:
                self._land_dwell_s = 0.0
            if self._land_dwell_s >= LAND_DWELL_S - 1e-9:
                tipped = self._tipped() if self.carrier is None else self._tipped_on_carrier()
                if tipped:
                    self._crash(tipped)
                    return
                self._phase = FlightPhase.LANDED
                self._reason = (
                    f"at rest on {skids} of {N_SKIDS} skids for {LAND_DWELL_S:.1f} s; spooling down and disarming"
                )
                v.set_spool_target(0.0)


class FlightEnd(str, enum.Enum):
    """How a flight ended, as the dynamics judge it (the episode refines LANDED
    into on or off the pad, and adds what perception decides: target lost)."""

    LANDED = "LANDED"
    CRASHED = "CRASHED"
    FLEW_AWAY = "FLEW_AWAY"
    TIMEOUT = "TIMEOUT"


def flight_end(
    flight: Flight, timeout_s: float, fly_away_m: float = FLY_AWAY_DISTANCE_M
) -> tuple[FlightEnd, str] | None:
    """The end rules of every flight, episodes and dynamics tests alike: the
    flight's end with its reason, or None while it goes on.

    LANDED / CRASHED from the flight's status (final once reached); FLEW_AWAY
    beyond ``fly_away_m`` from the world origin (the site's centre, where the
    pad is unless the site offsets it) horizontally or in height; TIMEOUT (a
    truncation) when ``timeout_s`` of simulated time is reached.
    """
    phase = flight.phase
    if phase is FlightPhase.LANDED:
        return FlightEnd.LANDED, flight.status.reason
    if phase is FlightPhase.CRASHED:
        return FlightEnd.CRASHED, flight.status.reason
    n, e, d = flight.vehicle.pos_in_frame_m()  # on a moving carrier: from where the site's centre has moved
    dist = math.hypot(n, e)
    if dist > fly_away_m or -d > fly_away_m:
        return FlightEnd.FLEW_AWAY, f"flew away: {dist:.1f} m from the pad at {-d:.1f} m height (limit {fly_away_m:g} m)"
    if flight.t_s >= timeout_s - 1e-9:
        return FlightEnd.TIMEOUT, f"not landed after {timeout_s:g} s"
    return None
