"""Navigation by PX4's own estimator: ECL's EKF2 (third_party/px4-ecl, as
flown in PX4 v1.12) run on the simulated sensors of harness/dynamics/sensors.py.

What the stack and the autopilot believe is EKF2's output, as on a PX4
vehicle: its output predictor's attitude, velocity and position at the IMU
rate. Every physics step (240 Hz) the IMU sample of the JSBSim truth goes
into the filter and the estimate's velocity, roll, pitch and yaw errors go
into the FCS (aircraft/f450/Systems/f450_autopilot.xml), so the autopilot's
velocity, attitude and heading loops close on the estimate; once per control
step the barometer, magnetometer, GNSS receiver (at its own rate, after its
latency) and the optional rangefinder and optical flow are sampled and the
``NavState`` is read back. PX4's EKF2 parameter defaults apply, each
overridable from a campaign (``ekf2_<name>``, harness/dynamics/ekf2_params.py).

Start: the filter is aligned and settled, as on a vehicle that has been
powered and flown. Before the episode a warm-up feeds it ``WARMUP_GROUND_S``
of a vehicle standing still at home (the site's origin, on the ground: tilt
and heading alignment, GNSS checks for EKF2_REQ_GPS_H, the origin set there),
then a climb to the start pose along a minimum-jerk path and a hover there
(``WARMUP_HOVER_S``), with the same sensor models and streams as the episode.
The truth of the warm-up is kinematic (no wind, no JSBSim); it ends exactly
at the episode's start state, still and level.

Frames: the EKF's local NED frame has its origin at the GNSS position of
home when the filter first used GNSS; the ``NavState`` position is EKF2's
global position in the world frame (the local one plus where that origin lies
in the world), so it carries the receiver's absolute error, as a GNSS landing
on a surveyed pad does; heights are the EKF's local height (zero where the CG
stood at home, on the ground) plus that CG height, so they compare with the
truth's. ``alt_m`` is EKF2's height above ground from its terrain estimator
when that is valid (a rangefinder or flow fitted), else the height above home.

    nav = Ekf2Navigation(NavSpec(level="ekf2"), streams, faults=())
    flight = Flight(..., navigation=nav)    # binds it: warm-up to the start pose, then the per-step IMU hook
"""

from __future__ import annotations

import math
import time

import numpy as np

from harness import frames
from harness.dynamics import ekf2_params, sensors
from harness.dynamics.trim import thrust_attitude
from harness.dynamics.vehicle import ORIGIN_LAT_RAD, geodetic_of_ned, ned_of_geodetic
from harness.errors import HarnessError
from harness.faults import NAV_FAULTS, FaultClock, FaultSpec
from harness.types import NavState, VehicleState

try:
    from harness.dynamics import _ecl
except ImportError as exc:  # pragma: no cover - a broken install
    _ecl = None
    _IMPORT_ERROR = exc

#: Warm-up on the ground at home, s. Chosen here: EKF2_REQ_GPS_H (10 s of passing GPS checks) plus 2 s.
WARMUP_GROUND_S = 12.0
#: Hover at the start pose after the climb, s. Chosen here: long enough for the output predictor and the
#: bias states to settle after the climb's accelerations (EKF2 learns the accelerometer's z bias in seconds).
WARMUP_HOVER_S = 8.0
#: Mean speed of the warm-up's climb to the start pose, m/s (chosen here: a gentle 1 m/s take-off).
WARMUP_SPEED_MPS = 1.0
#: Earth's rotation rate, rad/s (WGS84), which the gyros measure and EKF2 removes.
EARTH_RATE_RPS = 7.2921150e-5
#: Columns of a warm-up event row for _ecl.Ekf2.feed.
_EVENT_WIDTH = 16
_IMU, _BARO, _MAG, _GPS, _RANGE, _FLOW, _IN_AIR, _GND_EFFECT = range(8)


def _require_extension():
    if _ecl is None:
        raise HarnessError(f"the EKF2 extension harness.dynamics._ecl is not built ({_IMPORT_ERROR}); "
                           "reinstall the package (pip install . or make install) to compile it")
    return _ecl


