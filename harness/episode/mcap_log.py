"""An episode as an MCAP file with Foxglove's schemas, to open in Foxglove as
a recorded robot log is opened: the camera with what was detected drawn on
it, the vehicle, its camera, the pad and any obstacles in 3D, and every
telemetry column to plot.

Channels (written through foxglove-sdk, Foxglove's own protobuf schemas):

- ``/camera/image`` (foxglove.CompressedImage, JPEG) and
  ``/camera/calibration`` (foxglove.CameraCalibration: K, OpenCV's
  plumb_bob distortion k1 k2 0 0 0), frame ``camera``, one per recorded
  frame (the replay's, 20 Hz);
- ``/camera/annotations`` (foxglove.ImageAnnotations): the pad's true
  outline (green), the detector's box (red, where it ran and found one) and
  the stack's filtered box (blue), as the replay video draws them;
- ``/tf`` (foxglove.FrameTransforms): ``map`` (east, north, up: the 3D
  panel's convention) to ``ned`` (the harness's world: north, east, down
  from the site's centre), ``ned`` to ``base_link`` (the true pose, body
  FRD), ``base_link`` to ``camera`` (the mount: OpenCV axes) and ``ned`` to
  ``pad`` (the pad's centre and yaw, moving with its carrier);
- ``/vehicle/pose`` and ``/vehicle/pose_estimate`` (foxglove.PoseInFrame
  in ``ned``): the truth and the navigation's estimate;
- ``/scene`` (foxglove.SceneUpdate): the pad as a thin box locked to
  ``pad``, each obstacle as its solids (cylinders, boxes, balls) in ``ned``;
- ``/harness/telemetry`` (JSON): every telemetry column of the step
  (harness.episode.telemetry, names with their units).

Times: simulated time since the episode's start, as nanoseconds, both as
each message's log time and its header stamp (Foxglove shows them as a date
in January 1970); the ULog writer uses the same clock (harness.episode.ulog).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from harness import frames as fr
from harness.episode.media import states_corners
from harness.types import CameraModel

#: R_map_ned: the NED axes in ENU (map) coordinates, columns north, east, down
_R_MAP_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: chosen here: JPEG quality of the recorded frames (the video's look, a tenth of PNG's size)
JPEG_QUALITY = 90
#: chosen here: the pad's drawn thickness, m (its top face is what the truth uses)
PAD_DRAWN_THICKNESS_M = 0.02
_GREEN, _RED, _BLUE = (0.1, 0.9, 0.2), (0.95, 0.15, 0.1), (0.2, 0.5, 1.0)


def _ns(t_s: float) -> int:
    return int(round(float(t_s) * 1e9))


def _stamp(t_s: float):
    from foxglove.messages import Timestamp

    ns = _ns(t_s)
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _quat(R: np.ndarray):
    from foxglove.messages import Quaternion
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(R, float)).as_quat()
    return Quaternion(x=float(x), y=float(y), z=float(z), w=float(w))


def _vec(v):
    from foxglove.messages import Vector3

    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _pose(pos, R):
    from foxglove.messages import Pose

    return Pose(position=_vec(pos), orientation=_quat(R))


def _transform(t_s: float, parent: str, child: str, pos, R):
    from foxglove.messages import FrameTransform

    return FrameTransform(timestamp=_stamp(t_s), parent_frame_id=parent, child_frame_id=child,
                          translation=_vec(pos), rotation=_quat(R))


def _color(rgb, a: float = 1.0):
    from foxglove.messages import Color

    return Color(r=rgb[0], g=rgb[1], b=rgb[2], a=a)


def telemetry_json_schema() -> dict:
    """The JSON schema of ``/harness/telemetry``: one property per telemetry column, its unit and meaning as
    its description (harness.episode.telemetry.SCHEMA); NaN is written as null."""
    from harness.episode.telemetry import SCHEMA

    kinds = {"float64": ["number", "null"], "bool": "boolean", "int64": "integer", "str": "string"}
    return {"title": "harness.Telemetry", "type": "object",
            "properties": {c.name: {"type": kinds[c.dtype], "description": f"{c.doc} ({c.unit})" if c.unit
                                    else c.doc} for c in SCHEMA}}


class _Channels:
    """The file's channels, on a context of their own (so that nothing else logged in the process lands
    in the file, and two files can be written one after another)."""

    def __init__(self, path: Path):
        import foxglove
        from foxglove import channels as ch

        self.ctx = foxglove.Context()
        self.writer = foxglove.open_mcap(path, allow_overwrite=True, context=self.ctx)
        c = self.ctx
        self.image = ch.CompressedImageChannel("/camera/image", context=c)
        self.calibration = ch.CameraCalibrationChannel("/camera/calibration", context=c)
        self.annotations = ch.ImageAnnotationsChannel("/camera/annotations", context=c)
        self.tf = ch.FrameTransformsChannel("/tf", context=c)
        self.pose = ch.PoseInFrameChannel("/vehicle/pose", context=c)
        self.pose_estimate = ch.PoseInFrameChannel("/vehicle/pose_estimate", context=c)
        self.scene = ch.SceneUpdateChannel("/scene", context=c)
        self.telemetry = foxglove.Channel("/harness/telemetry", schema=telemetry_json_schema(), context=c)

    def close(self) -> None:
        self.writer.close()


def _calibration(t_s: float, camera: CameraModel):
    from foxglove.messages import CameraCalibration

    K = np.asarray(camera.K, float)
    k1, k2 = (float(k) for k in (camera.dist_k or (0.0, 0.0)))
    P = np.hstack([K, np.zeros((3, 1))])
    return CameraCalibration(timestamp=_stamp(t_s), frame_id="camera", width=int(camera.width_px),
                             height=int(camera.height_px), distortion_model="plumb_bob", D=[k1, k2, 0.0, 0.0, 0.0],
                             K=K.ravel().tolist(), R=np.eye(3).ravel().tolist(), P=P.ravel().tolist())


def _outline(t_s: float, corners_px, rgb, thickness: float):
    """A closed outline of image corners (px, the harness's pixel centres at integers; Foxglove's origin is
    the top-left pixel's corner, half a pixel off); None where the corners are not all finite."""
    from foxglove.messages import Point2, PointsAnnotation, PointsAnnotationType

    pts = np.asarray(corners_px, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.isfinite(pts).all():
        return None
    return PointsAnnotation(timestamp=_stamp(t_s), type=PointsAnnotationType.LineLoop,
                            points=[Point2(x=float(x) + 0.5, y=float(y) + 0.5) for x, y in pts],
                            outline_color=_color(rgb), thickness=thickness)


def _annotations(t_s: float, truth, det, est):
    """The truth's outline, the detection's corners and the estimate's box (where each is)."""
    from foxglove.messages import ImageAnnotations

    outlines = [_outline(t_s, truth.corners_px, _GREEN, 1.0) if truth is not None else None,
                _outline(t_s, det.corners_px, _RED, 2.0) if det is not None else None]
    if est is not None and est.valid:
        box = states_corners(est.states)
        outlines.append(None if box is None else _outline(t_s, box, _BLUE, 1.0))
    return ImageAnnotations(points=[o for o in outlines if o is not None])


def _solid_primitives(solid, pose_of):
    """(kind, primitive) of one obstacle solid (harness.dynamics.obstacles) in ``ned``."""
    from foxglove.messages import CubePrimitive, CylinderPrimitive, SpherePrimitive

    grey = _color((0.55, 0.5, 0.45))
    name = type(solid).__name__
    if name == "Cylinder":
        h = solid.top_m - solid.base_m
        centre = (solid.centre_ne[0], solid.centre_ne[1], -(solid.base_m + 0.5 * h))
        return "cylinders", CylinderPrimitive(pose=pose_of(centre, 0.0), size=_vec((2 * solid.radius_m,) * 2 + (h,)),
                                              bottom_scale=1.0, top_scale=1.0, color=grey)
    if name == "Block":
        h = solid.top_m - solid.base_m
        centre = (solid.centre_ne[0], solid.centre_ne[1], -(solid.base_m + 0.5 * h))
        return "cubes", CubePrimitive(pose=pose_of(centre, solid.yaw_rad),
                                      size=_vec((solid.length_m, solid.width_m, h)), color=grey)
    centre = (solid.centre_ne[0], solid.centre_ne[1], -solid.centre_height_m)
    return "spheres", SpherePrimitive(pose=pose_of(centre, 0.0), size=_vec((2 * solid.radius_m,) * 3),
                                      color=_color((0.2, 0.55, 0.25)))


def _scene_update(scene):
    """The pad (locked to its frame, so it rides its carrier) and the obstacles."""
    from foxglove.messages import CubePrimitive, SceneEntity, SceneUpdate

    def pose_of(centre, yaw):
        return _pose(centre, fr.R_WB_from_euler(0.0, 0.0, yaw))

    length, width = scene.pad_size_m
    pad = SceneEntity(timestamp=_stamp(0.0), frame_id="pad", id="pad", frame_locked=True,
                      cubes=[CubePrimitive(pose=pose_of((0.0, 0.0, 0.5 * PAD_DRAWN_THICKNESS_M), 0.0),
                                           size=_vec((length, width, PAD_DRAWN_THICKNESS_M)),
                                           color=_color((0.95, 0.95, 0.95)))])
    entities = [pad]
    for ob in scene.obstacles or ():
        prims: dict[str, list] = {}
        for solid in ob.solids:
            kind, prim = _solid_primitives(solid, pose_of)
            prims.setdefault(kind, []).append(prim)
        entities.append(SceneEntity(timestamp=_stamp(0.0), frame_id="ned", id=ob.name, metadata=[],
                                    **prims))
    return SceneUpdate(entities=entities)


def _step_messages(out: _Channels, step: pd.Series, scene) -> None:
    from foxglove.messages import FrameTransforms, PoseInFrame

    t = float(step["t_s"])
    ns = _ns(t)
    pos = np.array([step["pos_n_m"], step["pos_e_m"], -step["alt_m"]], float)
    R_WB = fr.R_WB_from_euler(float(step["roll_rad"]), float(step["pitch_rad"]), float(step["yaw_rad"]))
    centre, _, pad_yaw, _ = scene.pad_at(t)
    tfs = [_transform(t, "ned", "base_link", pos, R_WB),
           _transform(t, "ned", "pad", centre, fr.R_WB_from_euler(0.0, 0.0, pad_yaw))]
    out.tf.log(FrameTransforms(transforms=tfs), log_time=ns)
    out.pose.log(PoseInFrame(timestamp=_stamp(t), frame_id="ned", pose=_pose(pos, R_WB)), log_time=ns)
    nav = np.array([step["nav_pos_n_m"], step["nav_pos_e_m"], -step["nav_alt_m"]], float)
    if np.isfinite(nav).all():
        R_nav = fr.R_WB_from_euler(float(step["nav_roll_rad"]), float(step["nav_pitch_rad"]),
                                   float(step["nav_yaw_rad"]))
        out.pose_estimate.log(PoseInFrame(timestamp=_stamp(t), frame_id="ned", pose=_pose(nav, R_nav)),
                              log_time=ns)
    out.telemetry.log({k: _json(v) for k, v in step.items()}, log_time=ns)


def _json(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


def _frame_messages(out: _Channels, frame: tuple, camera: CameraModel) -> None:
    from foxglove.messages import CompressedImage

    image, det, truth, est, t_s = frame
    ns = _ns(t_s)
    ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise RuntimeError("OpenCV could not encode a frame as JPEG")
    out.image.log(CompressedImage(timestamp=_stamp(t_s), frame_id="camera", data=jpeg.tobytes(), format="jpeg"),
                  log_time=ns)
    out.calibration.log(_calibration(t_s, camera), log_time=ns)
    out.annotations.log(_annotations(t_s, truth, det, est), log_time=ns)


def write_mcap(telemetry: pd.DataFrame, frames: list, scene, camera: CameraModel, path: str | Path) -> Path:
    """Write an episode (its telemetry, the recorded frames as ``run_episode(record_frames=True)`` gives
    them, the scene it flew over and its camera) to ``path`` as MCAP, in time order; returns it."""
    from foxglove.messages import FrameTransforms

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = _Channels(path)
    try:
        t0 = float(telemetry["t_s"].iloc[0]) if len(telemetry) else 0.0
        static = [_transform(t0, "map", "ned", (0.0, 0.0, 0.0), _R_MAP_NED),
                  _transform(t0, "base_link", "camera", camera.t_BC_m, camera.R_BC)]
        out.tf.log(FrameTransforms(transforms=static), log_time=_ns(t0))
        out.scene.log(_scene_update(scene), log_time=_ns(t0))
        pending = sorted(frames, key=lambda f: f[4])[::-1]  # in time order, interleaved with the steps
        for _, step in telemetry.iterrows():
            _step_messages(out, step, scene)
            while pending and pending[-1][4] <= float(step["t_s"]) + 1e-9:
                _frame_messages(out, pending.pop(), camera)
        for frame in pending[::-1]:
            _frame_messages(out, frame, camera)
    finally:
        out.close()
    return path
