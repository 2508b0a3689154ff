"""The camera's sensor: auto-exposure, motion blur, noise, gamma and 8-bit output.

The renderer draws the scene's *linear* signal: albedo times the relative
light (harness.camera.light.Light, 1.0 on flat ground) times the exposure
scale this module chooses, clipped at 1 -- the pixel's full well, so a
saturated pixel is saturated as on a real sensor. This module then turns that
linear 8-bit frame into what a small global-shutter camera delivers:

1. **Exposure.** The scale is ``illuminance / LUX_REF * exposure_ms / EXPOSURE_REF_MS
   * gain``. Auto-exposure meters the mean of each frame and moves the
   exposure product (ms x gain) a fraction ``ae_rate`` of the way (in log) to
   the product that would bring the mean to ``exposure_target``; so a change
   of brightness (the white pad filling the view, a camera fault) shows for a
   few frames. It lengthens the exposure first, up to ``max_exposure_ms``,
   then raises the gain up to ``max_gain``; below that light the frame is
   underexposed. Before the first frame the camera has been running, so the
   exposure starts settled (``settle``).
2. **Motion blur.** During the exposure the image moves with the vehicle's
   rotation and translation; the flow at the principal point (pinhole image
   motion of a static ground) times the exposure time gives a line kernel
   applied to the linear frame. Chosen here: one kernel for the whole frame
   (the yaw rate's rotational blur, largest at the edges, is left out; it is
   small in a landing).
3. **Noise** in the linear signal: shot noise (variance x * gain / full_well_e)
   and read noise (read_noise_e * gain / full_well_e), so noise grows as the
   light falls and the gain rises, plus the variance of the render's own
   8-bit quantisation (uniform, 1/12 LSB^2), standing in for a finer ADC.
4. **Gamma** 1/``gamma`` and quantisation to 8 bits. Steps 3-4 are one table
   per frame: for each linear level the mean and standard deviation of the
   gamma-encoded output under that level's noise (Gauss-Hermite quadrature,
   exact for the clipping), then out = mean + sd * z with z standard normal
   per pixel and channel; z comes from a fixed bank of normals read at an
   offset drawn from the episode's ``camera`` stream (same seed, same frames).

Optional radial distortion (``distortion_k1``, ``distortion_k2``, OpenCV's
model) is applied by harness.camera.distortion; the CameraModel the stack is
given carries the coefficients, as a calibrated camera's would.

Chosen here (a typical small global-shutter downward camera, e.g. a 1/4"
VGA sensor with 6 um pixels): full well 6000 e-, read noise 4 e-, gain up to
16x (24 dB), exposure 0.02-10 ms (10 ms: at 20 Hz on a moving MAV a longer
exposure blurs more than it helps), AE target 0.18 (middle grey), AE rate
0.35 (settles within about 8 frames, 0.4 s, like common AE loops).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from harness.config import spec_field

# Chosen here: a 1 ms exposure at gain 1 under 100 klx (full sun) fills the
# pixel of an albedo-1 surface on flat ground, so full sun needs about 0.6 ms
# for a ground of albedo 0.3, a typical outdoor exposure.
LUX_REF = 100_000.0
EXPOSURE_REF_MS = 1.0
_BANK_SEED = 20261216  # chosen: any fixed seed; the bank is the same in every process
_BANK_SIZE = 1 << 22
_HERMITE_NODES = 12


@dataclass(frozen=True)
class CameraSpec:
    """The camera's sensor; defaults are a typical small global-shutter camera
    (see the module docstring for each chosen figure and why).

    exposure: "auto" (auto-exposure every frame) or "fixed" (the exposure
    settled before the first frame is kept all episode).
    noise: scale of the sensor's shot and read noise (1 = this sensor, 0 = none).
    blur: motion blur during the exposure.
    distortion_k1, distortion_k2: radial distortion (OpenCV's model, on
    normalised image coordinates); 0 = a perfect pinhole.
    """

    exposure: str = spec_field("auto", choices=("auto", "fixed"), doc="auto-exposure or settled once")
    exposure_target: float = spec_field(0.18, lo=0.01, hi=0.9, doc="mean linear signal AE aims for")
    ae_rate: float = spec_field(0.35, lo=0.0, hi=1.0, lo_open=True, doc="share of the log error AE corrects per frame")
    min_exposure_ms: float = spec_field(0.02, lo=0.001, hi=50.0, doc="shortest exposure, ms")
    max_exposure_ms: float = spec_field(10.0, lo=0.001, hi=50.0, doc="longest exposure, ms")
    max_gain: float = spec_field(16.0, lo=1.0, hi=256.0, doc="highest analogue gain")
    noise: float = spec_field(1.0, lo=0.0, hi=10.0, doc="scale of shot and read noise")
    full_well_e: float = spec_field(6000.0, lo=100.0, hi=1e6, doc="full-well capacity, electrons")
    read_noise_e: float = spec_field(4.0, lo=0.0, hi=1000.0, doc="read noise, electrons rms")
    gamma: float = spec_field(2.2, lo=1.0, hi=3.0, doc="output gamma")
    blur: bool = spec_field(True, doc="motion blur during the exposure")
    distortion_k1: float = spec_field(0.0, lo=-0.5, hi=0.5, doc="radial distortion k1")
    distortion_k2: float = spec_field(0.0, lo=-0.5, hi=0.5, doc="radial distortion k2")

    def __post_init__(self):
        if self.min_exposure_ms > self.max_exposure_ms:
            raise ValueError(f"min_exposure_ms {self.min_exposure_ms} is above max_exposure_ms {self.max_exposure_ms}")

    @property
    def distorted(self) -> bool:
        return self.distortion_k1 != 0.0 or self.distortion_k2 != 0.0


@dataclass(frozen=True)
class Exposure:
    """One frame's exposure: time, ms; analogue gain; and the render's scale."""

    exposure_ms: float
    gain: float
    scale: float


_bank: np.ndarray | None = None


def _normal_bank() -> np.ndarray:
    global _bank
    if _bank is None:
        _bank = np.random.default_rng(_BANK_SEED).standard_normal(_BANK_SIZE, dtype=np.float32)
    return _bank


@functools.lru_cache(maxsize=16)
def _gamma_tables(spec: CameraSpec, gain: float) -> tuple[np.ndarray, np.ndarray]:
    """Per linear 8-bit level: mean and standard deviation of the 8-bit gamma
    output (before rounding) under this gain's noise. Cached (read-only
    tables): at gain 1, in good light, every frame has the same ones."""
    x = np.arange(256, dtype=np.float64) / 255.0
    var = (spec.noise ** 2) * (x * gain / spec.full_well_e + (spec.read_noise_e * gain / spec.full_well_e) ** 2)
    var = var + (1.0 / 255.0) ** 2 / 12.0  # the render's own 8-bit quantisation
    z, w = np.polynomial.hermite_e.hermegauss(_HERMITE_NODES)
    w = w / w.sum()
    samples = np.clip(x[:, None] + np.sqrt(var)[:, None] * z[None, :], 0.0, 1.0) ** (1.0 / spec.gamma) * 255.0
    mean = samples @ w
    sd = np.sqrt(np.maximum(((samples - mean[:, None]) ** 2) @ w, 0.0))
    mean_t, sd_t = (mean + 0.5).astype(np.float32), sd.astype(np.float32)  # +0.5: round on the cast
    mean_t.flags.writeable = sd_t.flags.writeable = False
    return mean_t, sd_t


def blur_kernel(blur_px: np.ndarray) -> np.ndarray | None:
    """A normalised line kernel along ``blur_px`` (du, dv), or None under half a pixel."""
    length = float(np.hypot(*blur_px))
    if length < 0.5:
        return None
    half = int(math.ceil(length / 2.0)) + 1
    k = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
    n = 4 * int(math.ceil(length)) + 1
    for s in np.linspace(-0.5, 0.5, n):
        u, v = half + s * blur_px[0], half + s * blur_px[1]
        u0, v0 = int(math.floor(u)), int(math.floor(v))
        fu, fv = u - u0, v - v0
        k[v0, u0] += (1 - fu) * (1 - fv)
        k[v0, u0 + 1] += fu * (1 - fv)
        k[v0 + 1, u0] += (1 - fu) * fv
        k[v0 + 1, u0 + 1] += fu * fv
    return k / k.sum()


def image_flow_px_s(state, camera) -> np.ndarray:
    """Image velocity of the static ground at the principal point, px/s.

    With the camera's velocity v and rate w in camera axes (OpenCV: x right,
    y down, z along the view), a ground point at depth Z seen at the image
    centre moves at (du, dv) = f (-v_x / Z - w_y, -v_y / Z + w_x).
    """
    from harness import frames

    R_WB = frames.R_WB_from_euler(*state.euler_rad)
    R_WC = R_WB @ camera.R_BC
    v_c = R_WC.T @ np.asarray(state.vel_ned_mps, float)
    w_c = camera.R_BC.T @ np.asarray(state.rates_frd_rps, float)
    # depth along the optical axis to the ground plane (z = 0, NED down)
    cos_view = max(0.2, float(R_WC[2, 2]))
    depth_m = max(0.3, -float(state.pos_ned_m[2])) / cos_view
    f = float(camera.K[0, 0])
    return f * np.array([-v_c[0] / depth_m - w_c[1], -v_c[1] / depth_m + w_c[0]])


class Sensor:
    """One camera's sensor state for an episode (or a dataset's frames).

    ``rng``: a numpy Generator (the episode's ``camera`` stream); without one
    the sensor is noise-free whatever ``spec.noise`` says.
    """

    def __init__(self, spec: CameraSpec | None = None, rng: np.random.Generator | None = None):
        self.spec = spec or CameraSpec()
        self.rng = rng
        self.product_ms = 1.0  # exposure x gain, ms: the auto-exposure's state
        self.settled = False
        self.last: Exposure | None = None
        self._work: tuple[np.ndarray, np.ndarray] | None = None  # develop's float32 frames (_work_buffers)

    # --- exposure -----------------------------------------------------------
    def _split(self, product_ms: float) -> tuple[float, float]:
        s = self.spec
        t = min(max(product_ms, s.min_exposure_ms), s.max_exposure_ms)
        g = min(max(product_ms / t, 1.0), s.max_gain)
        return t, g

    def exposure(self, illuminance_lux: float) -> Exposure:
        """This frame's exposure under ``illuminance_lux`` (the scene's)."""
        t, g = self._split(self.product_ms)
        return Exposure(t, g, illuminance_lux / LUX_REF * t / EXPOSURE_REF_MS * g)

    @staticmethod
    def metered(linear_u8: np.ndarray) -> float:
        """The frame's mean linear signal in [0, 1] (every 4th pixel: metering
        needs no more)."""
        return float(linear_u8[::4, ::4].mean()) / 255.0

    def _update(self, mean: float, rate: float) -> None:
        t, g = self._split(self.product_ms)
        p = t * g  # what was actually used (the limits may have clipped it)
        p_new = p * (self.spec.exposure_target / max(mean, 1e-4)) ** rate
        lo = self.spec.min_exposure_ms
        hi = self.spec.max_exposure_ms * self.spec.max_gain
        self.product_ms = min(max(p_new, lo), hi)

    def settle(self, render_linear, illuminance_lux: float, max_frames: int = 6) -> None:
        """Converge the exposure on a scene before the first frame (the camera
        was running before the episode): ``render_linear(scale)`` renders the
        linear frame at a scale."""
        for _ in range(max_frames):
            mean = self.metered(render_linear(self.exposure(illuminance_lux).scale))
            before = self.product_ms
            self._update(mean, 1.0)
            if abs(math.log(self.product_ms / before)) < 0.02:
                break
        self.settled = True

    # --- the frame ------------------------------------------------------------
    def _work_buffers(self, shape: tuple) -> tuple[np.ndarray, np.ndarray]:
        """Two float32 frames kept across frames for develop's arithmetic (a new
        frame-sized array each frame costs its page faults)."""
        buf = self._work
        if buf is None or buf[0].shape != shape:
            buf = self._work = (np.empty(shape, np.float32), np.empty(shape, np.float32))
        return buf

    def develop(self, linear_u8: np.ndarray, exposure: Exposure, flow_px_s: np.ndarray | None = None) -> np.ndarray:
        """The camera's 8-bit output frame from the linear render taken at
        ``exposure``; then auto-exposure meters it for the next frame."""
        s = self.spec
        img = linear_u8
        if s.blur and flow_px_s is not None:
            k = blur_kernel(np.asarray(flow_px_s, float) * exposure.exposure_ms / 1e3)
            if k is not None:
                img = cv2.filter2D(img, -1, k, borderType=cv2.BORDER_REFLECT)
        mean_lut, sd_lut = _gamma_tables(s if self.rng is not None else _noiseless(s), exposure.gain)
        if self.rng is None or s.noise == 0.0:
            out = cv2.LUT(img, np.clip(mean_lut, 0, 255).astype(np.uint8))
        else:
            n = img.size
            bank = _normal_bank()
            off = int(self.rng.integers(0, bank.size - n))
            z = bank[off:off + n].reshape(img.shape)
            out, sd = self._work_buffers(img.shape)
            cv2.LUT(img, mean_lut, dst=out)
            cv2.LUT(img, sd_lut, dst=sd)
            np.multiply(sd, z, out=sd)  # in place: the same sums as out + sd * z, without frame-sized temporaries
            np.add(out, sd, out=out)
            np.clip(out, 0.0, 255.0, out=out)
            out = out.astype(np.uint8)
        if s.exposure == "auto" or not self.settled:
            self._update(self.metered(img), s.ae_rate)
        self.last = exposure
        return out


def _noiseless(spec: CameraSpec) -> CameraSpec:
    import dataclasses

    return dataclasses.replace(spec, noise=0.0)
