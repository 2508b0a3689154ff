"""The light on a site: illumination level -> illuminance, and the scene's relative Light.

Illumination 1 (very dark) .. 10 (full sun) is the light on the site as an
illuminance, lux(L) = 400 * 250 ** ((L - 1) / 9): 400 lx at 1 (a dark
overcast day), 1.85x per step, 100 klx at 10 (full sun) -- chosen here to span
the eight stops a landing camera meets outdoors. The scene's Light is
relative (1.0 on flat ground) and split between sky (ambient) and sun: the
sun's share grows from 30 % at level 1 (overcast, soft light) to 80 % at 10
(clear sky, hard shading and shadows where the site casts them) -- chosen
here. The renderer draws albedo * relative light * the exposure scale that
the camera's auto-exposure chose (harness.camera.sensor), clipped at 1 (a
saturated pixel); the sensor adds blur, noise and gamma. So dim light gives
noisy, low-contrast frames and bright light a well-exposed one, not a white
image.

Frames: the sun's direction is a unit vector in world NED (the direction the
light travels, so pointing down); angles in degrees at the interface
(elevation above the horizon, azimuth clockwise from north).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.config import ConfigError

# chosen here (module docstring): the illuminance of each level and the sun's share of the light
LUX_LEVEL_1, LUX_LEVEL_10 = 400.0, 100_000.0
SUN_SHARE_LEVEL_1, SUN_SHARE_LEVEL_10 = 0.3, 0.8


def illuminance_lux(illumination: float) -> float:
    """The site's illuminance at an illumination level 1..10, lux."""
    return LUX_LEVEL_1 * (LUX_LEVEL_10 / LUX_LEVEL_1) ** ((float(illumination) - 1.0) / 9.0)


def sun_share(illumination: float) -> float:
    """The sun's share (0..1) of the light on flat ground at a level 1..10; the sky has the rest."""
    return SUN_SHARE_LEVEL_1 + (SUN_SHARE_LEVEL_10 - SUN_SHARE_LEVEL_1) * (illumination - 1.0) / 9.0


@dataclass
class Light:
    """Scene light, relative: ambient_rgb (sky irradiance per channel) plus the
    sun (direction of travel in NED, unit, pointing down-ish; intensity) sum
    to 1.0 on flat ground. illuminance_lux is the absolute level the camera's
    exposure works against."""

    illumination: float
    ambient_rgb: np.ndarray
    sun_dir_ned: np.ndarray
    sun_intensity: float
    shadows: bool = False
    illuminance_lux: float = 0.0


def light_for(illumination: float, sun_elevation_deg: float, sun_azimuth_deg: float, shadows: bool = False) -> Light:
    """The illumination-level mapping of the module docstring."""
    if not 1.0 <= illumination <= 10.0:
        raise ConfigError("<scene>", "illumination", f"out of range: {illumination!r} (must be in 1..10)")
    sun = sun_share(illumination)
    el, az = math.radians(sun_elevation_deg), math.radians(sun_azimuth_deg)
    to_sun = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])
    return Light(float(illumination), np.full(3, 1.0 - sun), -to_sun, sun / math.sin(el), shadows,
                 illuminance_lux(illumination))
