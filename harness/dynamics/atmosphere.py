"""Wind in JSBSim from a WindSpec: steady wind, a 1-cos gust, turbulence.

Frames and units: NED, m/s. ``WindSpec.from_deg`` is where the wind blows
FROM (meteorological, deg clockwise from north), so the air moves towards
``from_deg + 180``.

- Mean wind: ``atmosphere/wind-north-fps`` / ``wind-east-fps``, set every
  control step to the wind at the vehicle's height on the WindSpec's profile
  (log law by default), so the wind falls as the vehicle descends.
- Gust: JSBSim's cosine gust with equal ramp-up and ramp-down halves and no
  steady part, i.e. ``v(t) = gust_mps * (1 - cos(2 pi (t - t0) / T)) / 2`` for
  ``t0 <= t <= t0 + T``, along the mean wind direction (along ``from_deg`` when
  there is no mean wind). It is started by the caller at ``gust_start_s``.
- Turbulence: JSBSim's Milspec Dryden model (``atmosphere/turb-type`` 3),
  seeded with ``atmosphere/randomseed`` from the episode's "turbulence"
  stream. Below 1000 ft its intensity is set by the wind speed at 20 ft
  (sigma_w = 0.1 W20); we set W20 to the mean wind times a level factor
  (TURBULENCE_W20_FACTOR), so turbulence scales with the wind as it does
  near the ground. JSBSim's Dryden turbulence is frozen (zero) at zero
  airspeed, so a hovering vehicle in calm air would feel none: turbulence
  without a mean wind is refused with a HarnessError rather than silently
  giving calm air.
"""

from __future__ import annotations

import math

from harness import frames
from harness.dynamics.wind import WindSpec, profile_factor
from harness.errors import HarnessError

#: JSBSim atmosphere/turb-type: 3 = Milspec (Dryden spectrum, MIL-F-8785C), 4 = Tustin.
TURBULENCE_MODEL = 3
#: W20 = factor * mean wind speed, by level.
TURBULENCE_W20_FACTOR = {"light": 0.5, "moderate": 1.0, "severe": 2.0}
#: Milspec probability-of-exceedance index (used by JSBSim above 2000 ft only).
TURBULENCE_SEVERITY = {"light": 3, "moderate": 4, "severe": 6}
_GUST_FRAME_LOCAL_NED = 3
#: the height of the Milspec model's reference wind (20 ft), m
W20_HEIGHT_M = frames.ft_to_m(20.0)


def wind_to_ned(wind: WindSpec, height_m: float | None = None) -> tuple[float, float]:
    """Mean wind velocity (north, east), m/s: the direction the air moves to;
    at ``height_m`` above the ground on the wind's profile, else at its
    reference height."""
    a = math.radians(wind.from_deg)
    u = wind.speed_mps * (1.0 if height_m is None else profile_factor(wind, height_m))
    return -u * math.cos(a), -u * math.sin(a)


def set_mean_wind(fdm, wind: WindSpec, height_m: float, frame_vel_ned_mps=None) -> None:
    """The mean wind at the vehicle's height (called every control step: the
    profile makes the wind fall as the vehicle descends). ``frame_vel_ned_mps``:
    the velocity of the frame JSBSim flies in on a moving carrier
    (harness.dynamics.carrier); the air moves relative to it at the wind less it."""
    vn, ve = wind_to_ned(wind, height_m)
    if frame_vel_ned_mps is not None:
        fn, fe, fd = frame_vel_ned_mps
        vn, ve = vn - fn, ve - fe
        fdm["atmosphere/wind-down-fps"] = frames.m_to_ft(-fd)
    fdm["atmosphere/wind-north-fps"] = frames.m_to_ft(vn)
    fdm["atmosphere/wind-east-fps"] = frames.m_to_ft(ve)


def configure_wind(fdm, wind: WindSpec, turbulence_seed: int) -> None:
    """Set steady wind, turbulence and the (not yet started) gust on a loaded FGFDMExec."""
    if wind.turbulence != "none" and wind.speed_mps <= 0.0:
        raise HarnessError(
            f"turbulence {wind.turbulence!r} needs a mean wind (speed_mps > 0): JSBSim's Dryden "
            "turbulence is frozen at zero airspeed, so a hovering vehicle would feel none"
        )
    vn, ve = wind_to_ned(wind)
    fdm["atmosphere/wind-north-fps"] = frames.m_to_ft(vn)
    fdm["atmosphere/wind-east-fps"] = frames.m_to_ft(ve)
    fdm["atmosphere/wind-down-fps"] = 0.0
    fdm["atmosphere/randomseed"] = int(turbulence_seed)
    if wind.turbulence == "none":
        fdm["atmosphere/turb-type"] = 0
    else:
        fdm["atmosphere/turb-type"] = TURBULENCE_MODEL
        w20 = TURBULENCE_W20_FACTOR[wind.turbulence] * wind.speed_mps * profile_factor(wind, W20_HEIGHT_M)
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = frames.m_to_ft(w20)
        fdm["atmosphere/turbulence/milspec/severity"] = TURBULENCE_SEVERITY[wind.turbulence]
    if wind.gust_mps > 0.0:
        a = math.radians(wind.from_deg)
        fdm["atmosphere/cosine-gust/startup-duration-sec"] = wind.gust_duration_s / 2.0
        fdm["atmosphere/cosine-gust/steady-duration-sec"] = 0.0
        fdm["atmosphere/cosine-gust/end-duration-sec"] = wind.gust_duration_s / 2.0
        fdm["atmosphere/cosine-gust/magnitude-ft_sec"] = frames.m_to_ft(wind.gust_mps)
        fdm["atmosphere/cosine-gust/frame"] = _GUST_FRAME_LOCAL_NED
        fdm["atmosphere/cosine-gust/X-velocity-ft_sec"] = -math.cos(a)
        fdm["atmosphere/cosine-gust/Y-velocity-ft_sec"] = -math.sin(a)
        fdm["atmosphere/cosine-gust/Z-velocity-ft_sec"] = 0.0


def start_gust(fdm) -> None:
    fdm["atmosphere/cosine-gust/start"] = 1
