"""Procedural, seeded textures for grounds, pads, objects and occluders.

Pure numpy/OpenCV; no downloaded assets. Every function takes a
``numpy.random.Generator`` and returns an (H, W, 3) uint8 RGB image whose
values are display albedos (the renderer multiplies them by the light).

Pad textures are laid out in the pad frame: image columns run along the pad's
+y (width, east at yaw 0) and image rows run from the pad's +x edge (front,
north at yaw 0) at row 0 to its -x edge at the last row, so a pad seen from
straight above with yaw 0 (image-up = north) looks like its texture.
"""

from __future__ import annotations

import cv2
import numpy as np

GROUND_KINDS = ("grass", "road", "dirt", "plain")
#: Water around a ship (harness.dynamics.carrier): a site's ground, never a
#: training scene's (perception/dataset.py draws its grounds from GROUND_KINDS).
SEA_KINDS = ("sea",)
PAD_KINDS = ("white", "helipad", "box", "aruco")
OCCLUDER_KINDS = ("cloth", "plank", "leaves")

# metres of ground covered by one repeat of a ground texture
GROUND_TILE_M = {"grass": 6.0, "road": 6.0, "dirt": 6.0, "plain": 6.0, "sea": 12.0}

ARUCO_DICT = cv2.aruco.DICT_4X4_50


def _noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """Tileable smooth value noise in [0, 1], (size, size) float32.

    A random (cells x cells) grid is upsampled with cubic interpolation after
    wrap-padding, so the result repeats seamlessly across texture borders.
    """
    g = rng.random((cells, cells), dtype=np.float32)
    pad = 2
    gp = np.pad(g, pad, mode="wrap")
    scale = size / cells
    big = cv2.resize(gp, (int(round(gp.shape[1] * scale)),) * 2, interpolation=cv2.INTER_CUBIC)
    off = int(round(pad * scale))
    return np.clip(big[off : off + size, off : off + size], 0.0, 1.0)


def _fbm(rng: np.random.Generator, size: int, octaves=(4, 8, 16, 32, 64), gain: float = 0.55) -> np.ndarray:
    """Fractal (multi-octave) tileable noise, zero mean, about unit std."""
    out = np.zeros((size, size), np.float32)
    amp = 1.0
    for cells in octaves:
        out += amp * (_noise(rng, size, cells) - 0.5)
        amp *= gain
    return out / (out.std() + 1e-6)


def _tint(base_rgb, field: np.ndarray, amount: float) -> np.ndarray:
    rgb = np.asarray(base_rgb, np.float32)[None, None, :] * (1.0 + amount * field[..., None])
    return rgb


def _to_u8(img: np.ndarray) -> np.ndarray:
    return np.clip(img * 255.0, 0, 255).astype(np.uint8)


