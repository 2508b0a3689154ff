"""Headless camera frames of a Scene with pyrender (OSMesa by default, or EGL).

One renderer per process, created once (``get_renderer``) and reused for
every frame and every scene: switching to a new Scene uploads its meshes and
textures once (a few ms, the old ones are freed), rendering never rebuilds.

Frames (docs/architecture.md): the pyrender world frame *is* the harness's NED world
frame; the camera pose comes from ``frames.camera_pose_world`` (OpenCV camera
axes) times ``CV_TO_GL``; intrinsics follow the pinhole convention with pixel
centres at integers, which pyrender's IntrinsicsCamera takes as cx + 0.5,
cy + 0.5.

Shading: by default a Lambert shader (shaders/lambert.*, about half the cost
of pyrender's PBR shader on OSMesa) that writes the pad's segmentation code
into the alpha channel, so one pass gives the image and the pad mask.
``shader="pbr"`` uses pyrender's own shader plus a segmentation pass.
The illumination mapping is documented in harness.camera.light.

The backend is chosen by the ``backend`` argument, else the environment
variable HARNESS_GL, else "osmesa".
"""

from __future__ import annotations

import atexit
import dataclasses
import math
import os
import weakref

import cv2
import numpy as np

from harness import frames
from harness.camera import distortion, gl_compat
from harness.camera.scene import Scene
from harness.camera.sensor import Sensor, image_flow_px_s
from harness.errors import HarnessError
from harness.types import CameraModel, FrameTruth, RenderedFrame, VehicleState

SHADERS = ("lambert", "pbr")
ZNEAR_M, ZFAR_M = 0.05, 600.0


def default_camera(width_px: int = 640, height_px: int = 480, hfov_deg: float = 60.0) -> CameraModel:
    """The paper's downward camera: mounted at the body origin, image-up =
    body-forward (R_BC = frames.R_BC_DOWN), 20 Hz."""
    if not (isinstance(width_px, int) and isinstance(height_px, int)) or width_px <= 0 or height_px <= 0:
        raise HarnessError(f"image size must be positive integers, got {width_px!r}x{height_px!r}")
    if not 0.0 < hfov_deg < 180.0:
        raise HarnessError(f"horizontal field of view must be in (0, 180) deg, got {hfov_deg!r}")
    K = frames.intrinsics(width_px, height_px, math.radians(hfov_deg))
    R_BC, t_BC = frames.R_BC_DOWN.copy(), np.zeros(3)
    R_BC.flags.writeable = t_BC.flags.writeable = False  # a fixed mount (frames.camera_pose_world relies on it)
    return CameraModel(width_px, height_px, K, R_BC, t_BC, 20.0)


def mask_area_fraction(mask: np.ndarray, camera: CameraModel, R_WC: np.ndarray, t_WC: np.ndarray,
                       plane_z_m: float, pad_area_m2: float) -> float:
    """Share of the pad's area covered by the pixels of ``mask`` (pixel
    centres at integers), each pixel weighted by the area it covers on the
    pad's plane, so it measures the same thing as the analytic truth.

    With A = R_WC K^-1, a pixel p = (u, v, 1) sees the plane point
    t + h A p / (A p)_z (h = plane_z - t_z); the area per pixel is
    |det G| / |a . p|^3 with a the last row of A and G that map's homography.
    """
    pts = cv2.findNonZero(mask.view(np.uint8))  # x, y in row order, as np.nonzero gives them; some times faster
    if pts is None:
        return 0.0
    pts = pts.reshape(-1, 2)
    xs, ys = pts[:, 0].astype(np.float64), pts[:, 1].astype(np.float64)
    A = R_WC @ np.linalg.inv(camera.K)
    h = plane_z_m - t_WC[2]
    G = np.vstack([h * A[0] + t_WC[0] * A[2], h * A[1] + t_WC[1] * A[2], A[2]])
    g = A[2, 0] * xs + A[2, 1] * ys + A[2, 2]
    area = abs(np.linalg.det(G)) * float(np.sum(np.abs(g) ** -3.0))
    return area / pad_area_m2


