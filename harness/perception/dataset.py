"""Rendered detector datasets: the stage-1 dataset on disk, and the in-memory
stage-2 and held-out sets of one site.

Stage-1 on-disk format (``harness dataset --out DIR``), COCO-style::

    DIR/images/000123.png        640x480 RGB renders (8-bit PNG)
    DIR/annotations.json         {"info": {...spec, seed, counts...},
                                  "categories": [{"id": 1, "name": "pad"}],
                                  "images": [{"id", "file_name", "width", "height", "split",
                                              "site", "ground", "pad_kind", "illumination",
                                              "occlusion", "pad_scale", "scene", "pos_ned_m",
                                              "euler_rad", "alt_m", "truth": {...}}],
                                  "annotations": [{"id", "image_id", "category_id": 1,
                                                   "bbox": [x, y, w, h], "area", "iscrowd": 0,
                                                   "target": bool}]}

``truth`` holds the target pad's FrameTruth (corners_px, bbox_xyxy,
bbox_clipped_xyxy, in_frame_fraction, visible_fraction); ``annotations`` hold
one box per pad in view, clipped to the image: the target and any look-alike
pads (``target: false``), since a generic landing-site detector should see
both. ``split`` is train / val / test (70:20:10, the paper's), assigned per
scene so that views of one scene never straddle two splits. Pixels: image
frame, x right, y down, pixel centres at integers; boxes (x0, y0, x1, y1) in
code, COCO (x, y, w, h) in the JSON.

Poses: altitude uniform in [alt_min_m, alt_max_m]; roll and pitch normal with
std tilt_std_deg (clipped at 2 std); yaw uniform; the horizontal position is
chosen so the pad lands at a uniformly drawn image point (or, for the
``negative_share`` of views, out of view).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from harness import __version__
from harness.config import spec_field, to_dict
from harness.errors import HarnessError
from harness.frames import camera_pose_world, project_world
from harness.perception.baselines import clipped_box
from harness.perception.preprocess import clahe_gray
from harness.seeding import Streams
from harness.types import CameraModel, FrameTruth, VehicleState

SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class DatasetSpec:
    """What the stage-1 dataset covers (see the module docstring)."""

    images: int = spec_field(900, lo=10, hi=100000)
    seed: int = spec_field(0, lo=0)
    sites: tuple[str, ...] = ()  # empty: every site in scenes/
    views_per_scene: int = spec_field(5, lo=1, hi=100)
    alt_min_m: float = spec_field(1.0, lo=0.3, hi=100.0)
    alt_max_m: float = spec_field(12.0, lo=0.3, hi=100.0)
    tilt_std_deg: float = spec_field(7.0, lo=0.0, hi=45.0)
    illumination_min: float = spec_field(1.0, lo=1.0, hi=10.0)
    illumination_max: float = spec_field(10.0, lo=1.0, hi=10.0)
    occlusion_share: float = spec_field(0.3, lo=0.0, hi=1.0, doc="share of scenes with an extra occluder")
    occlusion_max: float = spec_field(0.5, lo=0.0, hi=0.9)
    pad_scale_min: float = spec_field(0.6, lo=0.2, hi=5.0)
    pad_scale_max: float = spec_field(1.5, lo=0.2, hi=5.0)
    ground_swap_share: float = spec_field(0.5, lo=0.0, hi=1.0, doc="share of scenes on a random other ground")
    pad_swap_share: float = spec_field(0.3, lo=0.0, hi=1.0, doc="share of scenes with a random other pad kind")
    negative_share: float = spec_field(0.05, lo=0.0, hi=0.5, doc="share of views with the pad out of view")
    split: tuple[float, float, float] = (0.7, 0.2, 0.1)
    width_px: int = spec_field(640, lo=32, hi=4096)
    height_px: int = spec_field(480, lo=32, hi=4096)
    hfov_deg: float = spec_field(60.0, lo=10.0, hi=170.0)


def sample_pose(rng: np.random.Generator, camera: CameraModel, pad_center_ned_m: np.ndarray, alt_min_m: float,
                alt_max_m: float, tilt_std_deg: float, negative: bool = False, t_s: float = 0.0) -> VehicleState:
    """A vehicle pose that puts the pad centre at a random image point (level
    camera), then tilts it; ``negative`` puts the pad well out of view."""
    alt = rng.uniform(alt_min_m, alt_max_m)
    yaw = rng.uniform(-math.pi, math.pi)
    tilt = np.deg2rad(np.clip(rng.normal(0.0, tilt_std_deg, 2), -2 * tilt_std_deg, 2 * tilt_std_deg))
    K = camera.K
    if negative:
        u, v = rng.uniform(-1.5, 2.5) * camera.width_px, rng.choice([-1.2, 2.2]) * camera.height_px
    else:
        u = rng.uniform(0.1, 0.9) * camera.width_px
        v = rng.uniform(0.1, 0.9) * camera.height_px
    # image right = body right, image down = body back (harness.frames.R_BC_DOWN)
    fwd, right = -(v - K[1, 2]) / K[1, 1] * alt, (u - K[0, 2]) / K[0, 0] * alt
    c, s = math.cos(yaw), math.sin(yaw)
    off_n, off_e = c * fwd - s * right, s * fwd + c * right
    top = float(pad_center_ned_m[2])
    pos = np.array([pad_center_ned_m[0] - off_n, pad_center_ned_m[1] - off_e, top - alt])
    return VehicleState(t_s, pos, np.zeros(3), np.array([tilt[0], tilt[1], yaw]), np.zeros(3))


def truth_record(t: FrameTruth) -> dict:
    return {
        "corners_px": np.round(t.corners_px, 3).tolist(),
        "bbox_xyxy": np.round(t.bbox_xyxy, 3).tolist(),
        "bbox_clipped_xyxy": None if t.bbox_clipped_xyxy is None else np.round(t.bbox_clipped_xyxy, 3).tolist(),
        "in_frame_fraction": round(float(t.in_frame_fraction), 5),
        "visible_fraction": round(float(t.visible_fraction), 5),
    }


def pad_boxes(scene, frame, min_share: float = 0.3) -> list[tuple[np.ndarray, bool]]:
    """Boxes of every pad in view: the target (from the frame's truth, when
    at least ``min_share`` of it is visible) and look-alike pads (when at
    least ``min_share`` of their box is inside the image)."""
    out = []
    t = frame.truth
    if t.bbox_clipped_xyxy is not None and t.visible_fraction >= min_share:
        out.append((np.asarray(t.bbox_clipped_xyxy, float), True))
    cam, s = frame.camera, frame.state
    R_WC, t_WC = camera_pose_world(s.pos_ned_m, s.euler_rad, cam.R_BC, cam.t_BC_m)
    for corners_w in getattr(scene, "distractor_pads_ned_m", []) or []:
        px = project_world(np.asarray(corners_w, float), cam.K, R_WC, t_WC)
        box = clipped_box(px, cam.width_px, cam.height_px)
        if box is None:
            continue
        whole = np.concatenate([px.min(0), px.max(0)])
        if (box[2] - box[0]) * (box[3] - box[1]) >= min_share * (whole[2] - whole[0]) * (whole[3] - whole[1]):
            out.append((box, False))
    return out


def _camera_libs():
    # imported here: harness.camera needs OpenGL, the rest of perception does not
    from harness.camera import renderer as rmod
    from harness.camera import scene as smod
    from harness.camera.textures import GROUND_KINDS, PAD_KINDS

    return rmod, smod, GROUND_KINDS, PAD_KINDS


# chosen here: the motion of a vehicle on a landing approach (a few tenths of
# a rad/s, under 1 m/s), for the motion blur of the training frames, and how
# far from settled the auto-exposure may be (+-0.7 stops: a frame after a
# change of brightness)
VIEW_RATE_STD_RPS, VIEW_SPEED_STD_MPS, VIEW_EXPOSURE_STOPS = 0.25, 0.7, 0.7


def render_view(renderer, scene, rng, camera, spec_like, negative=False, tries=30):
    """Render one view of ``scene`` with the pad visible (>= 0.3 of it) or,
    for ``negative``, wholly out of view, through the site's camera sensor
    (noise from ``rng``, motion blur from a random motion, the exposure a
    little off its settled value); returns the RenderedFrame."""
    from harness.camera.sensor import Sensor

    for _ in range(tries):
        st = sample_pose(rng, camera, scene.pad_center_ned_m, spec_like.alt_min_m, spec_like.alt_max_m,
                         spec_like.tilt_std_deg, negative)
        t = scene.truth(camera, st)
        if negative and t.in_frame_fraction == 0.0:
            break
        if not negative and t.bbox_clipped_xyxy is not None and t.visible_fraction >= 0.3:
            break
    st = dataclasses.replace(st, vel_ned_mps=rng.normal(0.0, VIEW_SPEED_STD_MPS, 3),
                             rates_frd_rps=rng.normal(0.0, VIEW_RATE_STD_RPS, 3))
    sensor = Sensor(scene.site.camera, rng)
    lux = float(scene.light.illuminance_lux)
    sensor.settle(lambda scale: renderer.render_rgba(scene, st, scale)[0], lux)
    sensor.product_ms *= 2.0 ** float(rng.uniform(-VIEW_EXPOSURE_STOPS, VIEW_EXPOSURE_STOPS))
    return renderer.render(scene, st, sensor)


def render_dataset(spec: DatasetSpec, out_dir: str | Path, progress: bool = True) -> dict:
    """Render the stage-1 dataset into ``out_dir``; returns the info block."""
    rmod, smod, grounds, pad_kinds = _camera_libs()
    from harness.camera.site import list_sites, load_site

    out = Path(out_dir)
    (out / "images").mkdir(parents=True, exist_ok=True)
    if spec.alt_max_m < spec.alt_min_m:
        raise HarnessError("dataset: alt_max_m < alt_min_m")
    if abs(sum(spec.split) - 1.0) > 1e-6:
        raise HarnessError(f"dataset: split {spec.split} does not sum to 1")
    names = list(spec.sites) or list_sites()
    sites = [load_site(n) for n in names]
    renderer = rmod.get_renderer(width_px=spec.width_px, height_px=spec.height_px, hfov_deg=spec.hfov_deg)
    camera = renderer.camera
    streams = Streams.from_seed(spec.seed)
    rng_scene, rng_pose, rng_split = streams.rng("scenario"), streams.rng("sensor"), streams.rng("estimator")
    n_scenes = math.ceil(spec.images / spec.views_per_scene)
    split_of = _scene_splits(spec, n_scenes, rng_split)
    images, anns = [], []
    bar = tqdm(total=spec.images, desc="render dataset", unit="img", disable=not progress)
    for k in range(n_scenes):
        v = _scene_variant(spec, sites[k % len(sites)], rng_scene, grounds, pad_kinds)
        scene = smod.build_scene(v.site, illumination=v.illumination, occlusion=v.occlusion, pad_scale=v.pad_scale,
                                 rng=np.random.default_rng(streams.child(f"scene{k}")))
        for _ in range(spec.views_per_scene):
            if len(images) >= spec.images:
                break
            neg = bool(rng_pose.random() < spec.negative_share)
            frame = render_view(renderer, scene, rng_pose, camera, spec, neg)
            img_id = len(images)
            fname = f"images/{img_id:06d}.png"
            cv2.imwrite(str(out / fname), cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR))
            images.append(_image_record(img_id, fname, camera, SPLITS[int(split_of[k])], names[k % len(sites)],
                                        k, v, frame))
            for box, is_target in pad_boxes(scene, frame):
                anns.append(_annotation(len(anns), img_id, box, is_target))
            bar.update(1)
    bar.close()
    counts = {s: sum(1 for im in images if im["split"] == s) for s in SPLITS}
    info = {"description": "harness stage-1 landing-pad dataset", "version": __version__, "seed": spec.seed,
            "spec": to_dict(spec), "sites": names, "counts": counts, "images": len(images),
            "annotations": len(anns)}
    doc = {"info": info, "categories": [{"id": 1, "name": "pad"}], "images": images, "annotations": anns}
    (out / "annotations.json").write_text(json.dumps(doc, indent=1))
    return info


def _scene_splits(spec: DatasetSpec, n_scenes: int, rng: np.random.Generator) -> np.ndarray:
    """The split index (0 train, 1 val, 2 test) of every scene: the shares of
    ``spec.split`` rounded to whole scenes, in a random order."""
    n_val, n_test = round(spec.split[1] * n_scenes), round(spec.split[2] * n_scenes)
    return rng.permutation(np.repeat(np.arange(3), [n_scenes - n_val - n_test, n_val, n_test]))


@dataclass(frozen=True)
class _SceneVariant:
    """One dataset scene's site (ground and pad as drawn) and its look."""

    site: object
    illumination: float
    occlusion: float
    pad_scale: float


