"""``harness bench render``: ms per 640x480 RGB frame with its ground truth.

Each configuration runs in its own ``spawn`` process (a process binds one GL
platform), pinned to one core with llvmpipe's own threads off
(LP_NUM_THREADS=0), renders ``--warmup`` frames and then times
``renderer.render(scene, state, sensor)`` (image through the camera model +
truth, the visible fraction from the rendered mask) over ``--frames`` varied poses; the figure is the median.
Configurations: the Lambert shader on every available backend; the same
on OSMesa through the previous path (numpy read-back, pyrender's uniform
look-ups: ``previous``), so the gain is measured in the same run; and
pyrender's stock PBR shader on OSMesa as the baseline. Every configuration
renders the same poses; each frame's image and pad mask is hashed, and the
first ``COMPARE_FRAMES`` are returned whole, so the figures say whether a
configuration shows exactly what the default shows (``identical_frames``,
``max_abs_diff``; the PBR shader differs by design, EGL's pyrender path
renders with 4x multisampling).

Where a default frame's time goes (``stages_ms``, the default configuration's
means over the timed frames): ``gl`` (the shadow and colour passes and the
read-back: llvmpipe's rasterisation), ``rgba_to_image`` (the rest of
``render_rgba``: pose upload, RGBA to RGB and the pad mask), ``truth`` (the
analytic truth), ``visible_fraction`` (the rendered mask's area on the pad's
plane), ``develop`` (the camera model: exposure, noise, blur, gamma) and
``other``. The baseline of the render target is ``warp_ms``: OpenCV's
``warpPerspective`` of the site's own ground texture, tiled as the renderer
tiles it, into a frame of the same size through the ground plane's homography
at the same poses, in the same process (what a textured plane costs without a
renderer); ``ratio_to_warp`` is the frame's time over it.
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import json
import multiprocessing
import os
import time

import click

from harness.errors import HarnessError

#: Frames per configuration sent back whole for a pixel-wise comparison
#: (chosen here: a few poses across the altitude range, a few MB to pickle).
COMPARE_FRAMES = 5


def _bench_poses(n: int) -> list:
    """``n`` hovering poses 2-15 m over the pad, slightly tilted, any heading
    (the same for every configuration)."""
    import numpy as np

    from harness.types import VehicleState

    rng = np.random.default_rng(1)
    return [
        VehicleState(0.05 * i, np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), -rng.uniform(2.0, 15.0)]),
                     np.zeros(3), np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-3, 3)]),
                     np.zeros(3))
        for i in range(n)
    ]


class _StageClock:
    """Wraps methods and functions of the render path, while in ``with``, to
    add each one's wall time to ``s[stage]`` (the wrapped callables are put back
    after). Why: the split of a frame's time without touching the renderer."""

    def __init__(self, targets: dict[str, tuple[object, str]]):
        self.targets, self.s, self._orig = targets, dict.fromkeys(targets, 0.0), {}

    def __enter__(self):
        for stage, (owner, attr) in self.targets.items():
            # a class's plain function, or a module's or instance's callable (an instance's bound method)
            orig = owner.__dict__[attr] if isinstance(owner, type) else getattr(owner, attr)
            self._orig[stage] = orig if attr in vars(owner) else None

            def timed(*args, _orig=orig, _stage=stage, **kwargs):
                t0 = time.perf_counter()
                try:
                    return _orig(*args, **kwargs)
                finally:
                    self.s[_stage] += time.perf_counter() - t0

            setattr(owner, attr, timed)
        return self

    def __exit__(self, *exc):
        for stage, (owner, attr) in self.targets.items():
            if self._orig[stage] is None:  # an instance that only had its class's method
                delattr(owner, attr)
            else:
                setattr(owner, attr, self._orig[stage])
        return False


def _stage_targets(r, scene) -> dict[str, tuple[object, str]]:
    """What ``_StageClock`` wraps for the stages of the module docstring (each
    stage's time excludes the stages it calls: see ``_split``)."""
    from harness.camera import renderer, sensor

    return {"render_rgba": (type(r), "render_rgba"), "gl": (type(r), "_draw"), "truth": (scene, "truth"),
            "visible_fraction": (renderer, "mask_area_fraction"), "develop": (sensor.Sensor, "develop")}