class Ekf2Navigation:
    """EKF2 on simulated sensors (module docstring). ``spec``: NavSpec at level
    ``ekf2``; ``streams``: the episode's Streams (the sensors' named streams);
    ``faults``: FaultSpec objects, the navigation ones acting on the sensors
    (gnss_jump: the receiver's position ``magnitude`` m further north;
    nav_alt_step: the barometer ``magnitude`` m higher; nav_heading_jump: the
    field the compass sees turned by ``magnitude`` deg); EKF2's own checks
    and resets then decide what the estimate does."""

    @property
    def velocity_error_ned_mps(self) -> None:
        """None: the Flight writes no velocity error before a control step; the
        per-step hook writes EKF2's own (``bind``)."""
        return None

    def __init__(self, spec, streams, faults=()):
        ecl = _require_extension()
        self.spec = spec
        self._streams = streams
        self.gnss_spec = sensors.GNSS_CLASSES.get(spec.gnss)  # None: GNSS denied
        self.rangefinder = bool(spec.figure("rangefinder")) or bool(spec.optical_flow)
        self.flow_on = bool(spec.optical_flow)
        overrides = {ekf2_params.CAMPAIGN_NAMES[f]: v for f, v in spec.ekf2_overrides().items()}
        overrides.setdefault("EKF2_AID_MASK", spec.figure("ekf2_aid_mask"))
        self.params = ekf2_params.ecl_parameters(overrides)
        lat0, lon0, _ = geodetic_of_ned(np.zeros(3))
        decl, incl, strength = ecl.mag_field(lat0, lon0)
        self.mag = sensors.Magnetometer(sensors.MagSpec(), sensors.earth_field_ned(decl, incl, strength),
                                        streams.rng("mag"))
        self.baro = sensors.Barometer(sensors.BaroSpec(), streams.rng("baro"))
        self.gnss = sensors.Gnss(self.gnss_spec, streams.rng("gnss")) if self.gnss_spec is not None else None
        self.range_spec, self.flow_spec = sensors.RangeSpec(), sensors.FlowSpec()
        self._range_rng, self._flow_rng = streams.rng("range"), streams.rng("flow")
        for fs in faults:
            if not isinstance(fs, FaultSpec):
                raise HarnessError(f"Navigation faults must be FaultSpec objects, got {type(fs).__name__}")
        self._clocks = [FaultClock(fs) for fs in faults if fs.kind in NAV_FAULTS]
        self._gps_queue: list[tuple[float, tuple]] = []
        self._next_gps_s = 0.0
        self._steps_per_control = None
        self.ekf = None  # made, and warmed up, when bound to the vehicle (its start pose and CG height)
        #: The vehicle's world velocity at the start on a moving carrier (Flight sets it before binding):
        #: the warm-up then moves with the carrier at that velocity (``_warm_up``); None: at rest.
        self.start_velocity_ned_mps: np.ndarray | None = None
        #: on a moving carrier: the thrust per unit mass of the trim it starts in (harness.dynamics.trim), NED m/s^2
        self.start_thrust_accel_ned_mps2: np.ndarray | None = None
        self._last_t: float | None = None
        self._last: NavState | None = None
        self.status: dict = {}
        self._host = [0.0, 0]  # host wall time of the filter and its sensors in flight, s; clock reads

    @property
    def host_s(self) -> float:
        """Host wall time spent in flight on the filter and its sensors, s (the loop's ``nav`` stage)."""
        return self._host[0]

    @property
    def clock_reads(self) -> int:
        """How many host clock reads ``host_s`` took (two per timed call)."""
        return self._host[1]

    def start_moving(self, velocity_ned_mps: np.ndarray, thrust_accel_ned_mps2: np.ndarray) -> None:
        """On a moving carrier (before ``bind``): warm up moving at this world
        velocity, m/s, tilting into the trim of this thrust per unit mass, NED
        m/s^2 (``_warm_up``)."""
        self.start_velocity_ned_mps = np.array(velocity_ned_mps, dtype=float)
        self.start_thrust_accel_ned_mps2 = np.array(thrust_accel_ned_mps2, dtype=float)

    # --- the per-physics-step IMU -------------------------------------------------------
    def bind(self, vehicle, steps_per_control: int):
        """The per-physics-step hook for ``vehicle`` (a JSBSimVehicle): feed the
        IMU sample of the truth after the step, write the estimate's errors into
        the FCS. Returns the hook (called by Flight after every physics step).

        Binding makes the filter and warms it up to the vehicle's start pose
        (module docstring): the IMU rate is the physics rate."""
        self.dt_s = vehicle.dt_s
        self.cg_height_m = vehicle.cg_height_on_ground_m()
        self.imu = sensors.Imu(sensors.IMU_PARTS[self.spec.imu], self.dt_s, self._streams.rng("imu"))
        self.ekf = _ecl.Ekf2(self.params, self.dt_s)
        if self.rangefinder:
            self.ekf.set_rangefinder_limits(self.range_spec.min_m, self.range_spec.max_m)
        if self.flow_on:
            fs = self.flow_spec
            self.ekf.set_optical_flow_limits(fs.max_rate_rps, fs.min_m, fs.max_m)
        self._steps_per_control = steps_per_control
        self._t0_s = self._warm_up(np.array(vehicle.pos_ned_m()), vehicle.euler_rad()[2])
        (rp, rq, rr, nx, ny, nz, vn, ve, vd, phi, theta, psi), k, out = vehicle.imu_io()
        kx, ky, kz, kv = k[3], k[4], k[5], k[6]
        step = self.ekf.step
        self.ekf.set_imu_errors(self.imu.errors(steps_per_control))
        clock, host = time.perf_counter, self._host

        def hook():
            c0 = clock()
            e = step(rp(), rq(), rr(), kx * nx(), ky * ny(), kz * nz(), kv * vn(), kv * ve(), kv * vd(),
                     phi(), theta(), psi())
            out[0](e[0]), out[1](e[1]), out[2](e[2]), out[3](e[3]), out[4](e[4]), out[5](e[5])
            host[0] += clock() - c0
            host[1] += 2

        return hook

    # --- the control-rate sensors and the estimate ---------------------------------------
    def estimate(self, state: VehicleState, ground_height_m: float = 0.0) -> NavState:
        """Sample the slow sensors at ``state.t_s``, hand the IMU its errors for
        the next control period, and read EKF2's estimate (module docstring)."""
        c0 = time.perf_counter()
        try:
            return self._estimate(state, ground_height_m)
        finally:
            self._host[0] += time.perf_counter() - c0
            self._host[1] += 2

    def _estimate(self, state: VehicleState, ground_height_m: float) -> NavState:
        t = float(state.t_s)
        if self._last_t is not None:
            if t < self._last_t:
                raise HarnessError(f"navigation estimates must go forward in time: t={t} after {self._last_t}")
            if t == self._last_t and self._last is not None:
                return self._last
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        faults = self._active_faults(t)
        t_us = int(round((self._t0_s + t) * 1e6))
        R_WB = frames.R_WB_from_euler(*state.euler_rad)
        agl = state.alt_m - ground_height_m
        ekf = self.ekf
        ekf.set_in_air(not state.on_ground)
        ekf.set_gnd_effect(bool(state.on_ground) or agl < self.baro.spec.ground_effect_height_m)
        if dt > 0.0:
            ekf.baro(t_us, self.baro.measure(state.alt_m, agl, dt, faults["nav_alt_step"]))
            m = self.mag.measure(R_WB, math.radians(faults["nav_heading_jump"]))
            ekf.mag(t_us, *m)
            self._gnss(self._t0_s + t, dt, state.pos_ned_m, state.vel_ned_mps, faults["gnss_jump"])
            for arrive_us, msg in self._gnss_arrived(t_us):
                ekf.gps(arrive_us, *msg)
            self._range_and_flow(t_us, dt, state, R_WB, agl)
        if self._steps_per_control is not None:
            ekf.set_imu_errors(self.imu.errors(self._steps_per_control))
        self.status = s = ekf.status()
        self._last = self._nav_state(state, s)
        return self._last

    def _active_faults(self, t: float) -> dict[str, float]:
        out = dict.fromkeys(NAV_FAULTS, 0.0)
        est_alt = self._last.alt_m if self._last is not None else math.inf
        for clock in self._clocks:
            if clock.active(round(t, 9), est_alt):
                out[clock.spec.kind] += clock.spec.magnitude
        return out

    def _gnss(self, t_abs: float, dt: float, pos_ned_m, vel_ned_mps, jump_north_m: float = 0.0) -> None:
        """Advance the receiver's errors by ``dt`` and sample it when due at
        ``t_abs`` (the filter's clock, s): the fix joins the queue to arrive
        after the receiver's latency."""
        if self.gnss is None:
            return
        sp = self.gnss_spec
        self.gnss.advance(dt)
        if t_abs + 1e-9 >= self._next_gps_s:
            self._next_gps_s = t_abs + 1.0 / sp.rate_hz
            p = np.asarray(pos_ned_m, float) + self.gnss.pos_err
            p[0] += jump_north_m
            v = np.asarray(vel_ned_mps, float) + self.gnss.velocity_error()
            lat, lon, alt = geodetic_of_ned(p)
            arrive_us = int(round((t_abs + sp.latency_ms * 1e-3) * 1e6))
            self._gps_queue.append((arrive_us, (lat, lon, alt, v[0], v[1], v[2], sp.eph_m, sp.epv_m, sp.sacc_mps,
                                                sp.fix_type, sp.nsats, sp.pdop)))

    def _gnss_arrived(self, t_us: int) -> list[tuple[int, tuple]]:
        """The queued fixes that have arrived by ``t_us``, oldest first, taken off the queue."""
        n = 0
        while n < len(self._gps_queue) and self._gps_queue[n][0] <= t_us:
            n += 1
        out, self._gps_queue = self._gps_queue[:n], self._gps_queue[n:]
        return out

    def _range_and_flow(self, t_us: int, dt: float, state: VehicleState, R_WB: np.ndarray, agl: float) -> None:
        if not self.rangefinder:
            return
        cos_tilt = float(R_WB[2, 2])
        if cos_tilt <= 0.1:
            return
        slant = max(agl, 0.0) / cos_tilt
        rs = self.range_spec
        r = slant + math.hypot(rs.noise_m, rs.noise_per_m * slant) * float(self._range_rng.standard_normal())
        if rs.min_m <= slant <= rs.max_m:
            self.ekf.range(t_us, r, 100)
        if self.flow_on:
            fs = self.flow_spec
            v_body = R_WB.T @ np.asarray(state.vel_ned_mps, float)
            w = np.asarray(state.rates_frd_rps, float)
            d = max(slant, fs.min_m)
            n = fs.noise_rps * self._flow_rng.standard_normal(2)
            fx = (v_body[1] / d - w[0] + n[0]) * dt
            fy = (-v_body[0] / d - w[1] + n[1]) * dt
            quality = 255 if fs.min_m <= slant <= fs.max_m else 0
            self.ekf.flow(t_us, fx, fy, dt, quality)

    def _nav_state(self, state: VehicleState, s: dict) -> NavState:
        origin = ned_of_geodetic(s["origin_lat_deg"], s["origin_lon_deg"]) if s["origin_valid"] else (0.0, 0.0)
        pd = s["pd_m"] - self.cg_height_m
        pos = np.array([s["pn_m"] + origin[0], s["pe_m"] + origin[1], pd])
        alt = (s["terrain_vpos_m"] - s["pd_m"]) + self.cg_height_m if s["hagl_valid"] else -pd
        gyro_bias = np.array([s["gyro_bias_x_rps"], s["gyro_bias_y_rps"], s["gyro_bias_z_rps"]])
        return NavState(
            t_s=state.t_s,
            pos_ned_m=pos,
            vel_ned_mps=np.array([s["vn_mps"], s["ve_mps"], s["vd_mps"]]),
            euler_rad=np.array([s["roll_rad"], s["pitch_rad"], s["yaw_rad"]]),
            rates_frd_rps=np.asarray(state.rates_frd_rps, float) + self.imu.bias[:3] - gyro_bias,
            alt_m=float(alt),
            on_ground=state.on_ground,
        )

    # --- warm-up -------------------------------------------------------------------------
    def _warm_up(self, start_pos: np.ndarray, yaw: float) -> float:
        """Feed the filter the warm-up (module docstring); returns its length, s."""
        home = np.array([0.0, 0.0, -self.cg_height_m])
        dist = float(np.linalg.norm(start_pos - home))
        climb_s = max(4.0, math.ceil(dist / WARMUP_SPEED_MPS))
        total_s = WARMUP_GROUND_S + climb_s + WARMUP_HOVER_S
        n = int(round(total_s / self.dt_s))
        total_s = n * self.dt_s
        t = np.arange(1, n + 1) * self.dt_s
        pos, vel, acc = _min_jerk(home, start_pos, (t - WARMUP_GROUND_S) / climb_s, climb_s)
        v0 = self.start_velocity_ned_mps
        if v0 is not None:  # on a moving carrier: the same warm-up in a frame moving at the start velocity
            v0 = np.array([v0[0], v0[1], 0.0])  # (Galilean: the IMU's samples are the same, GNSS sees the motion)
            pos = pos + (t - total_s)[:, None] * v0
            vel = vel + v0
        f_ned = acc - np.array([0.0, 0.0, frames.G_MPS2])
        f_att = f_ned
        if self.start_thrust_accel_ned_mps2 is not None:
            # tilt into the start's trim over the climb (the specific force is the same: thrust and drag balance)
            ramp = np.clip((t - WARMUP_GROUND_S) / climb_s, 0.0, 1.0)[:, None]
            f_att = f_ned + ramp * (self.start_thrust_accel_ned_mps2 - np.array([0.0, 0.0, -frames.G_MPS2]))
        R = thrust_attitude(f_att, yaw)
        rates = _body_rates(R, self.dt_s)
        f_body = np.einsum("kji,kj->ki", R, f_ned)
        rates += np.einsum("kji,j->ki", R, EARTH_RATE_RPS * np.array(
            [math.cos(ORIGIN_LAT_RAD), 0.0, -math.sin(ORIGIN_LAT_RAD)]))
        imu_rows = np.zeros((n, _EVENT_WIDTH))
        imu_rows[:, 0] = np.round(t * 1e6)
        imu_rows[:, 1] = _IMU
        imu_rows[:, 2:5], imu_rows[:, 5:8] = rates, f_body
        self.ekf.set_imu_errors(self.imu.errors(n))
        events = [imu_rows]
        control = self._steps_per_control  # the slow sensors at the control rate, as in the episode
        for k in range(control - 1, n, control):
            events.append(self._warm_up_sensors(t[k], control * self.dt_s, pos[k], vel[k], R[k],
                                                on_ground=t[k] < WARMUP_GROUND_S))
        for arrive_us, msg in self._gnss_arrived(int(round(total_s * 1e6))):
            row = np.zeros((1, _EVENT_WIDTH))
            row[0, :2 + len(msg)] = (arrive_us, _GPS, *msg)
            events.append(row)
        rows = np.concatenate([e.reshape(-1, _EVENT_WIDTH) for e in events])
        # in time order; at equal times the sensors (kind > 0) before the IMU sample that fuses them
        order = np.lexsort((-rows[:, 1], rows[:, 0]))
        self.ekf.feed(rows[order])
        return total_s

    def _warm_up_sensors(self, t: float, dt: float, pos, vel, R_WB, on_ground: bool) -> np.ndarray:
        """The slow sensors' events of one warm-up control period of ``dt`` s ending at ``t`` s."""
        out = []
        t_us = round(t * 1e6)
        agl = -float(pos[2])
        out.append((t_us, _IN_AIR, 0.0 if on_ground else 1.0))
        # the motors are off on the ground at home: no ground effect there; in the climb, near the ground
        out.append((t_us, _GND_EFFECT, 1.0 if (not on_ground and agl < self.baro.spec.ground_effect_height_m) else 0.0))
        h = self.baro.measure(agl, agl if not on_ground else math.inf, dt)  # motors off at home: no ground effect
        out.append((t_us, _BARO, h))
        out.append((t_us, _MAG, *self.mag.measure(R_WB)))
        self._gnss(t, dt, pos, vel)
        if self.rangefinder and agl >= self.range_spec.min_m:
            out.append((t_us, _RANGE, agl, 100))
        if self.flow_on:
            v_body = R_WB.T @ np.asarray(vel, float)
            d = max(agl, self.flow_spec.min_m)
            q = 255 if self.flow_spec.min_m <= agl <= self.flow_spec.max_m else 0
            out.append((t_us, _FLOW, v_body[1] / d * dt, -v_body[0] / d * dt, dt, q))
        rows = np.zeros((len(out), _EVENT_WIDTH))
        for i, r in enumerate(out):
            rows[i, :len(r)] = r
        return rows


def _min_jerk(p0: np.ndarray, p1: np.ndarray, s: np.ndarray, duration_s: float):
    """Position, velocity and acceleration (each (n, 3)) along a minimum-jerk
    path from p0 to p1 at normalised times ``s`` (clipped to [0, 1])."""
    s = np.clip(s, 0.0, 1.0)[:, None]
    d = (p1 - p0)[None, :]
    pos = p0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration_s
    acc = d * (60 * s - 180 * s**2 + 120 * s**3) / duration_s**2
    return pos, vel, acc


def _body_rates(R: np.ndarray, dt_s: float) -> np.ndarray:
    """Body rates (n, 3), rad/s, of a sequence of attitudes: the skew part of R_k^T R_{k+1} / dt."""
    dR = np.einsum("kji,kjl->kil", R[:-1], R[1:])
    w = 0.5 * np.stack([dR[:, 2, 1] - dR[:, 1, 2], dR[:, 0, 2] - dR[:, 2, 0], dR[:, 1, 0] - dR[:, 0, 1]], axis=1)
    return np.vstack([w / dt_s, np.zeros((1, 3))])
