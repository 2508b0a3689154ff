
import pytest

from harness import plugins
from harness.config import ConfigError


class NotADetector:
    needs_image = False

    def reset(self, ctx):
        pass


def test_builtin_names_resolve_to_real_classes():
    for role, table in plugins.BUILTIN.items():
        for name in table:
            cls = plugins.resolve_class(role, name)
            assert all(callable(getattr(cls, m)) for m in plugins._METHODS[role])


def test_bad_plugins_are_one_clear_error(monkeypatch):
    monkeypatch.syspath_prepend(str(__import__("pathlib").Path(__file__).parent))
    with pytest.raises(ConfigError, match=r"s.toml: detector: cannot import 'nope_pkg.mod:Det'"):
        plugins.resolve_class("detector", "nope_pkg.mod:Det", source="s.toml", path="detector")
    with pytest.raises(ConfigError, match=r"module 'test_plugins' has no 'Missing'"):
        plugins.resolve_class("detector", "test_plugins:Missing", source="s.toml", path="detector")
    with pytest.raises(ConfigError, match=r"'test_plugins:NotADetector' is not a detector: it lacks detect\(\)"):
        plugins.resolve_class("detector", "test_plugins:NotADetector", source="s.toml", path="detector")
    with pytest.raises(ConfigError, match=r"unknown detector 'frcn'"):
        plugins.resolve_class("detector", "frcn")


def test_plugin_options_are_validated():
    with pytest.raises(ConfigError, match=r"s.toml: detector_options.noise: unknown key \(did you mean 'noise_px'\?\)"):
        plugins.build("detector", "oracle", {"noise": 1.0}, source="s.toml", path="detector")
    with pytest.raises(ConfigError, match=r"detector_options.dropout: out of range"):
        plugins.build("detector", "oracle", {"dropout": 2.0}, source="s.toml", path="detector")
    with pytest.raises(ConfigError, match=r"takes no options"):
        plugins.build("estimator", "passthrough", {"x": 1}, source="s.toml", path="estimator")
    det = plugins.build("detector", "oracle", {"noise_px": 0.5}, source="s.toml", path="detector")
    assert det.needs_image is False
    # the option reaches what the detector does: its corners scatter about the truth by 0.5 px,
    # not by the default 1 px; the options not given keep their defaults (no dropout: every frame)
    assert _corner_scatter(det) == pytest.approx(0.5, rel=0.1)
    assert _corner_scatter(plugins.build("detector", "oracle", {}, source="s.toml", path="detector")) == \
        pytest.approx(1.0, rel=0.1)


def _corner_scatter(det, frames: int = 300) -> float:
    """The std of a reference detector's corners about the truth, px, over
    ``frames`` frames of a pad wholly in view (every frame must give one)."""
    import numpy as np

    from harness.frames import R_BC_DOWN, intrinsics
    from harness.plugins import EpisodeContext, Priors, ReferenceView
    from harness.seeding import Streams
    from harness.types import CameraModel, Frame, FrameTruth, NavState, VehicleState

    cam = CameraModel(640, 480, intrinsics(640, 480, 1.0), R_BC_DOWN, np.zeros(3))
    corners = np.array([[300.0, 200.0], [340.0, 200.0], [340.0, 240.0], [300.0, 240.0]])
    truth = FrameTruth(corners, np.array([300.0, 200.0, 340.0, 240.0]), np.array([300.0, 200.0, 340.0, 240.0]), 1.0, 1.0)
    state = VehicleState(0.0, np.array([0.0, 0.0, -5.0]), np.zeros(3), np.zeros(3), np.zeros(3))
    view = ReferenceView(truth, NavState.from_truth(state), state, np.zeros((4, 3)))
    det.reset(EpisodeContext(cam, 0.05, Streams.from_seed(1), Priors("test", {})))
    err = [det.detect(Frame(0.05 * k, None, cam), view).corners_px - corners for k in range(frames)]
    return float(np.std(err))