def _split(s: dict, frames: int, total_s: float) -> dict:
    """ms per frame of each stage, nested times taken out (gl runs inside render_rgba)."""
    ms = {k: 1e3 * v / frames for k, v in s.items()}
    out = {"gl": ms["gl"], "rgba_to_image": max(0.0, ms["render_rgba"] - ms["gl"]), "truth": ms["truth"],
           "visible_fraction": ms["visible_fraction"], "develop": ms["develop"]}
    out["other"] = max(0.0, 1e3 * total_s / frames - sum(out.values()))
    return out


def _time_frames(r, scene, states: list, sensor) -> dict:
    """Render and time each pose: wall and CPU s per frame, the image and
    mask hashes and the first COMPARE_FRAMES images; then the same frames
    again with the stages timed (``stages_ms``), the truth alone, and the
    ground texture's warp at each pose (``t_warp``)."""
    times, cpu, hashes, kept = [], [], [], []
    for st in states:
        t0, c0 = time.perf_counter(), time.process_time()
        fr = r.render(scene, st, sensor)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)  # less moved by other processes on a shared core than wall time
        hashes.append(hashlib.sha1(fr.image.tobytes() + r.last_mask.tobytes()).hexdigest())
        if len(kept) < COMPARE_FRAMES:
            kept.append(fr.image.copy())
    with _StageClock(_stage_targets(r, scene)) as clock:  # a second pass: the wrappers' own cost stays out of times
        t0 = time.perf_counter()
        for st in states:
            r.render(scene, st, sensor)
        staged_s = time.perf_counter() - t0
    t_truth = []
    for st in states:
        t0 = time.perf_counter()
        scene.truth(r.camera, st)
        t_truth.append(time.perf_counter() - t0)
    return {"times": times, "cpu": cpu, "hashes": hashes, "kept": kept, "t_truth": t_truth,
            "stages_ms": _split(clock.s, len(states), staged_s), "t_warp": _time_warp(r.camera, scene, states)}


def ground_homography(K, R_WC, t_WC, tile_m: float, texture_px: int):
    """The 3x3 homography from the ground texture's pixels to the image for a
    camera at ``R_WC``, ``t_WC`` (NED world, OpenCV camera axes): texel (u, v)
    is the ground point (north, east) = (-v, u) * tile_m / texture_px, the
    texture repeating every ``tile_m`` as the ground mesh's texture
    coordinates repeat it (a warp with BORDER_WRAP tiles it)."""
    import numpy as np

    s = tile_m / texture_px  # metres per texel
    G = np.array([[0.0, -s, 0.0], [s, 0.0, 0.0], [0.0, 0.0, 1.0]])
    R_CW = R_WC.T
    t_CW = -R_CW @ t_WC
    P = K @ np.column_stack([R_CW[:, 0], R_CW[:, 1], t_CW])  # the plane z = 0
    return P @ G


def _time_warp(camera, scene, states: list) -> list:
    """s per ``cv2.warpPerspective`` of the scene's ground texture into a
    ``camera``-sized frame at each pose, tiled as the renderer tiles it
    (bilinear, BORDER_WRAP: the texel density the frame shows). Chosen here:
    one texture stretched over the whole ground instead samples a few texels
    per metre and took a sixth of the time, no fair baseline."""
    import cv2

    from harness import frames
    from harness.camera import textures

    ground = next(m for m in scene.meshes if m.name == "ground")
    tex = ground.image()
    tile_m = textures.GROUND_TILE_M[scene.site.ground]
    out = []
    for st in states:
        R_WC, t_WC = frames.camera_pose_world(st.pos_ned_m, st.euler_rad, camera.R_BC, camera.t_BC_m)
        H = ground_homography(camera.K, R_WC, t_WC, tile_m, tex.shape[1])
        t0 = time.perf_counter()
        cv2.warpPerspective(tex, H, (camera.width_px, camera.height_px), flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_WRAP)
        out.append(time.perf_counter() - t0)
    return out