def _scene_variant(spec: DatasetSpec, site, rng: np.random.Generator, grounds: list, pad_kinds: list) -> _SceneVariant:
    """Draw one scene from ``site``: maybe another ground, a random pad yaw,
    maybe another pad kind, the illumination, an occluder and the pad's scale
    (in this order, from ``rng``)."""
    if rng.random() < spec.ground_swap_share:
        site = dataclasses.replace(site, ground=grounds[int(rng.integers(len(grounds)))])
    pad = dataclasses.replace(site.pad, yaw_deg=float(rng.uniform(-180.0, 180.0)))
    if rng.random() < spec.pad_swap_share:
        pad = dataclasses.replace(pad, kind=pad_kinds[int(rng.integers(len(pad_kinds)))], height_m=None)
    # shadows off: after a shadowed scene the OSMesa renderer fails on
    # every later frame (GLError in glReadPixels), seen with box_dirt
    site = dataclasses.replace(site, pad=pad, shadows=False)
    illum = float(rng.uniform(spec.illumination_min, spec.illumination_max))
    occ = float(rng.uniform(0.05, spec.occlusion_max)) if rng.random() < spec.occlusion_share else 0.0
    scale = float(rng.uniform(spec.pad_scale_min, spec.pad_scale_max))
    return _SceneVariant(site, illum, occ, scale)


