"""Pictures of one episode: the one overlay drawer, a video of the camera
frames with overlays, and a trajectory plot over the pad.

``overlay`` is the only drawer of what the camera saw: the episode video
(``write_video``), the report's frame strips of failed episodes
(harness.report.frames) and ``harness scenes render`` (harness.camera.cli) all
draw with it, so a colour means the same in each. Overlays (pixels, image
frame, RGB colours below): the true pad outline green, its corner 0
(front-left) marked, and with ``truth_details`` its clipped box cyan and its
in-frame and visible fractions in the label; the detection red (its corners,
or the box its image states describe); the estimate yellow (a box of the
estimated W x H turned by theta, and a cross at its centre); the image centre
(the optical axis) a white tilted cross.

The trajectory plot shows the north/east track (m, world NED) over the pad
outline and the altitude (m) against time (s).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from harness.types import Detection, Estimate, FrameTruth, ImageStates

TRUTH_RGB = (0, 200, 0)
TRUTH_BOX_RGB = (0, 255, 255)
DETECTION_RGB = (255, 0, 0)
ESTIMATE_RGB = (255, 220, 0)
CENTRE_RGB = (255, 255, 255)
_SHIFT = 2  # bits of sub-pixel precision of the drawn outlines
_FAR_PX = 1e8  # corners beyond this (a pad projected near the horizon) are not drawn


def _outline(img: np.ndarray, corners_px, rgb, thickness: int) -> None:
    pts = np.asarray(corners_px, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)) or np.abs(pts).max() > _FAR_PX:
        return
    fixed = np.round(pts * (1 << _SHIFT)).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(img, [fixed], True, rgb, thickness, cv2.LINE_AA, shift=_SHIFT)


def states_corners(s: ImageStates) -> np.ndarray | None:
    """The corners of the box image states describe (centre, W x H turned by theta); None if not finite."""
    vals = (s.xc_px, s.yc_px, s.w_px, s.h_px, s.theta_rad)
    if not all(math.isfinite(v) for v in vals):
        return None
    return cv2.boxPoints(((s.xc_px, s.yc_px), (s.w_px, s.h_px), math.degrees(s.theta_rad)))


def _scaled(s: ImageStates, k: float) -> ImageStates:
    return ImageStates(s.xc_px * k, s.yc_px * k, s.theta_rad, s.w_px * k, s.h_px * k)


def _label(img: np.ndarray, text: str) -> None:
    """White text outlined in black at the top left. The outline is the text
    drawn one pixel off in each direction, not a thicker stroke: OpenCV
    advances thicker Hershey glyphs further, so a thick outline drifts from
    the text along the line."""
    for dx, dy in ((-1, -1), (1, -1), (-1, 1), (1, 1), (0, 0)):
        rgb = (255, 255, 255) if dx == dy == 0 else (0, 0, 0)
        cv2.putText(img, text, (6 + dx, 18 + dy), cv2.FONT_HERSHEY_SIMPLEX, 0.5, rgb, 1, cv2.LINE_AA)


def overlay(image: np.ndarray, truth: FrameTruth | None = None, detection: Detection | ImageStates | None = None,
            estimate: Estimate | ImageStates | None = None, *, label: str = "", truth_details: bool = False,
            width_px: int | None = None) -> np.ndarray:
    """A copy of ``image`` (H x W x 3 uint8 RGB) with the overlays drawn (see the module docstring).

    detection: a Detection (its corners are drawn) or the ImageStates of one
    (telemetry keeps the states, not the corners). estimate: an Estimate (an
    invalid one draws nothing) or its ImageStates. width_px: resize the image
    to this width first (the overlays are drawn at the new size, so lines and
    text stay sharp in a thumbnail).
    """
    img = np.ascontiguousarray(image).copy()
    k = 1.0
    if width_px is not None and width_px != img.shape[1]:
        k = width_px / img.shape[1]
        img = cv2.resize(img, (width_px, round(img.shape[0] * k)), interpolation=cv2.INTER_AREA)
    text = label
    if truth is not None:
        c = np.asarray(truth.corners_px, dtype=float) * k
        _outline(img, c, TRUTH_RGB, 1)
        if truth_details:
            if np.all(np.isfinite(c[0])) and np.abs(c[0]).max() < _FAR_PX:
                cv2.circle(img, tuple(int(v) for v in np.round(c[0])), 4, TRUTH_RGB, -1, cv2.LINE_AA)
            if truth.bbox_clipped_xyxy is not None:
                x0, y0, x1, y1 = (float(v) * k for v in truth.bbox_clipped_xyxy)
                _outline(img, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)], TRUTH_BOX_RGB, 1)
            text = f"{label} in frame {truth.in_frame_fraction:.2f} visible {truth.visible_fraction:.2f}".strip()
    if isinstance(detection, ImageStates):
        _outline(img, states_corners(_scaled(detection, k)), DETECTION_RGB, 2)
    elif detection is not None:
        _outline(img, np.asarray(detection.corners_px, dtype=float) * k, DETECTION_RGB, 2)
    if isinstance(estimate, Estimate):
        estimate = estimate.states if estimate.valid else None
    if estimate is not None:
        s = _scaled(estimate, k)
        box = states_corners(s)
        if box is not None and max(abs(s.xc_px), abs(s.yc_px)) < _FAR_PX:
            _outline(img, box, ESTIMATE_RGB, 1)
            cv2.drawMarker(img, (int(round(s.xc_px)), int(round(s.yc_px))), ESTIMATE_RGB, cv2.MARKER_CROSS, 12, 1)
    h, w = img.shape[:2]
    cv2.drawMarker(img, (w // 2, h // 2), CENTRE_RGB, cv2.MARKER_TILTED_CROSS, 8, 1)
    if text:
        _label(img, text)
    return img


def write_video(frames: list, path: Path, fps: float = 20.0) -> Path:
    """frames: (image RGB, detection, truth, estimate, time s) tuples, as run_episode records them."""
    path = Path(path)
    h, w = frames[0][0].shape[:2]
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not vw.isOpened():
        raise RuntimeError(f"cannot open a video writer for {path}")
    try:
        for image, det, truth, est, _ in frames:
            vw.write(cv2.cvtColor(overlay(image, truth, det, est), cv2.COLOR_RGB2BGR))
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
