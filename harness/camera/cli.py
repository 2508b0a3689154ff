"""``harness scenes list`` and ``harness scenes render SITE --out DIR``.

``render`` writes sample frames of a site (straight above, offset, tilted and
yawed, low) as PNGs with the ground truth drawn over them by the episode's one
overlay drawer (harness.episode.media.overlay): the projected pad outline
(corner 0, front-left, marked), the clipped box, and the in-frame and visible
fractions; plus a ``truth.json`` with the numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import click
import cv2
import numpy as np

from harness.errors import HarnessError


@click.group("scenes")
def scenes_cmd():
    """Landing sites: list them, render sample frames with their ground truth."""


@scenes_cmd.command("list")
def list_cmd():
    """The sites in scenes/ with their pad, ground and light."""
    from harness.camera.site import list_sites, load_site

    rows = [("site", "pad", "size (m)", "ground", "illumination", "around the pad", "description")]
    for name in list_sites():
        s = load_site(name)
        p = s.pad
        extra = []
        if s.distractors:
            extra.append(f"{len(s.distractors)} objects")
        if s.clutter:
            extra.append(f"{s.clutter} clutter")
        if s.occluders:
            extra.append(f"{len(s.occluders)} occluders")
        rows.append((name, p.kind, f"{p.length_m:4.2f} x {p.width_m:4.2f}", s.ground, f"{s.illumination:g}",
                     ", ".join(extra) or "-", s.description))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    for r in rows:
        click.echo("  ".join(v.ljust(w) for v, w in zip(r, widths)) + "  " + r[-1])


def sample_states(alt_m: float):
    """(label, VehicleState) sample poses around the site origin."""
    from harness.types import VehicleState

    def st(n, e, a, roll=0.0, pitch=0.0, yaw=0.0):
        return VehicleState(0.0, np.array([n, e, -a]), np.zeros(3), np.array([roll, pitch, yaw]), np.zeros(3))

    return [
        ("above", st(0.0, 0.0, alt_m)),
        ("offset", st(0.25 * alt_m, -0.2 * alt_m, alt_m, yaw=0.5)),
        ("tilted", st(-0.1 * alt_m, 0.1 * alt_m, alt_m, roll=0.15, pitch=-0.1, yaw=-1.0)),
        ("low", st(0.0, 0.0, max(1.0, 0.35 * alt_m), yaw=math.radians(30))),
    ]


@scenes_cmd.command("render")
@click.argument("site")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Folder for the PNGs.")
@click.option("--alt", "alt_m", default=8.0, show_default=True, type=float, help="Altitude above ground, m.")
@click.option("--illumination", type=float, default=None, help="1..10; default: the site's own.")
@click.option("--occlusion", type=float, default=0.0, show_default=True, help="Extra occluder share, 0..0.9.")
@click.option("--seed", default=0, show_default=True, type=int, help="Scene seed (textures, placement).")
@click.option("--gl", "backend", type=click.Choice(["osmesa", "egl"]), default=None,
              help="GL backend (default: $HARNESS_GL or osmesa).")
@click.option("--hfov", "hfov_deg", default=60.0, show_default=True, type=float, help="Horizontal FOV, deg.")
def render_cmd(site, out_dir, alt_m, illumination, occlusion, seed, backend, hfov_deg):
    """Render sample frames of SITE with the ground truth drawn over them."""
    from harness.camera.renderer import get_renderer
    from harness.camera.scene import build_scene
    from harness.camera.site import load_site
    from harness.episode.media import overlay
    from harness.seeding import Streams

    if not 0.5 <= alt_m <= 100.0:
        raise HarnessError(f"--alt must be in 0.5..100 m, got {alt_m}")
    spec = load_site(site)
    scene = build_scene(spec, illumination=illumination, occlusion=occlusion,
                        rng=Streams.from_seed(seed).rng("texture"), platform=spec.platform)  # a carrier at t = 0
    r = get_renderer(backend, hfov_deg=hfov_deg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = {}
    for label, st in sample_states(alt_m):
        f = r.render(scene, st)
        img = overlay(f.image, f.truth, label=label, truth_details=True)
        path = out / f"{spec.name}_{label}.png"
        cv2.imwrite(str(path), img[..., ::-1])
        t = f.truth
        rows[label] = {
            "alt_m": st.alt_m, "pos_ned_m": st.pos_ned_m.tolist(), "euler_rad": st.euler_rad.tolist(),
            "corners_px": t.corners_px.tolist(), "bbox_xyxy": t.bbox_xyxy.tolist(),
            "bbox_clipped_xyxy": None if t.bbox_clipped_xyxy is None else t.bbox_clipped_xyxy.tolist(),
            "in_frame_fraction": t.in_frame_fraction, "visible_fraction": t.visible_fraction,
        }
        click.echo(f"{path}  in frame {t.in_frame_fraction:.3f}  visible {t.visible_fraction:.3f}")
    (out / f"{spec.name}_truth.json").write_text(json.dumps(rows, indent=1))
