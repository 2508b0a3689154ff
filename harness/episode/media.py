"""Pictures of one episode: a video of the camera frames with overlays and a
trajectory plot over the pad.

Overlays (pixels, image frame): truth pad outline green, detection red,
estimate (centre and a box of the estimated W x H turned by theta) yellow.
The trajectory plot shows the north/east track (m, world NED) over the pad
outline and the altitude (m) against time (s).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np


def overlay(image: np.ndarray, det, truth, est) -> np.ndarray:
    """An RGB frame with truth (green), detection (red) and estimate (yellow) drawn."""
    img = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    if truth is not None and np.all(np.isfinite(truth.corners_px)):
        cv2.polylines(img, [np.round(truth.corners_px).astype(np.int32)], True, (0, 200, 0), 1, cv2.LINE_AA)
    if det is not None:
        cv2.polylines(img, [np.round(det.corners_px).astype(np.int32)], True, (0, 0, 255), 2, cv2.LINE_AA)
    if est is not None and est.valid:
        s = est.states
        box = cv2.boxPoints(((s.xc_px, s.yc_px), (s.w_px, s.h_px), math.degrees(s.theta_rad)))
        cv2.polylines(img, [np.round(box).astype(np.int32)], True, (0, 220, 255), 1, cv2.LINE_AA)
        cv2.drawMarker(img, (int(round(s.xc_px)), int(round(s.yc_px))), (0, 220, 255), cv2.MARKER_CROSS, 12, 1)
    h, w = img.shape[:2]
    cv2.drawMarker(img, (w // 2, h // 2), (255, 255, 255), cv2.MARKER_TILTED_CROSS, 8, 1)
    return img


def write_video(frames: list, path: Path, fps: float = 20.0) -> Path:
    """frames: (image RGB, detection, truth, estimate) tuples, as run_episode records them."""
    path = Path(path)
    h, w = frames[0][0].shape[:2]
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not vw.isOpened():
        raise RuntimeError(f"cannot open a video writer for {path}")
    try:
        for image, det, truth, est in frames:
            vw.write(overlay(image, det, truth, est))
    finally:
        vw.release()
    return path


def trajectory_plot(telemetry, row: dict, path: Path) -> Path:
    """North/east track over the pad outline, and altitude against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from harness.episode.spec import EpisodeSpec

    path = Path(path)
    fig, (ax, az) = plt.subplots(1, 2, figsize=(10, 4.2))
    ax.plot(telemetry["pos_e_m"], telemetry["pos_n_m"], lw=1.2, label="track")
    ax.plot(telemetry["pos_e_m"].iloc[-1], telemetry["pos_n_m"].iloc[-1], "rx", ms=9, label="end")
    try:
        from harness.episode.loop import episode_scene

        _, scene = episode_scene(EpisodeSpec.from_json(row["spec_json"]))
        c = np.asarray(scene.pad_corners_ned_m)
        ax.fill(c[:, 1], c[:, 0], fc="0.85", ec="k", lw=1, label="pad")
    except Exception as e:  # the plot still shows the track without the outline
        ax.set_title(f"(pad outline unavailable: {type(e).__name__})", fontsize=8)
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    az.plot(telemetry["t_s"], telemetry["alt_m"], lw=1.2)
    az.set_xlabel("time (s)")
    az.set_ylabel("altitude of CG (m)")
    fig.suptitle(f"{row.get('episode_id')} {row.get('site')} {row.get('detector')}/{row.get('controller')}: "
                 f"{row.get('outcome')} {row.get('reason') or ''}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