def ground_texture(kind: str, rng: np.random.Generator, size: int = 1024) -> np.ndarray:
    """A tileable ground texture covering GROUND_TILE_M[kind] metres per side."""
    if kind not in GROUND_KINDS + SEA_KINDS:
        raise ValueError(f"unknown ground kind {kind!r}; choose from {', '.join(GROUND_KINDS + SEA_KINDS)}")
    if kind == "sea":
        return _sea_texture(rng, size)
    if kind == "grass":
        big = _fbm(rng, size, (3, 6, 12))
        fine = _noise(rng, size, size // 4) - 0.5
        img = _tint((0.20, 0.42, 0.13), big, 0.22)
        img[..., 1] *= 1.0 + 0.45 * fine
        img[..., 0] *= 1.0 + 0.30 * fine
        # blades: short dark and light strokes
        n = size * 6
        xy = rng.integers(0, size, (n, 2))
        ang = rng.normal(1.57, 0.5, n)
        ln = rng.integers(3, 9, n)
        shade = rng.choice([0.65, 1.35], n)
        canvas = np.ones((size, size), np.float32)
        for (x, y), a, length, s in zip(xy, ang, ln, shade):
            x2, y2 = int(x + length * np.cos(a)), int(y - length * np.sin(a))
            cv2.line(canvas, (int(x), int(y)), (x2, y2), float(s), 1, cv2.LINE_AA)
        img *= canvas[..., None]
    elif kind == "road":
        big = _fbm(rng, size, (4, 8, 16))
        grain = rng.normal(0.0, 1.0, (size, size)).astype(np.float32)
        grain = cv2.GaussianBlur(grain, (3, 3), 0.7)
        img = _tint((0.27, 0.27, 0.28), big, 0.12)
        img *= (1.0 + 0.22 * grain)[..., None]
        # aggregate: light speckles
        n = size * size // 90
        ys, xs = rng.integers(0, size, n), rng.integers(0, size, n)
        img[ys, xs] *= rng.uniform(1.3, 1.9, n)[:, None].astype(np.float32)
    elif kind == "dirt":
        big = _fbm(rng, size, (3, 6, 12, 24))
        fine = _noise(rng, size, size // 3) - 0.5
        img = _tint((0.45, 0.33, 0.22), big, 0.18)
        img *= (1.0 + 0.35 * fine)[..., None]
        n = size * 2
        for x, y, r, s in zip(
            rng.integers(0, size, n), rng.integers(0, size, n), rng.integers(1, 5, n), rng.uniform(0.6, 1.4, n)
        ):
            c = tuple(float(v) for v in np.array([0.50, 0.42, 0.34]) * s)
            cv2.circle(img, (int(x), int(y)), int(r), c, -1, cv2.LINE_AA)
    else:  # plain: light concrete
        big = _fbm(rng, size, (2, 4, 8))
        grain = rng.normal(0.0, 1.0, (size, size)).astype(np.float32)
        img = _tint((0.50, 0.49, 0.46), big, 0.06)
        img *= (1.0 + 0.04 * grain)[..., None]
    return _to_u8(img)


def _sea_texture(rng: np.random.Generator, size: int) -> np.ndarray:
    """Open water seen from above: dark blue-green with swell-scale shading and
    wind ripples. Drawn flat (the waves move the ship, harness.dynamics.
    platform_motion, not the rendered surface); chosen here."""
    big = _fbm(rng, size, (2, 4, 8))
    ripples = _noise(rng, size, size // 8) - 0.5
    img = _tint((0.05, 0.16, 0.22), big, 0.25)
    img *= (1.0 + 0.30 * ripples)[..., None]
    n = size * size // 400  # sparse glints of wave crests
    ys, xs = rng.integers(0, size, n), rng.integers(0, size, n)
    img[ys, xs] *= rng.uniform(1.5, 2.5, n)[:, None].astype(np.float32)
    return _to_u8(img)


def _pad_canvas(length_m: float, width_m: float, px_per_m: float, max_px: int = 1024) -> tuple[int, int]:
    """(rows, cols) of a pad texture: rows along the pad's length, columns along its width."""
    scale = min(px_per_m, max_px / max(length_m, width_m))
    return max(16, int(round(length_m * scale))), max(16, int(round(width_m * scale)))


def pad_texture(
    kind: str, length_m: float, width_m: float, rng: np.random.Generator, aruco_id: int = 0, color_rgb=None
) -> np.ndarray:
    """The top face of a pad (see the module docstring for the layout)."""
    if kind not in PAD_KINDS:
        raise ValueError(f"unknown pad kind {kind!r}; choose from {', '.join(PAD_KINDS)}")
    rows, cols = _pad_canvas(length_m, width_m, 400.0)
    grain = rng.normal(0.0, 1.0, (rows, cols)).astype(np.float32)
    if kind == "white":
        base = np.asarray(color_rgb or (0.93, 0.93, 0.91), np.float32)
        img = np.broadcast_to(base, (rows, cols, 3)).copy() * (1.0 + 0.025 * grain)[..., None]
    elif kind == "helipad":
        base = np.asarray(color_rgb or (0.16, 0.22, 0.35), np.float32)
        img = np.broadcast_to(base, (rows, cols, 3)).copy() * (1.0 + 0.04 * grain)[..., None]
        white = (0.92, 0.92, 0.90)
        s = min(rows, cols)
        cy, cx = rows / 2.0, cols / 2.0
        cv2.circle(img, (int(cx), int(cy)), int(0.42 * s), white, max(2, int(0.05 * s)), cv2.LINE_AA)
        # the "H": two vertical bars along the pad's length and a cross bar
        hh, hw, bar = 0.50 * s, 0.36 * s, 0.085 * s
        for sx in (-1, 1):
            x0 = cx + sx * hw / 2 - bar / 2
            cv2.rectangle(img, (int(x0), int(cy - hh / 2)), (int(x0 + bar), int(cy + hh / 2)), white, -1)
        cv2.rectangle(img, (int(cx - hw / 2), int(cy - bar / 2)), (int(cx + hw / 2), int(cy + bar / 2)), white, -1)
        edge = max(2, int(0.03 * s))
        cv2.rectangle(img, (0, 0), (cols - 1, rows - 1), white, edge)
    elif kind == "box":
        base = np.asarray(color_rgb or (0.62, 0.47, 0.30), np.float32)
        fib = cv2.GaussianBlur(grain, (0, 0), 3.0)
        img = np.broadcast_to(base, (rows, cols, 3)).copy() * (1.0 + 0.10 * fib / (fib.std() + 1e-6))[..., None]
        tape = int(0.10 * cols)
        img[:, cols // 2 - tape // 2 : cols // 2 + tape // 2] = np.array([0.72, 0.60, 0.40], np.float32)
    else:  # aruco: white pad with a DICT_4X4_50 marker filling most of it
        img = np.full((rows, cols, 3), 0.94, np.float32) * (1.0 + 0.02 * grain)[..., None]
        side = int(0.84 * min(rows, cols))
        d = cv2.aruco.getPredefinedDictionary(ARUCO_DICT)
        marker = cv2.aruco.generateImageMarker(d, int(aruco_id), side)
        r0, c0 = (rows - side) // 2, (cols - side) // 2
        m = marker.astype(np.float32) / 255.0 * 0.90 + 0.04
        img[r0 : r0 + side, c0 : c0 + side] = m[..., None]
    return _to_u8(img)


def box_side_texture(color_rgb, rng: np.random.Generator, size: int = 64) -> np.ndarray:
    """Side faces of boxes and objects: the colour with mild noise."""
    grain = cv2.GaussianBlur(rng.normal(0.0, 1.0, (size, size)).astype(np.float32), (0, 0), 2.0)
    img = np.broadcast_to(np.asarray(color_rgb, np.float32), (size, size, 3)) * (1.0 + 0.15 * grain)[..., None]
    return _to_u8(img)


def occluder_texture(kind: str, length_m: float, width_m: float, rng: np.random.Generator, color_rgb=None) -> np.ndarray:
    """A flat occluder lying on the pad (cloth, a wooden plank, a mat of leaves)."""
    if kind not in OCCLUDER_KINDS:
        raise ValueError(f"unknown occluder kind {kind!r}; choose from {', '.join(OCCLUDER_KINDS)}")
    rows, cols = _pad_canvas(length_m, width_m, 200.0, 512)
    grain = rng.normal(0.0, 1.0, (rows, cols)).astype(np.float32)
    if kind == "cloth":
        base = np.asarray(color_rgb or (0.55, 0.10, 0.10), np.float32)
        folds = cv2.GaussianBlur(grain, (0, 0), 6.0)
        img = np.broadcast_to(base, (rows, cols, 3)) * (1.0 + 2.0 * folds)[..., None]
    elif kind == "plank":
        base = np.asarray(color_rgb or (0.50, 0.34, 0.18), np.float32)
        streak = cv2.GaussianBlur(grain, (1, 0), sigmaX=0.5, sigmaY=12.0)
        img = np.broadcast_to(base, (rows, cols, 3)) * (1.0 + 0.9 * streak)[..., None]
    else:  # leaves
        img = np.broadcast_to(np.asarray(color_rgb or (0.35, 0.28, 0.10), np.float32), (rows, cols, 3)).copy()
        n = rows * cols // 60
        for x, y, r, s in zip(
            rng.integers(0, cols, n), rng.integers(0, rows, n), rng.integers(2, 7, n), rng.uniform(0.6, 1.5, n)
        ):
            c = tuple(float(v) for v in np.array([0.40, 0.33, 0.10]) * s)
            cv2.ellipse(img, (int(x), int(y)), (int(r), int(r) // 2 + 1), float(rng.uniform(0, 180)), 0, 360, c, -1)
    return _to_u8(img)
