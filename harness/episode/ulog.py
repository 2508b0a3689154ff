"""An episode's telemetry as a PX4 ULog file, to open in Flight Review,
PlotJuggler or Foxglove as a PX4 flight is opened.

Topics (PX4's names and field names, a subset of their fields; uORB's
float32 where PX4 has it), one sample per control step (20 Hz):

- vehicle_local_position: the navigation's estimate (NED from the harness's
  origin, m and m/s; heading rad; eph/epv from EKF2 where it flies).
- vehicle_local_position_groundtruth, vehicle_attitude_groundtruth: the
  truth, as PX4's SITL logs it beside the estimate.
- vehicle_attitude: the navigation's attitude as PX4's quaternion (w, x, y,
  z; body FRD to NED).
- vehicle_local_position_setpoint: the stack's velocity set-point (position
  and yaw NaN: the stack commands velocity and yaw rate).
- vehicle_global_position: the estimate as WGS-84 latitude and longitude
  (deg) about the harness's origin (harness.dynamics.vehicle), altitude m.
- vehicle_land_detected, vehicle_status (nav_state 14 OFFBOARD while the
  stack flies, 18 AUTO_LAND once it commands the landing; armed throughout).
- estimator_status (EKF2 episodes): accuracies, test ratios and the
  control, solution and GNSS-check bit fields ECL reported.
- harness_target_image: the pad in the image as the detector found it, as
  the stack's filter estimated it and as it truly was (px, rad): the
  image-space states the paper's stack works in, which no PX4 topic holds.

Not written, because the harness does not model or log them: vehicle
angular velocity, attitude set-points, GNSS receiver fixes, distance sensor
samples, battery; landing_target_pose (the stack's metric estimate of the pad
is its own, not in telemetry). Parameters: the episode's EKF2 parameters
under their PX4 names. Timestamps: simulated time in microseconds from the
episode's start (PX4's are boot time), plus one so that none is zero.

Why a writer of our own: the ULog format (PX4's "ULog File Format" page) is a
few message kinds of fixed layout, and pyulog, which the tests read the file
back with, re-writes a file it parsed but has no public API to build one.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pandas as pd

_MAGIC = b"ULog\x01\x12\x35"
_FILE_VERSION = 1
#: PX4's vehicle_status.nav_state values used here (uORB vehicle_status.msg)
NAV_STATE_OFFBOARD, NAV_STATE_AUTO_LAND = 14, 18
ARMING_STATE_ARMED = 2

_STRUCT = {"uint64_t": "Q", "float": "f", "double": "d", "uint8_t": "B", "bool": "?", "uint16_t": "H",
           "uint32_t": "I", "int32_t": "i"}


def _msg(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _quaternion(roll, pitch, yaw) -> np.ndarray:
    """(n, 4) quaternions (w, x, y, z) of ZYX Euler angles (rad), body FRD to NED, as PX4's q (and as
    the MAVLink endpoint's ATTITUDE_QUATERNION, harness.external.endpoint)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat(scalar_first=True)


def _col(t: pd.DataFrame, name: str, default: float = math.nan) -> np.ndarray:
    return t[name].to_numpy(dtype=float) if name in t else np.full(len(t), default)


