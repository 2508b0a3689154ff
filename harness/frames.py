"""Rotations, frame transforms, pinhole projection and JSBSim unit conversion.

Conventions (docs/architecture.md):
- World frame NED, origin at the landing-site centre on the ground.
- Body frame FRD; R_WB = Rz(yaw) @ Ry(pitch) @ Rx(roll) maps body vectors to
  world vectors.
- Camera frame OpenCV (x right, y down, z forward); the camera looks down with
  image-up along body-forward: R_BC = [[0,-1,0],[1,0,0],[0,0,1]] (its columns
  are the camera axes written in body axes).
- OpenGL camera axes = OpenCV camera axes @ diag(1, -1, -1).
- Pinhole: fx = (W/2) / tan(HFOV/2), pixel centres at integers,
  cx = (W-1)/2, cy = (H-1)/2.

This is the only module where feet, pounds and slugs appear.
"""

from __future__ import annotations

import math

import numpy as np

# --- JSBSim units -----------------------------------------------------------
FT_M = 0.3048  # metres per foot (exact)
LBF_N = 4.4482216152605  # newtons per pound-force
LBM_KG = 0.45359237  # kilograms per pound-mass (exact)
SLUG_KG = LBF_N / FT_M  # kilograms per slug (1 lbf s^2 / ft)
SLUGFT2_KGM2 = SLUG_KG * FT_M**2  # kg m^2 per slug ft^2
LBFFT_NM = LBF_N * FT_M  # N m per lbf ft
G_MPS2 = 9.80665


def ft_to_m(x):
    return x * FT_M


def m_to_ft(x):
    return x / FT_M


def in_to_m(x):
    return x * 0.0254


def lbf_to_n(x):
    return x * LBF_N


def n_to_lbf(x):
    return x / LBF_N


def lbm_to_kg(x):
    return x * LBM_KG


def kg_to_lbm(x):
    return x / LBM_KG


def slug_to_kg(x):
    return x * SLUG_KG


def kg_to_slug(x):
    return x / SLUG_KG


def slugft2_to_kgm2(x):
    return x * SLUGFT2_KGM2


def kgm2_to_slugft2(x):
    return x / SLUGFT2_KGM2


def lbfft_to_nm(x):
    return x * LBFFT_NM


def nm_to_lbfft(x):
    return x / LBFFT_NM


# --- rotations --------------------------------------------------------------
def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def R_WB_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Body (FRD) to world (NED) rotation from ZYX Euler angles in radians."""
    # np.dot: the same BLAS product as ``@`` (bit for bit), at 60 % of its call cost (20 Hz, several per step)
    return np.dot(np.dot(rot_z(yaw), rot_y(pitch)), rot_x(roll))


def euler_from_R_WB(R: np.ndarray) -> np.ndarray:
    """Inverse of R_WB_from_euler: (roll, pitch, yaw) in rad, pitch in [-pi/2, pi/2]."""
    pitch = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def wrap_pi(a: float) -> float:
    """Wrap an angle in rad to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# --- camera -----------------------------------------------------------------
R_BC_DOWN = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
CV_TO_GL = np.diag([1.0, -1.0, -1.0])


def intrinsics(width_px: int, height_px: int, hfov_rad: float) -> np.ndarray:
    """Pinhole intrinsics with square pixels and the principal point at the
    image centre, pixel centres at integers."""
    if width_px <= 0 or height_px <= 0:
        raise ValueError(f"image size must be positive, got {width_px}x{height_px}")
    if not 0.0 < hfov_rad < math.pi:
        raise ValueError(f"horizontal field of view must be in (0, pi) rad, got {hfov_rad}")
    f = (width_px / 2.0) / math.tan(hfov_rad / 2.0)
    return np.array([[f, 0.0, (width_px - 1) / 2.0], [0.0, f, (height_px - 1) / 2.0], [0.0, 0.0, 1.0]])


