"""What a site's carrier is and how it moves: the ``[platform]`` table of a
site file and the campaign's ``platform*``, ``sea_state`` and ``wave_*``
parameters (harness.campaign.params), one dataclass for both.

Units: m, m/s, m/s^2, deg and deg/s as the names say; headings clockwise from
north. ``static`` (the default) is the pad on the ground as every site had it,
flown exactly as before; ``truck`` and ``ship`` put the pad on a moving carrier
(harness.dynamics.carrier, harness.dynamics.platform_motion).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from harness.config import spec_field

PLATFORM_KINDS = ("static", "truck", "ship")
#: Chosen here: a flatbed's top above the road (a 7.5 t truck's 1.2 m) and a
#: 40 m patrol vessel's helideck above the mean sea (3.0 m), where a site gives none.
DEFAULT_SURFACE_HEIGHT_M = {"static": 0.0, "truck": 1.2, "ship": 3.0}
#: Chosen here: what the waves add to a helideck's speed over the ground, at
#: most (the vessel of platform_motion moves its pad at under 2 m/s up to sea
#: state 5), for the stack's speed bound.
SHIP_WAVE_SPEED_MARGIN_MPS = 2.0
#: The fields each moving kind uses (``PlatformSpec.in_effect``).
TRUCK_FIELDS = ("speed_mps", "heading_deg", "turn_rate_dps", "accel_mps2", "max_speed_mps", "surface_height_m")
SHIP_FIELDS = ("speed_mps", "heading_deg", "surface_height_m", "sea_state", "wave_height_m", "wave_period_s",
               "wave_heading_deg")


@dataclass(frozen=True)
class PlatformSpec:
    """The pad's carrier and its motion.

    kind: static | truck | ship. speed_mps: the truck's speed along its path
    at the start, the ship's forward speed. heading_deg: the direction of
    travel at the start, deg clockwise from north. turn_rate_dps: the truck's
    rate of turn (positive clockwise). accel_mps2: the truck's acceleration
    along its path, until max_speed_mps (or a stop). surface_height_m: the
    bed's (deck's) top above the road (the mean sea); None takes the kind's
    DEFAULT_SURFACE_HEIGHT_M. sea_state: WMO sea state 0..6 (its significant
    wave height; the peak period of a fully developed sea), or wave_height_m
    (significant, Hs) with wave_period_s (peak); wave_heading_deg: where the
    waves come from relative to the ship's bow (180: head seas).
    """

    kind: str = spec_field("static", choices=PLATFORM_KINDS, doc="the pad's carrier: static, truck or ship")
    speed_mps: float = spec_field(0.0, lo=0.0, hi=15.0, doc="the carrier's speed at the start, m/s")
    heading_deg: float = spec_field(0.0, lo=-360.0, hi=360.0, doc="direction of travel, deg clockwise from north")
    turn_rate_dps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="the truck's rate of turn, deg/s (clockwise +)")
    accel_mps2: float = spec_field(0.0, lo=-3.0, hi=3.0, doc="the truck's acceleration along its path, m/s^2")
    max_speed_mps: float = spec_field(15.0, lo=0.0, hi=30.0, doc="the truck's speed limit, m/s")
    surface_height_m: float | None = spec_field(None, lo=0.0, hi=20.0,
                                                doc="the bed's or deck's top above the road or sea, m")
    sea_state: int | None = spec_field(None, lo=0, hi=6, doc="WMO sea state (code 3700), 0..6")
    wave_height_m: float | None = spec_field(None, lo=0.0, hi=14.0, doc="significant wave height Hs, m")
    wave_period_s: float | None = spec_field(None, lo=2.0, hi=20.0, doc="peak wave period Tp, s")
    wave_heading_deg: float = spec_field(180.0, lo=-360.0, hi=360.0,
                                         doc="waves from, relative to the bow, deg (180 head seas)")

    def __post_init__(self):
        if self.kind == "ship":
            if self.sea_state is None and self.wave_height_m is None:
                raise ValueError("a ship needs its sea: sea_state (0 for a calm sea) or wave_height_m")
            if self.sea_state is not None and self.wave_height_m is not None:
                raise ValueError("give the sea by sea_state or by wave_height_m (with wave_period_s), not both")

    def in_effect(self) -> PlatformSpec:
        """This spec with what its kind does not use at its defaults: a
        truck has no sea, a ship does not turn or speed up, a static pad does
        not move. So one campaign may sweep the sea state over trucks and
        ships alike, and a truck's row says it had no sea."""
        base = PlatformSpec()
        keep = {"static": (), "truck": TRUCK_FIELDS, "ship": SHIP_FIELDS}[self.kind]
        return dataclasses.replace(base, kind=self.kind, **{f: getattr(self, f) for f in keep})

    @property
    def moving(self) -> bool:
        return self.kind != "static"

    @property
    def speed_bound_mps(self) -> float:
        """An upper bound of the carrier's speed over the ground, m/s (the
        stack's ``carrier_max_speed_mps`` prior): a truck's speed limit, a
        ship's speed plus SHIP_WAVE_SPEED_MARGIN_MPS."""
        if self.kind == "truck":
            return max(self.max_speed_mps, self.speed_mps)
        return self.speed_mps + SHIP_WAVE_SPEED_MARGIN_MPS if self.kind == "ship" else 0.0

    @property
    def surface_m(self) -> float:
        return DEFAULT_SURFACE_HEIGHT_M[self.kind] if self.surface_height_m is None else self.surface_height_m