def _positions(t: pd.DataFrame) -> dict[str, dict[str, tuple[str, np.ndarray]]]:
    """The position and attitude topics: name -> field -> (type, values)."""
    nav_q = _quaternion(_col(t, "nav_roll_rad"), _col(t, "nav_pitch_rad"), _col(t, "nav_yaw_rad"))
    true_q = _quaternion(_col(t, "roll_rad"), _col(t, "pitch_rad"), _col(t, "yaw_rad"))
    valid = np.isfinite(_col(t, "nav_pos_n_m")).astype(float)
    est = {"x": ("float", _col(t, "nav_pos_n_m")), "y": ("float", _col(t, "nav_pos_e_m")),
           "z": ("float", -_col(t, "nav_alt_m")), "vx": ("float", _col(t, "nav_vel_n_mps")),
           "vy": ("float", _col(t, "nav_vel_e_mps")), "vz": ("float", _col(t, "nav_vel_d_mps")),
           "heading": ("float", _col(t, "nav_yaw_rad")), "eph": ("float", _col(t, "ekf2_eph_m")),
           "epv": ("float", _col(t, "ekf2_epv_m")), "xy_valid": ("bool", valid), "z_valid": ("bool", valid),
           "v_xy_valid": ("bool", valid), "v_z_valid": ("bool", valid)}
    truth = {"x": ("float", _col(t, "pos_n_m")), "y": ("float", _col(t, "pos_e_m")),
             "z": ("float", -_col(t, "alt_m")), "vx": ("float", _col(t, "vel_n_mps")),
             "vy": ("float", _col(t, "vel_e_mps")), "vz": ("float", _col(t, "vel_d_mps")),
             "heading": ("float", _col(t, "yaw_rad"))}
    return {"vehicle_local_position": est, "vehicle_local_position_groundtruth": truth,
            "vehicle_attitude": {"q": ("float[4]", nav_q)}, "vehicle_attitude_groundtruth": {"q": ("float[4]", true_q)}}


def _global(t: pd.DataFrame) -> dict[str, tuple[str, np.ndarray]]:
    from harness.dynamics.vehicle import geodetic_of_ned

    lat, lon = [], []
    for n, e in zip(_col(t, "nav_pos_n_m"), _col(t, "nav_pos_e_m")):
        la, lo, _ = geodetic_of_ned((n, e, 0.0))
        lat.append(la)
        lon.append(lo)
    return {"lat": ("double", np.array(lat)), "lon": ("double", np.array(lon)), "alt": ("float", _col(t, "nav_alt_m")),
            "eph": ("float", _col(t, "ekf2_eph_m")), "epv": ("float", _col(t, "ekf2_epv_m"))}


def _status(t: pd.DataFrame) -> dict[str, dict[str, tuple[str, np.ndarray]]]:
    land = _col(t, "sp_land", 0.0)
    landing = np.maximum.accumulate(np.nan_to_num(land, nan=0.0)) > 0
    on_ground = np.nan_to_num(_col(t, "on_ground", 0.0), nan=0.0)
    out = {"vehicle_status": {"nav_state": ("uint8_t", np.where(landing, NAV_STATE_AUTO_LAND, NAV_STATE_OFFBOARD)),
                              "arming_state": ("uint8_t", np.full(len(t), ARMING_STATE_ARMED))},
           "vehicle_land_detected": {"landed": ("bool", on_ground), "ground_contact": ("bool", on_ground)},
           "vehicle_local_position_setpoint": {
               "x": ("float", np.full(len(t), math.nan)), "y": ("float", np.full(len(t), math.nan)),
               "z": ("float", np.full(len(t), math.nan)), "yaw": ("float", np.full(len(t), math.nan)),
               "yawspeed": ("float", _col(t, "sp_yaw_rate_rps")), "vx": ("float", _col(t, "sp_vel_n_mps")),
               "vy": ("float", _col(t, "sp_vel_e_mps")), "vz": ("float", _col(t, "sp_vel_d_mps"))}}
    if "ekf2_eph_m" in t and t["ekf2_eph_m"].notna().any():
        bits = {name: np.nan_to_num(_col(t, col, 0.0)) for name, col in (
            ("control_mode_flags", "ekf2_control_bits"), ("solution_status_flags", "ekf2_soln_bits"),
            ("gps_check_fail_flags", "ekf2_gps_check_fail_bits"))}
        out["estimator_status"] = {
            "pos_horiz_accuracy": ("float", _col(t, "ekf2_eph_m")), "pos_vert_accuracy": ("float", _col(t, "ekf2_epv_m")),
            "vel_test_ratio": ("float", _col(t, "ekf2_ratio_vel")), "pos_test_ratio": ("float", _col(t, "ekf2_ratio_pos")),
            "hgt_test_ratio": ("float", _col(t, "ekf2_ratio_hgt")), "mag_test_ratio": ("float", _col(t, "ekf2_ratio_mag")),
            "control_mode_flags": ("uint32_t", bits["control_mode_flags"]),
            "solution_status_flags": ("uint16_t", bits["solution_status_flags"]),
            "gps_check_fail_flags": ("uint16_t", bits["gps_check_fail_flags"])}
    return out


