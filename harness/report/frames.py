"""Camera frames of failed episodes, re-rendered from their stored telemetry.

An episode's scene is rebuilt exactly as the episode built it (same site,
illumination, occlusion, pad scale and the episode's own "texture" stream) and
rendered from the vehicle pose recorded in the telemetry at a few instants up
to the failure. Drawn over each frame by the episode's one overlay drawer
(harness.episode.media.overlay): the true pad outline (from the re-rendered
truth), the detector's box and the estimator's box as the telemetry recorded
them (their image states: centre, W x H, theta).
No episode is re-flown: a strip costs a scene build and a few renders.
"""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pandas as pd

from harness.episode.media import overlay
from harness.episode.spec import EpisodeSpec
from harness.seeding import Streams, episode_seed
from harness.types import ImageStates, VehicleState

POSE_COLUMNS = ("t_s", "pos_n_m", "pos_e_m", "alt_m", "vel_n_mps", "vel_e_mps", "vel_d_mps",
                "roll_rad", "pitch_rad", "yaw_rad")


def _logged_states(r: pd.Series, prefix: str) -> ImageStates | None:
    """The image states telemetry logged under ``prefix`` (det_, est_), or None where it logged none."""
    vals = [r.get(f"{prefix}{k}", math.nan) for k in ("xc_px", "yc_px", "theta_rad", "w_px", "h_px")]
    return ImageStates(*(float(v) for v in vals)) if all(np.isfinite(vals)) else None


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
        img = overlay(frame.image, frame.truth, _logged_states(r, "det_"), _logged_states(r, "est_"),
                      label=f"t={state.t_s:.1f}s alt={state.alt_m:.1f}m", width_px=width_px)
        tiles.append(img)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(np.hstack(tiles), cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 85])
    return buf.tobytes() if ok else None