def _time_scene_switch(r, states: list, sensor) -> tuple[list, list]:
    """(build ms, switch ms) for three other sites: building the scene, and
    its first frame's extra time over a normal frame (the upload)."""
    import numpy as np

    from harness.camera.scene import build_scene
    from harness.camera.site import load_site

    build_ms, switch_ms = [], []
    for i, name in enumerate(("L1", "L5", "distractor")):
        t0 = time.perf_counter()
        other = build_scene(load_site(name), rng=np.random.default_rng(i))
        t1 = time.perf_counter()
        r.render(other, states[0], sensor)
        t2 = time.perf_counter()
        r.render(other, states[1], sensor)
        t3 = time.perf_counter()
        build_ms.append((t1 - t0) * 1e3)
        switch_ms.append(((t2 - t1) - (t3 - t2)) * 1e3)  # first frame of a new scene minus a normal frame
    return build_ms, switch_ms


def _bench_worker(backend: str, shader: str, site: str, frames: int, warmup: int, width_px: int,
                  height_px: int, hfov_deg: float, previous: bool = False) -> dict:
    """One configuration, in its own process: the figures of the module docstring."""
    os.environ["LP_NUM_THREADS"] = "0"
    os.environ["PYOPENGL_PLATFORM"] = backend
    from harness.bench_all import pin_one_core

    pin_one_core()
    import numpy as np

    from harness.camera.renderer import get_renderer
    from harness.camera.scene import build_scene
    from harness.camera.sensor import CameraSpec, Sensor
    from harness.camera.site import load_site

    try:
        r = get_renderer(backend, width_px, height_px, hfov_deg, shader=shader)
    except HarnessError as e:
        return {"backend": backend, "shader": shader, "error": str(e)}
    if previous:  # before the first frame compiles a program
        r.fast_readback = False
        r.program_cache.uniform_cache = False
    scene = build_scene(load_site(site), rng=np.random.default_rng(0))
    states = _bench_poses(frames + warmup)
    # one camera sensor for the run, as in an episode (settled once, its noise seeded)
    sensor = Sensor(CameraSpec(), np.random.default_rng(2))
    for st in states[:warmup]:
        r.render(scene, st, sensor)
    t = _time_frames(r, scene, states[warmup:], sensor)
    build_ms, switch_ms = _time_scene_switch(r, states, sensor)
    ms = np.array(t["times"]) * 1e3
    return {
        "build_scene_ms": float(np.median(build_ms)), "scene_switch_ms": float(np.median(switch_ms)),
        "backend": backend, "shader": shader, "previous": previous, "frames": frames,
        "ms_per_frame": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)),
        "cpu_ms_per_frame": float(np.median(t["cpu"]) * 1e3),
        "truth_only_ms": float(np.median(t["t_truth"]) * 1e3), "programs_compiled": r.program_cache.compiled,
        "stages_ms": t["stages_ms"], "warp_ms": float(np.median(t["t_warp"]) * 1e3),
        "_hashes": t["hashes"], "_images": t["kept"],
    }


def _compare(ref: dict, other: dict) -> dict:
    """How ``other``'s frames differ from ``ref``'s (the same poses)."""
    import numpy as np

    same = sum(a == b for a, b in zip(ref["_hashes"], other["_hashes"]))
    diffs = [np.abs(a.astype(np.int16) - b.astype(np.int16)) for a, b in zip(ref["_images"], other["_images"])]
    return {"identical_frames": int(same), "compared_frames": len(ref["_hashes"]),
            "max_abs_diff": int(max(int(d.max()) for d in diffs)) if diffs else None,
            "differing_pixels_share": float(np.mean([(d.max(axis=2) > 0).mean() for d in diffs])) if diffs else None}