def _image_record(img_id: int, fname: str, camera: CameraModel, split: str, site_name: str, scene_k: int,
                  v: _SceneVariant, frame) -> dict:
    """The annotations.json entry of one rendered view (see the module docstring)."""
    st = frame.state
    return {
        "id": img_id, "file_name": fname, "width": camera.width_px, "height": camera.height_px,
        "split": split, "site": site_name, "ground": v.site.ground,
        "pad_kind": v.site.pad.kind, "illumination": round(v.illumination, 3), "occlusion": round(v.occlusion, 3),
        "pad_scale": round(v.pad_scale, 3), "scene": scene_k, "alt_m": round(float(-st.pos_ned_m[2]), 3),
        "pos_ned_m": np.round(st.pos_ned_m, 4).tolist(), "euler_rad": np.round(st.euler_rad, 5).tolist(),
        "truth": truth_record(frame.truth),
    }


def _annotation(ann_id: int, img_id: int, box, is_target: bool) -> dict:
    """One COCO annotation: pad box ``box`` (x0, y0, x1, y1, px) as (x, y, w, h)."""
    x0, y0, x1, y1 = (float(v) for v in box)
    return {"id": ann_id, "image_id": img_id, "category_id": 1,
            "bbox": [round(x0, 3), round(y0, 3), round(x1 - x0, 3), round(y1 - y0, 3)],
            "area": round((x1 - x0) * (y1 - y0), 2), "iscrowd": 0, "target": is_target}


