"""Shared fixtures of the camera tests: one renderer per test process."""

import os

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import pytest


@pytest.fixture(scope="session")
def renderer():
    from harness.camera.renderer import get_renderer

    return get_renderer("osmesa")