def run_bench(site: str = "L4", frames: int = 200, warmup: int = 20, width_px: int = 640, height_px: int = 480,
              hfov_deg: float = 60.0, backends=("osmesa", "egl"), baseline: bool = True) -> dict:
    """All configurations, one fresh process each; returns the --json object."""
    if frames < 1:
        raise HarnessError(f"--frames must be >= 1, got {frames}")
    configs = [(b, "lambert", False) for b in backends]
    if baseline:
        configs += [("osmesa", "lambert", True), ("osmesa", "pbr", False)]
    ctx = multiprocessing.get_context("spawn")
    results = []
    for backend, shader, previous in configs:
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as ex:
            fut = ex.submit(_bench_worker, backend, shader, site, frames, warmup, width_px, height_px, hfov_deg,
                            previous)
            try:
                results.append(fut.result())
            except Exception as e:  # a backend whose GL library is missing crashes its process
                results.append({"backend": backend, "shader": shader, "error": f"{type(e).__name__}: {e}"})
    ok = [r for r in results if "error" not in r]
    default = next((r for r in ok if r["backend"] == "osmesa" and r["shader"] == "lambert"
                    and not r["previous"]), None)
    if default is None:
        raise HarnessError(f"the default backend (osmesa, lambert) did not render: {results}")
    for r in ok:
        if r is not default:
            r["vs_default"] = _compare(default, r)
    for r in ok:
        r.pop("_hashes"), r.pop("_images")
    pbr = next((r for r in ok if r["shader"] == "pbr"), None)
    prev = next((r for r in ok if r.get("previous")), None)
    out = {
        "ms_per_frame": default["ms_per_frame"],
        "backend": "osmesa", "shader": "lambert", "site": site, "width_px": width_px, "height_px": height_px,
        "frames": frames, "cores": 1, "truth_only_ms": default["truth_only_ms"],
        "stages_ms": default["stages_ms"], "warp_ms": default["warp_ms"],
        "ratio_to_warp": default["ms_per_frame"] / default["warp_ms"],
        "build_scene_ms": default["build_scene_ms"], "scene_switch_ms": default["scene_switch_ms"],
        "speedup_vs_pbr": (pbr["ms_per_frame"] / default["ms_per_frame"]) if pbr else None,
        "cpu_ms_per_frame": default["cpu_ms_per_frame"],
        "previous_path_ms_per_frame": prev["ms_per_frame"] if prev else None,
        "previous_path_cpu_ms_per_frame": prev["cpu_ms_per_frame"] if prev else None,
        "speedup_vs_previous_path": (prev["ms_per_frame"] / default["ms_per_frame"]) if prev else None,
        "identical_to_previous_path": (prev["vs_default"]["identical_frames"] == frames) if prev else None,
        "configs": results,
    }
    return out


@click.command("render")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--site", default="L4", show_default=True, help="Site to render.")
@click.option("--frames", default=200, show_default=True, type=int, help="Timed frames per configuration.")
@click.option("--warmup", default=20, show_default=True, type=int, help="Untimed frames first.")
@click.option("--no-baseline", is_flag=True, help="Skip pyrender's PBR shader baseline.")
def bench_render_cmd(as_json: bool, site: str, frames: int, warmup: int, no_baseline: bool):
    """ms per 640x480 RGB frame + ground truth, one core, per backend."""
    out = run_bench(site=site, frames=frames, warmup=warmup, baseline=not no_baseline)
    if as_json:
        click.echo(json.dumps(out))
        return
    click.echo(f"render {out['width_px']}x{out['height_px']} RGB + truth, site {site}, one core, "
               f"median of {frames} frames after {warmup} warm-up")
    for r in out["configs"]:
        name = r["shader"] + (" (previous path)" if r.get("previous") else "")
        if "error" in r:
            click.echo(f"  {r['backend']:7s} {name:8s} unavailable: {r['error']}")
        else:
            vs = r.get("vs_default")
            same = (f"; vs default: {vs['identical_frames']}/{vs['compared_frames']} frames identical, "
                    f"max diff {vs['max_abs_diff']}") if vs else ""
            click.echo(f"  {r['backend']:7s} {name:8s} {r['ms_per_frame']:6.1f} ms/frame "
                       f"(p90 {r['p90_ms']:.1f}, CPU {r['cpu_ms_per_frame']:.1f}), "
                       f"{r['programs_compiled']} shader programs compiled{same}")
    click.echo(f"  truth alone (no rendering): {out['truth_only_ms'] * 1e3:.0f} us")
    click.echo("  a default frame, ms: " + ", ".join(f"{k} {v:.2f}" for k, v in out["stages_ms"].items()))
    click.echo(f"  the ground texture's cv2.warpPerspective at the same poses: {out['warp_ms']:.2f} ms; "
               f"the frame is {out['ratio_to_warp']:.1f}x that")
    d = next(r for r in out["configs"] if r.get("shader") == "lambert" and "error" not in r)
    click.echo(f"  new scene: build_scene {d['build_scene_ms']:.0f} ms (numpy), upload {d['scene_switch_ms']:.0f} ms (once)")
    if out["speedup_vs_pbr"]:
        click.echo(f"  Lambert vs PBR on OSMesa: {out['speedup_vs_pbr']:.2f}x faster")
