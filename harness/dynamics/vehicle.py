"""JSBSim vehicle adapter: one ``FGFDMExec`` per episode, NED/SI in and out.

World frame NED with its origin at the landing-site centre on the ground;
positions are of the centre of gravity (CG), metres; velocities are ground
velocities in NED, m/s; Euler angles (roll, pitch, yaw) in rad; body rates
about FRD axes in rad/s. JSBSim's own units (feet, pounds) are converted with
harness.frames at this boundary and nowhere else in Python.

The autopilot's inner loops and the rotor model run inside JSBSim's FCS
(aircraft/<name>/Systems/*_autopilot.xml); this adapter only writes the
velocity/yaw-rate setpoint, the mode flags and the navigation's velocity and
attitude errors (harness/dynamics/navigation.py, ekf2.py: ``imu_io``), steps the model and reads the
state through cached property nodes (about 30 ns per access, against about
400 ns for ``fdm[name]``).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import io
import math
import os
import sys
from contextlib import contextmanager

import jsbsim
import numpy as np

from harness import frames, paths
from harness.dynamics import trim
from harness.errors import HarnessError
from harness.types import VehicleState

#: The shipped aircraft (aircraft/<name>/<name>.xml); with the user's
#: (HARNESS_PATH) they are looked up through harness.paths.
AIRCRAFT_ROOT = paths.SHIPPED_AIRCRAFT

#: Geodetic position of the world origin (the pad centre). At 45 deg N the
#: apparent gravity of JSBSim's rotating WGS84 Earth (gravitation less the
#: centrifugal part) is 9.806 m/s^2, the standard g the autopilot assumes.
#: The local NED conversion below is exact to well under 1 mm over 100 m.
ORIGIN_LAT_RAD = math.radians(45.0)
ORIGIN_LON_RAD = 0.0
_WGS84_A_M = 6378137.0
_WGS84_E2 = 6.69437999014e-3
_M_PER_RAD_NORTH = _WGS84_A_M * (1.0 - _WGS84_E2) / (1.0 - _WGS84_E2 * math.sin(ORIGIN_LAT_RAD) ** 2) ** 1.5
_M_PER_RAD_EAST = _WGS84_A_M / math.sqrt(1.0 - _WGS84_E2 * math.sin(ORIGIN_LAT_RAD) ** 2) * math.cos(ORIGIN_LAT_RAD)

#: JSBSim integrators (0 none, 1 rectangular Euler, 2 trapezoidal, 3 AB2, 4 AB3).
#: Rectangular Euler on translational rates stops a vehicle at rest on its
#: skids from creeping in wind (found while prototyping).
_INTEGRATOR_RATE_TRANSLATIONAL = 1

N_SKIDS = 4
_LIBC = ctypes.CDLL(None)
#: Spring rate of each skid foot, N/m (as in aircraft/f450/f450.xml; JSBSim
#: does not expose it as a property).
SKID_SPRING_N_PER_M = 1000.0


def geodetic_of_ned(pos_ned_m) -> tuple[float, float, float]:
    """Latitude and longitude (deg) and height above the origin's ground (m) of a world NED point: what a
    GNSS receiver at that point reports (the origin's ground is at sea level)."""
    lat = ORIGIN_LAT_RAD + float(pos_ned_m[0]) / _M_PER_RAD_NORTH
    lon = ORIGIN_LON_RAD + float(pos_ned_m[1]) / _M_PER_RAD_EAST
    return math.degrees(lat), math.degrees(lon), -float(pos_ned_m[2])


def ned_of_geodetic(lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """The world north and east (m) of a latitude and longitude (deg)."""
    return ((math.radians(lat_deg) - ORIGIN_LAT_RAD) * _M_PER_RAD_NORTH,
            (math.radians(lon_deg) - ORIGIN_LON_RAD) * _M_PER_RAD_EAST)


def skid_contact(contact_code: float) -> bool:
    """Whether any skid foot touches, from a contact code (``JSBSimVehicle.run_one``)."""
    return contact_code % 10.0 > 0.0


def skids_touching(contact_code: float) -> int:
    """How many skid feet touch, from a contact code."""
    return int(contact_code % 10.0 + 0.5)


def crash_contact(contact_code: float) -> bool:
    """Whether any crash point (a motor pod, the top of the body) touches, from a contact code."""
    return contact_code >= 10.0


def known_aircraft() -> list[str]:
    return paths.aircraft_names()


@contextmanager
def quiet_stdout():
    """Silence JSBSim's console output (its banner and load notes ignore debug
    level 0). The jsbsim module writes through Python's sys.stdout when that is
    not the terminal (pytest, notebooks) and through file descriptor 1
    otherwise, so both are pointed at /dev/null."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        _LIBC.fflush(None)  # C++ streams go through C stdio buffers: empty them into /dev/null
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def _checked_start(aircraft: str, physics_hz: float, init_pos_ned_m, init_yaw_rad: float,
                   init_vel_ned_mps) -> tuple[np.ndarray, np.ndarray, float]:
    """The start position (NED, m), velocity (NED, m/s) and yaw (rad) as
    floats, after checking the aircraft and the physics rate; bad input is a
    HarnessError."""
    if aircraft not in known_aircraft():
        raise HarnessError(f"unknown aircraft {aircraft!r}; known: {', '.join(known_aircraft())}")
    if not (physics_hz > 0 and math.isfinite(physics_hz)):
        raise HarnessError(f"physics rate must be positive, got physics_hz={physics_hz}")
    pos = np.asarray(init_pos_ned_m, float).reshape(3)
    vel = np.asarray(init_vel_ned_mps, float).reshape(3)
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and math.isfinite(init_yaw_rad)):
        raise HarnessError("initial position, velocity and yaw must be finite")
    return pos, vel, float(init_yaw_rad)


def _load_fdm(aircraft: str, dt_s: float) -> jsbsim.FGFDMExec:
    """A quiet FGFDMExec with ``aircraft`` loaded from its folder (harness.paths:
    HARNESS_PATH, then the shipped aircraft); the step is set before the model
    loads, so the FCS's filters are built for it."""
    with quiet_stdout():
        aircraft_root = paths.aircraft_root(aircraft)
        fdm = jsbsim.FGFDMExec(str(aircraft_root.parent), None)
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(str(aircraft_root))
        fdm.set_engine_path(str(aircraft_root))
        fdm.set_systems_path(str(aircraft_root))
        fdm.set_dt(dt_s)
        if not fdm.load_model(aircraft):
            raise HarnessError(f"JSBSim could not load aircraft {aircraft!r} from {aircraft_root}")
    return fdm


class JSBSimVehicle:
    """The JSBSim model of one vehicle for one episode.

    aircraft: name of a directory in aircraft/.
    physics_hz: JSBSim integration rate, Hz.
    init_pos_ned_m: initial CG position (NED, m); init_yaw_rad: heading, rad;
    init_vel_ned_mps: initial ground velocity (NED, m/s).
    The motors start armed at the hover command so a vehicle started in the
    air holds its height from the first step.

    Start-up, in order: load the model (``_load_fdm``), write the initial
    conditions, trim the motors to hover and initialise (``_trim``), bind the
    property nodes the steps read and write.
    """

    def __init__(
        self,
        aircraft: str,
        physics_hz: float,
        init_pos_ned_m,
        init_yaw_rad: float = 0.0,
        init_vel_ned_mps=(0.0, 0.0, 0.0),
    ):
        pos, vel, yaw = _checked_start(aircraft, physics_hz, init_pos_ned_m, init_yaw_rad, init_vel_ned_mps)
        self.dt_s = 1.0 / physics_hz
        self.fdm = _load_fdm(aircraft, self.dt_s)
        pm = self.fdm.get_property_manager()
        self._node = lambda name: pm.get_node(name, True)
        self._set_initial_conditions(pos, vel, yaw)
        self._trim()
        self._bind_properties()

    def _set_ic(self, name: str, value: float) -> None:
        """Write an existing property (``fdm[name] = v`` silently creates a
        misspelt one; this fails instead)."""
        node = self.fdm.get_property_manager().get_node(name, False)
        if node is None:
            raise HarnessError(f"JSBSim has no property {name!r}")
        node.set_double_value(float(value))

    def _set_initial_conditions(self, pos_ned_m: np.ndarray, vel_ned_mps: np.ndarray, yaw_rad: float) -> None:
        """The integrator and the start state: the CG at ``pos_ned_m`` over
        flat ground at the origin's elevation, level at ``yaw_rad``, moving at
        ``vel_ned_mps``, not rotating."""
        ic = self._set_ic
        ic("simulation/integrator/rate/translational", _INTEGRATOR_RATE_TRANSLATIONAL)
        ic("ic/terrain-elevation-ft", 0.0)
        ic("ic/lat-geod-rad", ORIGIN_LAT_RAD + pos_ned_m[0] / _M_PER_RAD_NORTH)
        ic("ic/long-gc-rad", ORIGIN_LON_RAD + pos_ned_m[1] / _M_PER_RAD_EAST)
        ic("ic/h-agl-ft", frames.m_to_ft(-pos_ned_m[2]))
        ic("ic/psi-true-rad", yaw_rad)
        ic("ic/phi-rad", 0.0)
        ic("ic/theta-rad", 0.0)
        ic("ic/vn-fps", frames.m_to_ft(vel_ned_mps[0]))
        ic("ic/ve-fps", frames.m_to_ft(vel_ned_mps[1]))
        ic("ic/vd-fps", frames.m_to_ft(vel_ned_mps[2]))
        ic("ic/p-rad_sec", 0.0)
        ic("ic/q-rad_sec", 0.0)
        ic("ic/r-rad_sec", 0.0)

    def _trim(self) -> None:
        """Motors spooled up at the hover command, then initialised.

        JSBSim integrates each step with the accelerations of the step
        before, so the forces of run_ic must already be those of hover: set
        the motor states, initialise, correct for ground effect, initialise
        again. Sets mass_kg, motor_max_thrust_n and hover_cmd (0..1).
        """
        fdm = self.fdm
        fdm["ap/spool"] = 1.0
        self.mass_kg = frames.slug_to_kg(fdm["inertia/mass-slugs"])
        self.motor_max_thrust_n = fdm["ap/param/motor-max-thrust-n"]
        ground_effect = 1.0
        for _ in range(2):
            self.hover_cmd = self.mass_kg * frames.G_MPS2 / (4.0 * self.motor_max_thrust_n * ground_effect)
            for i in range(4):
                fdm[f"fcs/motor[{i}]"] = self.hover_cmd
            with quiet_stdout():
                if not fdm.run_ic():
                    raise HarnessError("JSBSim failed to initialise the vehicle")
            ground_effect = fdm["fcs/ground-effect"]

    def start_trimmed(self, frame_acc_ned_mps2=(0.0, 0.0, 0.0), aim_depth_m: float = 0.0) -> trim.Trim:
        """Re-start the vehicle moving as it is, in steady flight through
        JSBSim's air now (harness.dynamics.trim): tilted against its drag at
        its heading, the motors at the thrust that holds it, the velocity
        loop's integrators at the acceleration commands of that tilt (each
        clamped as the FCS clamps it; beyond a clamp its P term holds the
        rest, a small steady velocity error). ``frame_acc_ned_mps2``: the
        acceleration of the frame JSBSim flies in (set_frame). With
        ``aim_depth_m`` > 0 the CG moves sideways (not up or down) so that the
        downward camera's axis (body z, frames.R_BC_DOWN) meets the plane that
        far below the CG where the vertical through the CG met it: a tilted
        vehicle still looks at the point it was started over. Returns the Trim."""
        fdm = self.fdm
        drag = trim.DragModel(fdm["ap/param/rotor-drag-nspm"], fdm["ap/param/body-cda-xy-m2"],
                              fdm["ap/param/body-cda-z-m2"], fdm["ap/param/air-density-kgpm3"], self.mass_kg)
        vel = np.array([fdm["velocities/v-north-fps"], fdm["velocities/v-east-fps"], fdm["velocities/v-down-fps"]])
        wind = np.array([fdm["atmosphere/wind-north-fps"], fdm["atmosphere/wind-east-fps"],
                         fdm["atmosphere/wind-down-fps"]])
        yaw = float(fdm["attitude/psi-rad"])
        t = trim.steady_flight(drag, frames.ft_to_m(vel - wind), frame_acc_ned_mps2, yaw)
        ic = self._set_ic
        axis = t.R_WB[:, 2]
        shift_n, shift_e = (-aim_depth_m * axis[0] / axis[2], -aim_depth_m * axis[1] / axis[2]) if aim_depth_m > 0.0 \
            else (0.0, 0.0)
        ic("ic/lat-geod-rad", fdm["position/lat-geod-rad"] + shift_n / _M_PER_RAD_NORTH)
        ic("ic/long-gc-rad", fdm["position/long-gc-rad"] + shift_e / _M_PER_RAD_EAST)
        ic("ic/h-sl-ft", fdm["position/h-sl-ft"])
        for name, value in zip(("ic/vn-fps", "ic/ve-fps", "ic/vd-fps"), vel):
            ic(name, value)
        ic("ic/phi-rad", t.euler_rad[0])
        ic("ic/theta-rad", t.euler_rad[1])
        ic("ic/psi-true-rad", yaw)
        cmd = t.thrust_n / (4.0 * self.motor_max_thrust_n * fdm["fcs/ground-effect"])
        for i in range(4):
            fdm[f"fcs/motor[{i}]"] = cmd
        with quiet_stdout():
            if not fdm.run_ic():
                raise HarnessError("JSBSim failed to re-initialise the vehicle in its trim")
        a_n, a_e, a_d = trim.velocity_loop_integrators(t)
        fdm["ap/an-i"] = max(-3.0, min(3.0, a_n))  # the clamps of ap/an-i, ap/ae-i, ap/ad-i in the FCS
        fdm["ap/ae-i"] = max(-3.0, min(3.0, a_e))
        fdm["ap/ad-i"] = max(-6.0, min(6.0, a_d))
        return t

    def _bind_properties(self) -> None:
        """Cache the property nodes of the state, the commands and the motors
        (names in JSBSim's units; converted where they are read)."""
        n = self._node
        self._run = self.fdm.run
        self._lat = n("position/lat-geod-rad")
        self._lon = n("position/long-gc-rad")
        self._h_agl_ft = n("position/h-agl-ft")
        # the world z is the height above the origin's ground: h-agl plus the
        # terrain below (a solid pad raises it; harness.dynamics.flight), which
        # is exactly h-agl on flat ground
        self._terrain_ft = n("position/terrain-elevation-asl-ft")
        self._vn_fps = n("velocities/v-north-fps")
        self._ve_fps = n("velocities/v-east-fps")
        self._vd_fps = n("velocities/v-down-fps")
        self._phi = n("attitude/phi-rad")
        self._theta = n("attitude/theta-rad")
        self._psi = n("attitude/psi-rad")
        self._p = n("velocities/p-rad_sec")
        self._q = n("velocities/q-rad_sec")
        self._r = n("velocities/r-rad_sec")
        self._t = n("simulation/sim-time-sec")
        self._contact = n("ap/contact-code")
        self._cmd_vn = n("ap/cmd/vn-mps")
        self._cmd_ve = n("ap/cmd/ve-mps")
        self._cmd_vd = n("ap/cmd/vd-mps")
        self._cmd_r = n("ap/cmd/yaw-rate-rps")
        self._nav_err = [n(f"ap/nav/v{ax}-err-mps") for ax in "ned"]
        self._armed = n("ap/armed")
        self._ground_mode = n("ap/ground-mode")
        self._spool_target = n("ap/spool-target")
        self._spool = n("ap/spool")
        self._motor = [n(f"fcs/motor[{i}]") for i in range(4)]
        self._thrust_total = n("fcs/thrust-total-n")
        self._frame_force = [n(f"external_reactions/carrier_frame/{a}") for a in ("x", "y", "z", "magnitude")]
        # a moving carrier's frame (set_frame): its offset from the world (NED, m), velocity (m/s) and
        # acceleration (m/s^2); zeros, and the world itself, unless a carrier moves
        self.frame_offset_ned_m = (0.0, 0.0, 0.0)
        self.frame_vel_ned_mps = (0.0, 0.0, 0.0)
        self.frame_acc_ned_mps2 = (0.0, 0.0, 0.0)
        self.frame_moving = False

    # --- commands -----------------------------------------------------------
    def set_velocity_setpoint(self, vn_mps: float, ve_mps: float, vd_mps: float, yaw_rate_rps: float) -> None:
        self._cmd_vn.set_double_value(vn_mps)
        self._cmd_ve.set_double_value(ve_mps)
        self._cmd_vd.set_double_value(vd_mps)
        self._cmd_r.set_double_value(yaw_rate_rps)

    def set_velocity_error(self, vn_mps: float, ve_mps: float, vd_mps: float) -> None:
        """The navigation's velocity error (estimate minus truth, NED, m/s):
        the autopilot's velocity loop closes on truth plus this (in a moving
        carrier's frame the FCS reads JSBSim's velocity in that frame, so the
        frame's velocity is added: it closes on the world estimate)."""
        en, ee, ed = self._nav_err
        fn, fe, fd = self.frame_vel_ned_mps
        en.set_double_value(vn_mps + fn)
        ee.set_double_value(ve_mps + fe)
        ed.set_double_value(vd_mps + fd)

    def set_frame(self, offset_ned_m, vel_ned_mps, acc_ned_mps2) -> None:
        """Fly in a frame that translates with a moving carrier (its axes stay
        north, east, down): the frame's offset from the world (NED, m), its
        velocity (m/s) and acceleration (m/s^2) now (harness/dynamics/carrier.py).

        JSBSim integrates the vehicle relative to the frame; the frame's
        acceleration a enters as the inertial force -m a at the CG (the
        ``carrier_frame`` external force), which is exact for a frame that
        does not rotate. Positions and velocities read here are the world's
        (frame plus JSBSim's); ``*_in_frame`` ones are JSBSim's own."""
        self.frame_offset_ned_m = tuple(float(x) for x in offset_ned_m)
        self.frame_vel_ned_mps = tuple(float(x) for x in vel_ned_mps)
        a = tuple(float(x) for x in acc_ned_mps2)
        self.frame_acc_ned_mps2 = a
        self.frame_moving = True
        mag = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        fx, fy, fz, fm = self._frame_force
        if mag > 0.0:
            fx.set_double_value(-a[0] / mag)
            fy.set_double_value(-a[1] / mag)
            fz.set_double_value(-a[2] / mag)
        fm.set_double_value(frames.n_to_lbf(self.mass_kg * mag))

    def imu_io(self):
        """What an inertial navigation needs each physics step, as cached
        property getters and their SI scales, and its setters of the
        navigation errors the FCS adds to the truth.

        Returns (getters, scales, setters): 12 getters whose values times the
        scales are the inertial body rates p, q, r (rad/s, FRD: what a gyro
        measures, the Earth's rotation included), the specific force at the
        CG (m/s^2, FRD: what an accelerometer measures), the NED velocity
        (m/s) and roll, pitch, yaw (rad); and 6 setters of the velocity (NED,
        m/s) and roll, pitch, yaw (rad) errors, estimate minus truth."""
        n = self._node
        g = frames.G_MPS2
        getters = ([n(f"velocities/{a}i-rad_sec").get_double_value for a in "pqr"]
                   + [n(f"accelerations/N{a}").get_double_value for a in "xyz"]
                   + [self._vn_fps.get_double_value, self._ve_fps.get_double_value, self._vd_fps.get_double_value]
                   + [self._phi.get_double_value, self._theta.get_double_value, self._psi.get_double_value])
        # JSBSim's load factors are the specific force in g, z positive up
        scales = (1.0, 1.0, 1.0, g, g, -g, *(frames.ft_to_m(1.0),) * 3, 1.0, 1.0, 1.0)
        setters = [n(f"ap/nav/{name}").set_double_value for name in
                   ("vn-err-mps", "ve-err-mps", "vd-err-mps", "phi-err-rad", "theta-err-rad", "psi-err-rad")]
        if self.frame_moving:
            getters, setters = self._imu_io_in_world(getters, setters)
        return tuple(getters), scales, tuple(setters)

    def _imu_io_in_world(self, getters: list, setters: list) -> tuple[list, list]:
        """imu_io's getters and setters for a vehicle in a moving carrier's
        frame (``set_frame``): the velocity read is the world's (JSBSim's plus
        the frame's), the specific force the world's (JSBSim's counts the
        frame's inertial force -m a as a force: the accelerometer does not
        feel it, so a is added back, in body axes), and the velocity error
        written is the world estimate's offset from JSBSim's own velocity."""
        g = frames.G_MPS2
        ft = frames.ft_to_m(1.0)
        phi, theta, psi = getters[9], getters[10], getters[11]

        def f_body() -> np.ndarray:
            return frames.R_WB_from_euler(phi(), theta(), psi()).T @ np.asarray(self.frame_acc_ned_mps2)

        def force(i: int, raw, scale: float):
            return lambda: raw() + float(f_body()[i]) / scale

        def vel(i: int, raw):
            return lambda: raw() + self.frame_vel_ned_mps[i] / ft

        def err(i: int, raw):
            return lambda e: raw(e + self.frame_vel_ned_mps[i])

        getters = (getters[:3] + [force(i, getters[3 + i], (g, g, -g)[i]) for i in range(3)]
                   + [vel(i, getters[6 + i]) for i in range(3)] + getters[9:])
        setters = [err(i, setters[i]) for i in range(3)] + setters[3:]
        return getters, setters

    def set_armed(self, armed: bool) -> None:
        self._armed.set_double_value(1.0 if armed else 0.0)

    def set_ground_mode(self, on: bool) -> None:
        self._ground_mode.set_double_value(1.0 if on else 0.0)

    def set_spool_target(self, target: float) -> None:
        self._spool_target.set_double_value(target)

    # --- stepping and state ---------------------------------------------------
    def run_one(self) -> float:
        """One physics step (dt_s); returns the contact code after it (skid
        feet touching + 10 x crash points touching: ``skid_contact``,
        ``skids_touching``, ``crash_contact``)."""
        self._run()
        return self._contact.get_double_value()

    @property
    def t_s(self) -> float:
        return self._t.get_double_value()

    @property
    def spool(self) -> float:
        return self._spool.get_double_value()

    def motor_commands(self) -> tuple[float, float, float, float]:
        """Normalised motor states in [0, 1] after the motor lag (1 = max thrust)."""
        return tuple(m.get_double_value() for m in self._motor)

    def thrust_total_n(self) -> float:
        return self._thrust_total.get_double_value()

    def contact_code(self) -> float:
        """The contact code now (see ``run_one``)."""
        return self._contact.get_double_value()

    def pos_in_frame_m(self) -> tuple[float, float, float]:
        """The CG's position in JSBSim's frame (NED, m): the world's unless a carrier moves (``set_frame``)."""
        return (
            (self._lat.get_double_value() - ORIGIN_LAT_RAD) * _M_PER_RAD_NORTH,
            (self._lon.get_double_value() - ORIGIN_LON_RAD) * _M_PER_RAD_EAST,
            -frames.ft_to_m(self._h_agl_ft.get_double_value() + self._terrain_ft.get_double_value()),
        )

    def pos_ned_m(self) -> tuple[float, float, float]:
        """The CG's position in the world (NED, m)."""
        p = self.pos_in_frame_m()
        if not self.frame_moving:
            return p
        o = self.frame_offset_ned_m
        return (p[0] + o[0], p[1] + o[1], p[2] + o[2])

    def set_ground_height_m(self, height_m: float) -> None:
        """The height of the surface below the vehicle above the origin's
        ground, m (up): JSBSim's terrain elevation, which its skid contacts
        stand on (one value for every contact point)."""
        self._terrain_ft.set_double_value(frames.m_to_ft(float(height_m)))

    def skid_offsets_frd_m(self) -> np.ndarray:
        """(N_SKIDS, 3) skid feet relative to the CG in body axes (FRD), m.
        JSBSim's structural frame is x aft, y right, z up, in inches."""
        cg = [float(self.fdm[f"inertia/cg-{a}-in"]) for a in "xyz"]
        out = np.empty((N_SKIDS, 3))
        for i in range(N_SKIDS):
            x, y, z = (float(self.fdm[f"gear/unit[{i}]/{a}-position"]) for a in "xyz")
            out[i] = frames.in_to_m(np.array([cg[0] - x, y - cg[1], cg[2] - z]))
        return out

    def rotor_hubs_frd_m(self) -> np.ndarray:
        """(4, 3) the rotor hubs (where the rotors' thrust acts: the external
        reactions rotor1..rotor4 of aircraft/f450/f450.xml) relative to the CG
        in body axes (FRD), m."""
        cg = [float(self.fdm[f"inertia/cg-{a}-in"]) for a in "xyz"]
        out = np.empty((4, 3))
        for k in range(4):
            x, y, z = (float(self.fdm[f"external_reactions/rotor{k + 1}/location-{a}-in"]) for a in "xyz")
            out[k] = frames.in_to_m(np.array([cg[0] - x, y - cg[1], cg[2] - z]))
        return out

    def vel_in_frame_mps(self) -> tuple[float, float, float]:
        """The CG's velocity relative to JSBSim's frame (NED, m/s): the
        world's unless a carrier moves, then relative to the carrier's pad."""
        return (
            frames.ft_to_m(self._vn_fps.get_double_value()),
            frames.ft_to_m(self._ve_fps.get_double_value()),
            frames.ft_to_m(self._vd_fps.get_double_value()),
        )

    def vel_ned_mps(self) -> tuple[float, float, float]:
        """The CG's velocity in the world (NED, m/s)."""
        v = self.vel_in_frame_mps()
        if not self.frame_moving:
            return v
        f = self.frame_vel_ned_mps
        return (v[0] + f[0], v[1] + f[1], v[2] + f[2])

    def euler_rad(self) -> tuple[float, float, float]:
        return (self._phi.get_double_value(), self._theta.get_double_value(), self._psi.get_double_value())

    def state(self) -> VehicleState:
        p = self._p.get_double_value
        q = self._q.get_double_value
        r = self._r.get_double_value
        return VehicleState(
            t_s=self._t.get_double_value(),
            pos_ned_m=np.array(self.pos_ned_m()),
            vel_ned_mps=np.array(self.vel_ned_mps()),
            euler_rad=np.array((self._phi.get_double_value(), self._theta.get_double_value(), frames.wrap_pi(self._psi.get_double_value()))),
            rates_frd_rps=np.array((p(), q(), r())),
            on_ground=skid_contact(self._contact.get_double_value()),
        )

    def cg_height_on_ground_m(self) -> float:
        """CG height above the ground when resting on the skids: the lowest
        skid foot below the CG less the static sag (m g shared by the skids)."""
        z_in = min(float(self.fdm[f"gear/unit[{i}]/z-position"]) for i in range(N_SKIDS))
        return -frames.in_to_m(z_in) - self.mass_kg * frames.G_MPS2 / (N_SKIDS * SKID_SPRING_N_PER_M)

    def close(self) -> None:
        """Drop the FGFDMExec (the vehicle cannot be stepped after this)."""
        self.fdm = None
        self._run = None


@functools.cache
def rotor_hubs_of(aircraft: str) -> np.ndarray:
    """An aircraft's rotor hubs (``JSBSimVehicle.rotor_hubs_frd_m``), read once
    per process: for checks made before anything flies."""
    v = JSBSimVehicle(aircraft, 240, (0.0, 0.0, -10.0), 0.0, (0.0, 0.0, 0.0))
    try:
        hubs = v.rotor_hubs_frd_m()
    finally:
        v.close()
    hubs.setflags(write=False)
    return hubs