def _image_target(t: pd.DataFrame) -> dict[str, tuple[str, np.ndarray]]:
    fields = {}
    for src in ("det", "est", "truth"):
        for q, unit in (("xc", "px"), ("yc", "px"), ("theta", "rad"), ("w", "px"), ("h", "px")):
            fields[f"{src}_{q}"] = ("float", _col(t, f"{src}_{q}_{unit}"))
    fields["detected"] = ("bool", np.nan_to_num(_col(t, "detected", 0.0)))
    fields["accepted"] = ("bool", np.nan_to_num(_col(t, "est_accepted", 0.0)))
    fields["visible_fraction"] = ("float", _col(t, "visible_fraction"))
    return fields


def topics(telemetry: pd.DataFrame) -> dict[str, dict[str, tuple[str, np.ndarray]]]:
    """Every topic of the module docstring: name -> field -> (ULog type, values per control step)."""
    out = _positions(telemetry)
    out["vehicle_global_position"] = _global(telemetry)
    out.update(_status(telemetry))
    out["harness_target_image"] = _image_target(telemetry)
    return out


def _info(key_type: str, key: str, value: bytes) -> bytes:
    k = f"{key_type} {key}".encode()
    return _msg("I", struct.pack("<B", len(k)) + k + value)


def _definitions(row: dict, start_us: int, fmt: dict) -> bytes:
    """The header, the flag bits, the formats, the info and the parameters."""
    out = bytearray(_MAGIC + struct.pack("<BQ", _FILE_VERSION, start_us))
    out += _msg("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    for name, fields in fmt.items():
        spec = "".join(f"{typ} {field};" for field, (typ, _) in fields.items())
        out += _msg("F", f"{name}:uint64_t timestamp;{spec}".encode())
    for key, text in (("sys_name", "harness"), ("ver_sw", str(row.get("version", ""))),
                      ("harness_episode_id", str(row.get("episode_id", ""))), ("harness_site", str(row.get("site", ""))),
                      ("harness_outcome", str(row.get("outcome", "")))):
        value = text.encode()
        out += _info(f"char[{len(value)}]", key, value)
    for key in sorted(k for k in row if k.startswith("ekf2_") and isinstance(row[k], (int, float))
                      and not isinstance(row[k], bool) and math.isfinite(row[k])):
        name = key.upper().encode()
        out += _msg("P", struct.pack("<B", len(f"float {key.upper()}")) + b"float " + name
                    + struct.pack("<f", float(row[key])))
    return bytes(out)


def _pack(typ: str, value) -> bytes:
    if typ.endswith("]"):
        base, n = typ[:-1].split("[")
        return struct.pack("<" + _STRUCT[base] * int(n), *(float(v) for v in value))
    if typ in ("float", "double"):
        return struct.pack("<" + _STRUCT[typ], float(value))
    return struct.pack("<" + _STRUCT[typ], bool(value) if typ == "bool" else int(value))


def write_ulog(telemetry: pd.DataFrame, row: dict, path: str | Path) -> Path:
    """Write ``telemetry`` (harness.episode.telemetry's frame, one row per
    control step) and its episode's result ``row`` as a ULog at ``path``."""
    path = Path(path)
    t_us = np.round(telemetry["t_s"].to_numpy(dtype=float) * 1e6).astype(np.int64) + 1
    fmt = topics(telemetry)
    data = bytearray(_definitions(row, int(t_us[0]) if len(t_us) else 1, fmt))
    for msg_id, name in enumerate(fmt):
        data += _msg("A", struct.pack("<BH", 0, msg_id) + name.encode())
    fields = [list(f.values()) for f in fmt.values()]
    for k, stamp in enumerate(t_us):  # in time order, every topic at each control step
        for msg_id, cols in enumerate(fields):
            payload = struct.pack("<HQ", msg_id, int(stamp)) + b"".join(_pack(typ, vals[k]) for typ, vals in cols)
            data += _msg("D", payload)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(bytes(data))
    return path

