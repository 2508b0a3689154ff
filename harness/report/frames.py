"""Camera frames of failed episodes, re-rendered from their stored telemetry.

An episode's scene is rebuilt exactly as the episode built it (same site,
illumination, occlusion, pad scale and the episode's own "texture" stream) and
rendered from the vehicle pose recorded in the telemetry at a few instants up
to the failure. Drawn over each frame (pixels, image frame): the true pad
outline (green, from the re-rendered truth), the detector's box (red) and the
estimator's box (yellow) as the telemetry recorded them (centre, W x H, theta).
No episode is re-flown: a strip costs a scene build and a few renders.
"""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pandas as pd

from harness.episode.spec import EpisodeSpec
from harness.seeding import Streams, episode_seed
from harness.types import VehicleState

POSE_COLUMNS = ("t_s", "pos_n_m", "pos_e_m", "alt_m", "vel_n_mps", "vel_e_mps", "vel_d_mps",
                "roll_rad", "pitch_rad", "yaw_rad")


def _box(img, prefix: str, r: pd.Series, color) -> None:
    vals = [r.get(f"{prefix}{k}", math.nan) for k in ("xc_px", "yc_px", "w_px", "h_px", "theta_rad")]
    if not all(np.isfinite(vals)):
        return
    xc, yc, w, h, th = vals
    pts = cv2.boxPoints(((xc, yc), (w, h), math.degrees(th)))
    cv2.polylines(img, [np.round(pts).astype(np.int32)], True, color, 2, cv2.LINE_AA)


def frame_strip(spec: EpisodeSpec, telemetry: pd.DataFrame, n_frames: int = 4, width_px: int = 320) -> bytes | None:
    """A JPEG strip of ``n_frames`` frames spread over the episode, the last at its end;
    None when the telemetry lacks the vehicle pose."""
    if telemetry is None or len(telemetry) == 0 or any(c not in telemetry for c in POSE_COLUMNS):
        return None
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    from harness.camera.renderer import get_renderer
    from harness.episode.loop import episode_scene

    streams = Streams(episode_seed(spec.root_seed, spec.index))
    _, scene = episode_scene(spec, streams)
    renderer = get_renderer(backend=spec.gl)
    picks = np.unique(np.linspace(0, len(telemetry) - 1, n_frames).round().astype(int))
    tiles = []
    for i in picks:
        r = telemetry.iloc[int(i)]
        state = VehicleState(
            t_s=float(r["t_s"]),
            pos_ned_m=np.array([r["pos_n_m"], r["pos_e_m"], -r["alt_m"]], float),
            vel_ned_mps=np.array([r["vel_n_mps"], r["vel_e_mps"], r["vel_d_mps"]], float),
            euler_rad=np.array([r["roll_rad"], r["pitch_rad"], r["yaw_rad"]], float),
            rates_frd_rps=np.zeros(3),
        )
        frame = renderer.render(scene, state)
        img = cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR)
        c = frame.truth.corners_px
        if np.all(np.isfinite(c)):
            cv2.polylines(img, [np.round(c).astype(np.int32)], True, (0, 200, 0), 2, cv2.LINE_AA)
        _box(img, "det_", r, (0, 0, 255))
        _box(img, "est_", r, (0, 220, 255))
        h, w = img.shape[:2]
        img = cv2.resize(img, (width_px, round(h * width_px / w)), interpolation=cv2.INTER_AREA)
        label = f"t={state.t_s:.1f}s alt={state.alt_m:.1f}m"
        cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(img)
    ok, buf = cv2.imencode(".jpg", np.hstack(tiles), [cv2.IMWRITE_JPEG_QUALITY, 85])
    return buf.tobytes() if ok else None
