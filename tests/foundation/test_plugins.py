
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
    assert det.options.noise_px == 0.5 and det.needs_image is False
