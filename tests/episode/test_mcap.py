"""An episode as MCAP with Foxglove's schemas (harness.episode.mcap_log), read back with the mcap
reader and each message decoded from the protobuf schema stored in the file, as Foxglove decodes it:
the channels, the camera frames and their calibration, the outlines drawn on them, the transforms,
the vehicle's pose against its telemetry, the pad and an obstacle in the scene."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

from harness.cli import main
from harness.dynamics.obstacles import ObstaclePlacement
from harness.episode.loop import run_episode
from harness.episode.mcap_log import write_mcap
from harness.episode.spec import EpisodeSpec

CHANNELS = {
    "/camera/image": "foxglove.CompressedImage", "/camera/calibration": "foxglove.CameraCalibration",
    "/camera/annotations": "foxglove.ImageAnnotations", "/tf": "foxglove.FrameTransforms",
    "/vehicle/pose": "foxglove.PoseInFrame", "/vehicle/pose_estimate": "foxglove.PoseInFrame",
    "/scene": "foxglove.SceneUpdate", "/harness/telemetry": "harness.Telemetry",
}


def _decoded(path) -> dict[str, list]:
    """topic -> [(log time ns, message)], protobuf messages built from the file's own schemas."""
    out: dict[str, list] = {}
    classes: dict[int, type] = {}
    with open(path, "rb") as f:
        for schema, channel, msg in make_reader(f).iter_messages(log_time_order=True):
            if channel.message_encoding == "json":
                value = json.loads(msg.data)
            else:
                if schema.id not in classes:
                    pool = descriptor_pool.DescriptorPool()
                    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                        pool.Add(fd)
                    classes[schema.id] = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
                value = classes[schema.id].FromString(msg.data)
            out.setdefault(channel.topic, []).append((msg.log_time, value))
    return out


@pytest.fixture(scope="module")
def episode():
    """A short recorded episode at L3 with a pole 1 m off the pad's edge (4 s of flight: 80 frames)."""
    spec = EpisodeSpec(site="L3", detector="oracle", root_seed=3, timeout_s=4.0,
                       obstacle=ObstaclePlacement(kind="pole", distance_m=1.0, bearing_deg=0.0, height_m=3.0))
    return run_episode(spec, record_frames=True)


def test_an_episode_reads_back_with_foxglove_s_channels(episode, tmp_path):
    path = write_mcap(episode.telemetry, episode.frames, episode.scene, episode.camera, tmp_path / "ep.mcap")
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()} == CHANNELS
    got = _decoded(path)
    tel = episode.telemetry
    n = len(tel)
    assert len(episode.frames) == n > 60
    assert [len(got[t]) for t in ("/camera/image", "/camera/calibration", "/camera/annotations")] == [n] * 3
    assert len(got["/harness/telemetry"]) == len(got["/vehicle/pose"]) == n and len(got["/scene"]) == 1
    times = [t for t, _ in got["/harness/telemetry"]]
    assert times == [round(t * 1e9) for t in tel["t_s"]]  # simulated time, ns

    # the frames: JPEG of the rendered image, its calibration the camera's K
    first_t, img = got["/camera/image"][0]
    decoded = cv2.imdecode(np.frombuffer(img.data, np.uint8), cv2.IMREAD_COLOR)
    assert img.format == "jpeg" and img.frame_id == "camera" and decoded.shape == (480, 640, 3)
    rgb = episode.frames[0][0]
    assert np.abs(decoded[..., ::-1].astype(int) - rgb).mean() < 4.0  # JPEG of the same image
    cal = got["/camera/calibration"][0][1]
    assert (cal.width, cal.height) == (640, 480) and list(cal.K) == pytest.approx(np.ravel(episode.camera.K))

    # the outlines: the truth's corners, half a pixel on (Foxglove's origin is the pixel's corner)
    ann = got["/camera/annotations"][-1][1]
    truth = episode.frames[-1][2]
    pts = np.array([[p.x, p.y] for p in ann.points[0].points])
    assert pts == pytest.approx(np.asarray(truth.corners_px) + 0.5)
    assert len(ann.points) == 3  # truth, detection and estimate at the end of an oracle approach

    # the vehicle's pose is the telemetry's truth, in NED
    k = n // 2
    pose = got["/vehicle/pose"][k][1].pose.position
    row = tel.iloc[k]
    assert (pose.x, pose.y, pose.z) == pytest.approx((row.pos_n_m, row.pos_e_m, -row.alt_m))
    tfs = {(tf.parent_frame_id, tf.child_frame_id) for _, m in got["/tf"] for tf in m.transforms}
    assert tfs == {("map", "ned"), ("base_link", "camera"), ("ned", "base_link"), ("ned", "pad")}
    telemetry = got["/harness/telemetry"][k][1]
    assert telemetry["alt_m"] == pytest.approx(row.alt_m) and set(telemetry) == set(tel.columns)

    # the scene: the pad and the pole, its solid as a cylinder of its size
    entities = {e.id: e for e in got["/scene"][0][1].entities}
    assert set(entities) == {"pad", "pole0"}
    (solid,) = [s for o in episode.scene.obstacles for s in o.solids]
    (cyl,) = entities["pole0"].cylinders
    assert cyl.size.x == pytest.approx(2 * solid.radius_m) and cyl.size.z == pytest.approx(solid.top_m - solid.base_m)
    assert entities["pad"].cubes[0].size.x == pytest.approx(episode.scene.pad_size_m[0])


def test_harness_run_writes_an_mcap_and_refuses_a_path_it_cannot_write(tmp_path):
    spec = tmp_path / "short.toml"
    spec.write_text('[episode]\nsite = "L3"\ndetector = "oracle"\ntimeout_s = 2.0\n')
    assert main(["run", str(spec), "--mcap", "/proc/no-such-folder/ep.mcap"]) == 2  # before anything flies
    path = tmp_path / "ep.mcap"
    assert main(["run", str(spec), "--mcap", str(path)]) == 0
    with open(path, "rb") as f:
        assert make_reader(f).get_summary().statistics.channel_message_counts