def load_dataset(data_dir: str | Path) -> dict:
    """The parsed annotations.json of a dataset directory (HarnessError if absent)."""
    p = Path(data_dir) / "annotations.json"
    if not p.is_file():
        raise HarnessError(f"dataset {data_dir}: no annotations.json (render one with `harness dataset --out {data_dir}`)")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise HarnessError(f"dataset {p}: not valid JSON ({e})") from None


def split_samples(data_dir: str | Path, split: str, clahe: bool = True) -> tuple[list, list]:
    """(train samples, eval items) of one split: ``(gray, boxes_xyxy)`` and
    ``(gray, FrameTruth)`` lists, images CLAHE-preprocessed."""
    from harness.perception.train import truth_from_record

    doc = load_dataset(data_dir)
    boxes: dict[int, list] = {}
    for a in doc["annotations"]:
        x, y, w, h = a["bbox"]
        boxes.setdefault(a["image_id"], []).append([x, y, x + w, y + h])
    samples, items = [], []
    for im in doc["images"]:
        if im["split"] != split:
            continue
        path = Path(data_dir) / im["file_name"]
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise HarnessError(f"dataset {data_dir}: cannot read {im['file_name']}")
        gray = clahe_gray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)) if clahe else cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        samples.append((gray, np.asarray(boxes.get(im["id"], []), np.float32).reshape(-1, 4)))
        items.append((gray, truth_from_record(im["truth"])))
    return samples, items


