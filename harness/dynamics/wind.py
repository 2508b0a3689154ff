"""Wind spec: steady wind, a 1-cos gust and turbulence.

Frames and units: speeds in m/s; ``from_deg`` is the meteorological direction
the wind blows FROM, clockwise from north (a wind from 270 blows towards east).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from harness.config import spec_field

TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")
WIND_PROFILES = ("log", "power", "uniform")


@dataclass(frozen=True)
class WindSpec:
    """Steady wind, optional 1-cos gust, optional turbulence.

    speed_mps: mean wind speed at ref_height_m, m/s.
    profile: how the mean wind falls towards the ground: "log" (the neutral
    surface layer's log law, u(h) = u_ref ln(h / z0) / ln(h_ref / z0) with
    z0 = roughness_m), "power" (u_ref (h / h_ref) ** power_exponent) or
    "uniform" (the same at every height). Heights are of the vehicle's CG
    above the ground; below MIN_PROFILE_HEIGHT_M the wind is that height's.
    from_deg: direction the wind blows from, deg clockwise from north.
    turbulence: Milspec/Tustin intensity level; needs speed_mps > 0
    (JSBSim's turbulence scales with the mean wind).
    gust_mps: peak of a 1-cos gust along the mean wind direction, m/s.
    gust_start_s, gust_duration_s: when the gust starts and how long it lasts, s.
    """

    speed_mps: float = spec_field(0.0, lo=0.0, hi=15.0, doc="mean wind speed, m/s")
    from_deg: float = spec_field(0.0, lo=0.0, hi=360.0, doc="wind from, deg clockwise from north")
    turbulence: str = spec_field("none", choices=TURBULENCE_LEVELS, doc="turbulence level")
    gust_mps: float = spec_field(0.0, lo=0.0, hi=10.0, doc="1-cos gust peak, m/s")
    gust_start_s: float = spec_field(10.0, lo=0.0, doc="gust start, s")
    gust_duration_s: float = spec_field(2.0, lo=0.0, lo_open=True, doc="gust duration, s")
    # chosen here: a log law from the 10 m of a standard anemometer mast over
    # open flat ground with short grass (roughness length 0.03 m, Davenport's
    # "open" class); the power law's 1/7 is the classic neutral exponent
    profile: str = spec_field("log", choices=WIND_PROFILES, doc="mean wind profile with height")
    ref_height_m: float = spec_field(10.0, lo=0.5, hi=100.0, doc="height of speed_mps, m")
    roughness_m: float = spec_field(0.03, lo=0.0001, hi=2.0, doc="log-law roughness length, m")
    power_exponent: float = spec_field(1.0 / 7.0, lo=0.0, hi=1.0, doc="power-law exponent")

    def __post_init__(self):
        # JSBSim's Dryden/Tustin turbulence is a frozen field the vehicle flies
        # through at the mean wind's speed: without a mean wind a hovering
        # vehicle feels none. Asking for it is an error, not a silent calm.
        if self.turbulence != "none" and self.speed_mps <= 0.0:
            raise ValueError(f"turbulence {self.turbulence!r} needs a mean wind (speed_mps > 0): "
                             "JSBSim's turbulence moves with the mean wind")


#: chosen here: the lowest height the profile is evaluated at, m (a resting
#: vehicle's CG is about 0.17 m up; the log law is meaningless near z0)
MIN_PROFILE_HEIGHT_M = 0.1


def profile_factor(wind: WindSpec, height_m: float) -> float:
    """Mean wind at ``height_m`` above the ground over the wind at the
    reference height (1 at ref_height_m; never negative)."""
    if wind.profile == "uniform":
        return 1.0
    h = max(float(height_m), MIN_PROFILE_HEIGHT_M)
    if wind.profile == "power":
        return (h / wind.ref_height_m) ** wind.power_exponent
    z0 = wind.roughness_m
    return max(0.0, math.log(max(h, z0) / z0) / math.log(wind.ref_height_m / z0))
