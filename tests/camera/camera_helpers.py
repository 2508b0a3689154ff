"""Helpers of the camera tests (poses, sites written to a temporary folder)."""

import numpy as np

from harness.types import VehicleState


def state_at(north_m=0.0, east_m=0.0, alt_m=5.0, roll=0.0, pitch=0.0, yaw=0.0, t_s=0.0) -> VehicleState:
    """A hovering vehicle: position (north, east, altitude) in m, attitude in rad."""
    return VehicleState(t_s, np.array([north_m, east_m, -alt_m], float), np.zeros(3),
                        np.array([roll, pitch, yaw], float), np.zeros(3))


def write_site(tmp_path, text: str, name: str = "site.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def render_digests(site: str, seed: int, poses: list) -> list:
    """Render poses (north, east, alt, roll, pitch, yaw) of a site in this
    process; returns a SHA-256 per image (used in spawn workers)."""
    import hashlib

    from harness.camera.renderer import get_renderer
    from harness.camera.scene import build_scene
    from harness.camera.site import load_site

    r = get_renderer("osmesa")
    sc = build_scene(load_site(site), rng=np.random.default_rng(seed))
    out = []
    for n, e, a, ro, pi, ya in poses:
        f = r.render(sc, state_at(n, e, a, ro, pi, ya))
        out.append((hashlib.sha256(f.image.tobytes()).hexdigest(), f.truth.visible_fraction))
    return out