def camera_pose_world(
    pos_ned_m: np.ndarray, euler_rad: np.ndarray, R_BC: np.ndarray = R_BC_DOWN, t_BC_m=(0.0, 0.0, 0.0)
) -> tuple[np.ndarray, np.ndarray]:
    """Camera pose in the world: (R_WC, t_WC_m), OpenCV camera axes.

    The last pose is remembered (by the values of its inputs) and returned
    again, read-only, for the same inputs: within one control step the truth,
    the renderer and the estimator ask for the camera pose of the same state
    (with ideal navigation, the same numbers) up to four times."""
    # the inputs' bytes: exact equality, signed zeros told apart; a read-only mount (R_BC, t_BC_m:
    # the same arrays call after call) is compared by identity, any other by its bytes
    key = (np.asarray(pos_ned_m, float).tobytes(), np.asarray(euler_rad, float).tobytes())
    if _POSE_MEMO and _POSE_MEMO[0] == key:
        mount = _POSE_MEMO[2]
        if (mount[0] is R_BC and mount[1] is t_BC_m and _read_only(R_BC) and _read_only(t_BC_m)) \
                or mount[2] == _mount_bytes(R_BC, t_BC_m):
            return _POSE_MEMO[1]
    R_WB = R_WB_from_euler(*euler_rad)
    R_WC = np.dot(R_WB, R_BC)
    t_WC = np.asarray(pos_ned_m, float) + np.dot(R_WB, np.asarray(t_BC_m, float))
    R_WC.setflags(write=False)
    t_WC.setflags(write=False)
    _POSE_MEMO[:] = [key, (R_WC, t_WC), (R_BC, t_BC_m, _mount_bytes(R_BC, t_BC_m))]
    return R_WC, t_WC


def _read_only(a) -> bool:
    return isinstance(a, np.ndarray) and not a.flags.writeable


def _mount_bytes(R_BC, t_BC_m) -> bytes:
    return np.asarray(R_BC, float).tobytes() + np.asarray(t_BC_m, float).tobytes()


#: [key, (R_WC, t_WC), (R_BC, t_BC_m, their bytes)] of the last camera_pose_world call
_POSE_MEMO: list = []


def world_to_camera(points_w: np.ndarray, R_WC: np.ndarray, t_WC: np.ndarray) -> np.ndarray:
    """Points (N,3) in NED world to (N,3) in the OpenCV camera frame."""
    return np.dot(np.asarray(points_w, float) - t_WC, R_WC)


def project(points_c: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Pinhole projection of (N,3) camera-frame points to (N,2) pixels.
    Points at or behind the camera plane give inf."""
    p = np.asarray(points_c, float)
    if p.ndim == 2 and p.shape[0] <= 8 and p.shape[1] == 3:
        # a few points (a pad's corners, at 20 Hz): plain floats, the same operations in the same
        # order as the arrays below (fx * x / z + cx), so the same numbers at a fraction of the cost
        (fx, _, cx), (_, fy, cy), _ = np.asarray(K, float).tolist()
        pts = p.tolist()
        if all(z > 1e-9 for _, _, z in pts):
            return np.array([[fx * x / z + cx, fy * y / z + cy] for x, y, z in pts]).reshape(len(pts), 2)
    z = p[:, 2]
    out = np.full((p.shape[0], 2), np.inf)
    ok = z > 1e-9
    out[ok, 0] = K[0, 0] * p[ok, 0] / z[ok] + K[0, 2]
    out[ok, 1] = K[1, 1] * p[ok, 1] / z[ok] + K[1, 2]
    return out


def project_world(points_w: np.ndarray, K: np.ndarray, R_WC: np.ndarray, t_WC: np.ndarray) -> np.ndarray:
    """World NED points (N,3) straight to pixels (N,2)."""
    return project(world_to_camera(points_w, R_WC, t_WC), K)


def backproject_to_ground(
    pixels: np.ndarray, K: np.ndarray, R_WC: np.ndarray, t_WC: np.ndarray, ground_z_m: float = 0.0
) -> np.ndarray:
    """Rays through pixels (N,2) intersected with the plane z = ground_z_m (NED).
    Returns (N,3) world points; rays that miss the plane give nan."""
    px = np.asarray(pixels, float)
    rays_c = np.column_stack(
        [(px[:, 0] - K[0, 2]) / K[0, 0], (px[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(px))]
    )
    rays_w = rays_c @ R_WC.T
    s = (ground_z_m - t_WC[2]) / rays_w[:, 2]
    s = np.where(s > 0, s, np.nan)
    return t_WC + rays_w * s[:, None]
