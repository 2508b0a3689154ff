"""The camera's sensor (harness.camera.sensor): auto-exposure, noise, blur, gamma."""

import numpy as np
import pytest
from camera_helpers import state_at

from harness.camera.scene import build_scene
from harness.camera.sensor import CameraSpec, Exposure, Sensor, blur_kernel, image_flow_px_s
from harness.camera.site import load_site


def _scene(level, site="L3"):
    return build_scene(load_site(site), illumination=level, rng=np.random.default_rng(0))


def _temporal_noise(renderer, sc, st, seed=1) -> float:
    """Frame-to-frame noise of a still view, grey levels rms."""
    sensor = Sensor(CameraSpec(blur=False), np.random.default_rng(seed))
    a = renderer.render(sc, st, sensor).image.astype(float)
    b = renderer.render(sc, st, sensor).image.astype(float)
    return float((a - b).std() / np.sqrt(2.0))


def test_auto_exposure_holds_the_grey_level_and_dim_light_is_noisier(renderer):
    st = state_at(alt_m=6.0)
    dim, bright = _scene(2), _scene(9)
    m_dim = renderer.render(dim, st, Sensor(CameraSpec(), np.random.default_rng(0))).image.mean()
    m_bright = renderer.render(bright, st, Sensor(CameraSpec(), np.random.default_rng(0))).image.mean()
    assert max(m_dim, m_bright) / min(m_dim, m_bright) < 1.6, (m_dim, m_bright)
    n_dim, n_bright = _temporal_noise(renderer, dim, st), _temporal_noise(renderer, bright, st)
    assert n_dim > 1.5 * n_bright, (n_dim, n_bright)
    # the linear light differs 70-fold; without auto-exposure the frames would too
    fixed = Sensor(CameraSpec(exposure="fixed"))
    lo = renderer.render(dim, st, fixed).image.mean()
    hi = renderer.render(bright, st, fixed).image.mean()
    assert hi > 2.0 * lo


def test_auto_exposure_lags_a_change_of_light(renderer):
    st = state_at(alt_m=6.0)
    sensor = Sensor(CameraSpec(blur=False))
    settled = renderer.render(_scene(3), st, sensor).image.mean()
    bright = _scene(8)
    means = [renderer.render(bright, st, sensor).image.mean() for _ in range(15)]
    assert means[0] > 1.5 * settled  # the first frames after the change are overexposed
    assert abs(means[-1] - settled) < 0.1 * settled  # and it settles again
    assert all(b <= a + 0.5 for a, b in zip(means, means[1:]))  # monotonically, no overshoot


def test_exposure_lengthens_first_then_raises_gain():
    s = Sensor(CameraSpec())
    s.product_ms = 4.0
    e = s.exposure(10_000.0)
    assert (e.exposure_ms, e.gain) == (4.0, 1.0)
    s.product_ms = 40.0
    e = s.exposure(10_000.0)
    assert e.exposure_ms == 10.0 and e.gain == pytest.approx(4.0)
    assert e.scale == pytest.approx(10_000.0 / 100_000.0 * 10.0 * 4.0)


def test_noise_grows_with_gain_and_follows_the_seed():
    lin = np.full((48, 64, 3), 40, np.uint8)
    lo = Sensor(CameraSpec(), np.random.default_rng(3)).develop(lin, Exposure(1.0, 1.0, 1.0))
    hi = Sensor(CameraSpec(), np.random.default_rng(3)).develop(lin, Exposure(10.0, 16.0, 1.0))
    again = Sensor(CameraSpec(), np.random.default_rng(3)).develop(lin, Exposure(10.0, 16.0, 1.0))
    assert hi.astype(float).std() > 3.0 * lo.astype(float).std()
    assert np.array_equal(hi, again)
    # the gamma curve lifts the dark linear level; the mean survives the noise
    clean = Sensor(CameraSpec(noise=0.0)).develop(lin, Exposure(1.0, 1.0, 1.0))
    assert clean.std() == 0 and abs(float(hi.mean()) - float(clean.mean())) < 2.0
    assert clean.mean() == pytest.approx(255.0 * (40 / 255.0) ** (1 / 2.2), abs=1.0)


def test_motion_blur_follows_the_vehicles_motion(renderer):
    sc = _scene(5, "L1")
    still = state_at(alt_m=3.0)
    import dataclasses

    moving = dataclasses.replace(still, rates_frd_rps=np.array([0.0, 1.5, 0.0]))
    flow = image_flow_px_s(moving, renderer.camera)
    assert abs(flow[1]) > 5 * abs(flow[0])  # pitching (about body y = camera x) moves the image along v

    def sharpness(state):
        sensor = Sensor(CameraSpec(noise=0.0, exposure="fixed", max_exposure_ms=10.0, min_exposure_ms=10.0))
        g = renderer.render(sc, state, sensor).image.mean(axis=2)
        return np.abs(np.diff(g, axis=0)).mean(), np.abs(np.diff(g, axis=1)).mean()

    (sv, su), (mv, mu) = sharpness(still), sharpness(moving)
    assert mv < 0.8 * sv  # blurred
    assert mv / mu < 0.7 * (sv / su)  # along v more than across it
    k = blur_kernel(np.array([0.0, 6.0]))
    assert k.sum() == pytest.approx(1.0) and k.shape[0] >= 7
    assert blur_kernel(np.array([0.2, 0.1])) is None
