"""Wind spec: steady wind, a 1-cos gust and turbulence.

Frames and units: speeds in m/s; ``from_deg`` is the meteorological direction
the wind blows FROM, clockwise from north (a wind from 270 blows towards east).
"""

from __future__ import annotations

from dataclasses import dataclass

from harness.config import spec_field

TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")


@dataclass(frozen=True)
class WindSpec:
    """Steady wind, optional 1-cos gust, optional turbulence.

    speed_mps: mean wind speed at 10 m (the vehicle flies below it), m/s.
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

    def __post_init__(self):
        # JSBSim's Dryden/Tustin turbulence is a frozen field the vehicle flies
        # through at the mean wind's speed: without a mean wind a hovering
        # vehicle feels none. Asking for it is an error, not a silent calm.
        if self.turbulence != "none" and self.speed_mps <= 0.0:
            raise ValueError(f"turbulence {self.turbulence!r} needs a mean wind (speed_mps > 0): "
                             "JSBSim's turbulence moves with the mean wind")