# --- one site: stage-2 images and held-out renders ----------------------------
@dataclass(frozen=True)
class SiteViews:
    """Views of one site for stage 2 and its evaluation."""

    alt_min_m: float = spec_field(1.0, lo=0.3, hi=100.0)
    alt_max_m: float = spec_field(12.0, lo=0.3, hi=100.0)
    tilt_std_deg: float = spec_field(7.0, lo=0.0, hi=45.0)


def site_frames(site_name: str, n: int, seed: int, purpose: str, views: SiteViews = SiteViews(),
                renderer=None, progress: bool = False, stratify_alt: bool = False,
                negative: bool = False, without_pad: bool = False) -> tuple[list, object]:
    """``n`` rendered frames of the site as it is (its own illumination,
    textures from the site's fixed stream, as an episode without overrides
    sees it), poses drawn from the ``purpose`` stream of ``seed`` -- so
    "stage2" and "heldout" views never coincide. ``stratify_alt`` draws view
    i's altitude from the i-th of n altitude bins of equal width in log (a
    few photos of a site taken at a spread of heights; chosen here: bins
    equal in metres gave one view below 3 m of five, and the long
    L1 pad's detector then boxed only part of the pad near the ground, as
    measured on development frames). ``negative``: views with the pad wholly
    out of view (render_view). ``without_pad``: the site with its pad taken
    away (its meshes ``pad.*``), seen from the views that would show the pad:
    what lies under and around it (a truck's bed and cab), and no pad."""
    rmod, smod, _, _ = _camera_libs()
    from harness.camera.site import load_site

    site = load_site(site_name)
    scene = smod.build_scene(site, platform=site.platform)  # a pad on a carrier: on its bed or deck, at t = 0
    if without_pad:
        scene = dataclasses.replace(scene, meshes=[m for m in scene.meshes if not m.name.startswith("pad.")])
    renderer = renderer or rmod.get_renderer()
    rng = Streams.from_seed(seed).rng(f"{purpose}:{site_name}")
    frames = []
    for i in tqdm(range(n), desc=f"render {site_name} {purpose}", disable=not progress, leave=False):
        v = views
        if stratify_alt:
            lo, hi = math.log(views.alt_min_m), math.log(views.alt_max_m)
            step = (hi - lo) / n
            v = dataclasses.replace(views, alt_min_m=math.exp(lo + i * step), alt_max_m=math.exp(lo + (i + 1) * step))
        frames.append(render_view(renderer, scene, rng, renderer.camera, v, negative))
    return frames, scene