class Renderer:
    """Renders Frames of Scenes from VehicleStates; see the module docstring.

    backend: osmesa | egl. shader: lambert (default, fast) | pbr (pyrender's).
    shadows: None follows each site's ``shadows``; True/False forces it.
    fast_readback: flip and split the read-back frame with OpenCV (the same
    bytes as numpy's flipped view and channel copy, ~1 ms a frame less);
    ``harness bench render`` turns it off to time the previous path.
    """

    fast_readback = True

    def __init__(self, backend: str | None = None, width_px: int = 640, height_px: int = 480,
                 hfov_deg: float = 60.0, shader: str = "lambert", shadows: bool | None = None):
        backend = backend or os.environ.get("HARNESS_GL", "osmesa")
        if shader not in SHADERS:
            raise HarnessError(f"unknown shader {shader!r}; choose from {', '.join(SHADERS)}")
        self.camera = default_camera(width_px, height_px, hfov_deg)
        self.backend = gl_compat.apply(backend)
        self.hfov_deg = float(hfov_deg)
        self.shader = shader
        self.shadows = shadows
        from harness._vendor import pyrender  # after gl_compat.apply: the platform must be chosen first

        self._pr = pyrender
        try:
            self._osr = pyrender.OffscreenRenderer(width_px, height_px)
        except Exception as e:  # a missing GL library: say which backend and what to install
            raise HarnessError(
                f"cannot create a {self.backend} GL context ({type(e).__name__}: {e}); "
                "install libosmesa6 (osmesa) or libegl1 libegl-mesa0 libgl1-mesa-dri (egl)"
            ) from None
        self.program_cache = gl_compat.make_program_cache_class()(lambert=(shader == "lambert"))
        self._osr._renderer._program_cache = self.program_cache
        self._shadow_focus = gl_compat.ShadowFocus()
        gl_compat.install_tight_shadows(self._osr._renderer, self._shadow_focus)
        gl_compat.install_draw_order(self._osr._renderer)
        gl_compat.install_packed_textures()
        K = self.camera.K
        self._pcam = pyrender.IntrinsicsCamera(K[0, 0], K[1, 1], K[0, 2] + 0.5, K[1, 2] + 0.5,
                                               znear=ZNEAR_M, zfar=ZFAR_M)
        self._scene_ref = None
        self._pscene = None
        self._cam_node = None
        self._pad_nodes: list = []
        self._moving_nodes: list = []
        self.last_mask: np.ndarray | None = None
        self._distorted_cameras: dict = {}
        self._readback: tuple[np.ndarray, np.ndarray] | None = None  # _draw's read-back buffers (raw, flipped)
        self.scenes_built = 0
        _LIVE.add(self)

    # --- scene upload -----------------------------------------------------
    def _material(self, mesh, seg_code: float):
        pr = self._pr
        tex = pr.Texture(source=mesh.image(), source_channels="RGB")
        # the Lambert shader reads emissive_factor as (segmentation code,
        # macro-variation strength, 1 / mean texture luminance)
        inv_lum = 1.0 / max(1e-3, float(mesh.image().mean()) / 255.0)
        emissive = (seg_code, mesh.macro, inv_lum) if self.shader == "lambert" else (0.0, 0.0, 0.0)
        return pr.MetallicRoughnessMaterial(baseColorTexture=tex, baseColorFactor=(1.0, 1.0, 1.0, 1.0),
                                            metallicFactor=0.0, roughnessFactor=1.0,
                                            emissiveFactor=emissive, doubleSided=True)

    def _build(self, scene: Scene) -> None:
        pr = self._pr
        ps = pr.Scene(ambient_light=scene.light.ambient_rgb, bg_color=(0.0, 0.0, 0.0, 0.0))
        self._pad_nodes = []
        self._moving_nodes = []
        for i, m in enumerate(scene.meshes):
            prim = pr.Primitive(positions=m.positions_m, normals=m.normals, texcoord_0=m.uv,
                                indices=m.faces, material=self._material(m, 1.0 if m.is_pad else 0.0))
            node = ps.add(pr.Mesh([prim]), name=m.name)
            node.harness_order = i  # a fixed draw order (gl_compat.install_draw_order)
            if m.is_pad:
                self._pad_nodes.append(node)
            if m.name in scene.moving:
                self._moving_nodes.append(node)
        sun = pr.DirectionalLight(color=np.ones(3), intensity=float(scene.light.sun_intensity))
        ps.add(sun, pose=_light_pose(scene.light.sun_dir_ned))
        self._sun, self._exposure_scale = sun, 1.0
        self._cam_node = ps.add(self._pcam, pose=np.eye(4))
        self._pscene = ps
        self._scene_ref = weakref.ref(scene)
        self.scenes_built += 1

    def use(self, scene: Scene) -> None:
        """Make ``scene`` the current one (uploads it only if it changed)."""
        if self._scene_ref is None or self._scene_ref() is not scene:
            self._build(scene)

    # --- rendering --------------------------------------------------------
    def _flags(self, scene: Scene) -> int:
        RF = self._pr.RenderFlags
        flags = RF.RGBA
        shadows = scene.light.shadows if self.shadows is None else self.shadows
        if shadows:
            flags |= RF.SHADOWS_DIRECTIONAL
        return flags

    def _draw(self, flags: int, seg_node_map=None) -> np.ndarray:
        """One pass; returns (H, W, 4) uint8, rows top to bottom."""
        osr = self._osr
        if osr._platform.supports_framebuffers():  # EGL: pyrender's offscreen path
            out = osr.render(self._pscene, flags, seg_node_map=seg_node_map)
            return out[0]
        from OpenGL import GL

        # OSMesa: draw into the default buffer and read colour only (pyrender's
        # own path also reads and linearises the depth buffer, which we do not need)
        osr._platform.make_current()
        r = osr._renderer
        r.viewport_width, r.viewport_height = osr.viewport_width, osr.viewport_height
        r.render(self._pscene, flags, seg_node_map)
        W, H = self.camera.width_px, self.camera.height_px
        # the shadow pass leaves its own framebuffer bound for reading
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, 0)
        GL.glReadBuffer(GL.GL_FRONT)
        if not self.fast_readback:  # the previous path: a new buffer, numpy's flipped view
            buf = GL.glReadPixels(0, 0, W, H, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE)
            return np.frombuffer(buf, np.uint8).reshape(H, W, 4)[::-1]
        # into this renderer's own buffers (the caller copies out what it keeps): a new frame-sized
        # array per frame costs its page faults; the same bytes as the previous path
        if self._readback is None or self._readback[0].shape != (H, W, 4):
            self._readback = (np.empty((H, W, 4), np.uint8), np.empty((H, W, 4), np.uint8))
        raw, flipped = self._readback
        GL.glReadPixels(0, 0, W, H, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, raw)
        return cv2.flip(raw, 0, dst=flipped)

    def _set_exposure(self, scene: Scene, scale: float) -> None:
        """Scale the scene's relative light by the camera's exposure (the
        shader then draws the sensor's linear signal, clipped at full well)."""
        if scale != self._exposure_scale:
            self._pscene.ambient_light = np.asarray(scene.light.ambient_rgb, float) * scale
            self._sun.intensity = float(scene.light.sun_intensity) * scale
            self._exposure_scale = scale

    def render_rgba(self, scene: Scene, state: VehicleState, exposure_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(linear image (H,W,3) uint8 RGB, pad mask (H,W) bool) for ``state``,
        the relative light times ``exposure_scale`` (harness.camera.sensor)."""
        self.use(scene)
        self._set_exposure(scene, float(exposure_scale))
        R_WC, t_WC = frames.camera_pose_world(state.pos_ned_m, state.euler_rad, self.camera.R_BC,
                                              self.camera.t_BC_m)
        pose = np.eye(4)
        pose[:3, :3] = R_WC @ frames.CV_TO_GL
        pose[:3, 3] = t_WC
        self._pscene.set_pose(self._cam_node, pose)
        if self._moving_nodes:  # a pad on a moving carrier: its meshes where the carrier is now
            T = scene.carrier_matrix(state.t_s)
            for node in self._moving_nodes:
                self._pscene.set_pose(node, T)
        # shadow map: the ground under the camera, a bit wider than the view
        alt = max(1.0, -float(t_WC[2]))
        self._shadow_focus.centre_ned_m = np.array([t_WC[0], t_WC[1], 0.0])
        self._shadow_focus.half_extent_m = 2.0 + alt * 1.3 * math.tan(math.radians(self.hfov_deg) / 2.0) * 1.2
        flags = self._flags(scene)
        rgba = self._draw(flags)
        if self.fast_readback and rgba.flags.c_contiguous:
            image = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)  # the same bytes as rgba[..., :3], in one SIMD pass
        else:
            image = np.ascontiguousarray(rgba[..., :3])
        if self.shader == "lambert":
            mask = rgba[..., 3] >= 128
        else:
            RF = self._pr.RenderFlags
            seg = self._draw(RF.SEG | RF.RGBA, {n: (255, 255, 255) for n in self._pad_nodes})
            mask = seg[..., 0] >= 128
        return image, mask

    def camera_for(self, spec) -> CameraModel:
        """The camera model of frames taken through a sensor of ``spec``
        (harness.camera.sensor.CameraSpec): this renderer's pinhole with the
        spec's distortion coefficients (the same object for the same ones)."""
        k = (float(spec.distortion_k1), float(spec.distortion_k2))
        if k == (0.0, 0.0):
            return self.camera
        cam = self._distorted_cameras.get(k)
        if cam is None:
            cam = self._distorted_cameras[k] = dataclasses.replace(self.camera, dist_k=k)
        return cam

    def _set_focal_scale(self, s: float) -> None:
        K = self.camera.K
        self._pcam.fx, self._pcam.fy = float(K[0, 0] * s), float(K[1, 1] * s)

    def render(self, scene: Scene, state: VehicleState, sensor: Sensor | None = None) -> RenderedFrame:
        """A RenderedFrame: the camera's RGB image and its truth (scene.truth,
        with the visible fraction measured on the rendered pad mask).

        ``sensor``: the episode's camera sensor (exposure state, noise
        stream, lens distortion); None takes a still with a noise-free
        default sensor whose exposure is settled on this view. With
        distortion the frame is rendered as a slightly wider pinhole and
        remapped (harness.camera.distortion).
        """
        if sensor is None:
            sensor = Sensor()
        cam = self.camera_for(sensor.spec)
        scale = distortion.remap_maps(cam)[0] if cam is not self.camera else 1.0
        lux = float(scene.light.illuminance_lux)
        if scale != 1.0:
            self._set_focal_scale(scale)
        try:
            if not sensor.settled:
                sensor.settle(lambda sc: self.render_rgba(scene, state, sc)[0], lux)
            exposure = sensor.exposure(lux)
            linear, mask = self.render_rgba(scene, state, exposure.scale)
        finally:
            if scale != 1.0:
                self._set_focal_scale(1.0)
        pinhole = self.camera
        if scale != 1.0:
            K = self.camera.K.copy()
            K[0, 0] *= scale
            K[1, 1] *= scale
            pinhole = dataclasses.replace(self.camera, K=K)
        truth = scene.truth(cam, state)
        vis = truth.visible_fraction
        if truth.in_frame_fraction > 0.0:
            R_WC, t_WC = frames.camera_pose_world(state.pos_ned_m, state.euler_rad, self.camera.R_BC,
                                                  self.camera.t_BC_m)
            L, W = scene.pad_size_m
            # on a carrier, the pad's plane now (its centre's height: a deck's tilt of a few degrees is left out)
            plane_z = float(scene.pad_at(state.t_s)[0][2] if scene.carrier is not None else scene.pad_corners_ned_m[0, 2])
            vis = mask_area_fraction(mask, pinhole, R_WC, t_WC, plane_z, L * W)
            vis = min(1.0, vis, truth.in_frame_fraction) if cam is not self.camera else min(1.0, vis)
        if cam is not self.camera:
            linear, mask = distortion.apply(linear, mask, cam)
        image = sensor.develop(linear, exposure, image_flow_px_s(state, self.camera))
        self.last_mask = mask
        truth = FrameTruth(truth.corners_px, truth.bbox_xyxy, truth.bbox_clipped_xyxy,
                           truth.in_frame_fraction, float(vis))
        return RenderedFrame(float(state.t_s), image, state, cam, truth, exposure)

    def close(self) -> None:
        global _RENDERER
        if self._osr is not None:
            self._osr.delete()
            self._osr = None
        if _RENDERER is self:
            _RENDERER = None


def _light_pose(direction_ned: np.ndarray) -> np.ndarray:
    """A pose whose -z axis points along ``direction_ned`` (pyrender's light convention)."""
    d = np.asarray(direction_ned, float)
    z = -d / np.linalg.norm(d)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = x, y, z
    return pose


_RENDERER: Renderer | None = None


def get_renderer(backend: str | None = None, width_px: int = 640, height_px: int = 480,
                 hfov_deg: float = 60.0, shader: str = "lambert", shadows: bool | None = None) -> Renderer:
    """The process's renderer, created on first use and cached.

    Asking again with the same settings returns the same object; other image
    settings replace it (the GL context is recreated); another backend in the
    same process is an error (PyOpenGL binds its platform once).
    """
    global _RENDERER
    backend = backend or os.environ.get("HARNESS_GL", "osmesa")
    r = _RENDERER
    if r is not None:
        if r.backend != backend:
            raise HarnessError(
                f"this process already renders with {r.backend!r}; cannot switch to {backend!r} "
                "(one renderer per process)"
            )
        same = (r.camera.width_px, r.camera.height_px, r.hfov_deg, r.shader, r.shadows) == (
            width_px, height_px, float(hfov_deg), shader, shadows)
        if same:
            return r
        r.close()
    _RENDERER = Renderer(backend, width_px, height_px, hfov_deg, shader, shadows)
    return _RENDERER


_LIVE: weakref.WeakSet[Renderer] = weakref.WeakSet()


@atexit.register
def _close_at_exit() -> None:
    # free GL contexts while the interpreter is whole (pyrender's own
    # __del__ at shutdown prints import errors)
    for r in list(_LIVE):
        r.close()
