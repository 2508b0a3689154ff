"""The verdict: whether an episode succeeded, judged on where and how it came to rest.

A landing succeeds only when the vehicle comes to rest upright on the pad
(or, over a pad an obstacle blocks, when the stack aborts):
the CG at rest over the pad's footprint (``on_pad``), the first skid contact
no faster than ``max_touchdown_mps``, and, where a campaign asks for them, the
CG within ``max_error_m`` of the pad centre and the heading within
``max_heading_deg`` of the pad's axes. Every other outcome (off the pad,
crashed, target lost, timed out, flew away, the stack under test raised) is a
failure. Only a harness error is no verdict at all: it is kept out of every
rate (harness.report.metrics).

A campaign sets the criteria in ``[campaign.success]``; they travel inside each
EpisodeSpec, so a replayed row is judged exactly as the stored one.

The pad margin (``pad_margin_m``) is the signed distance of the CG at rest from the
pad's edge, m: positive inside the footprint, negative outside; it says how
close a landing came to failing (or to succeeding). ``robustness_margin``
combines it with the margins of the other criteria into the one number the
failure search (harness.search) minimises: negative exactly on a failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from harness.config import spec_field
from harness.types import Outcome

#: Chosen here (the paper gives none): the dynamics already call a first
#: contact faster than 1.0 m/s a crash (harness.dynamics.flight), so the
#: default touchdown limit adds nothing beyond it; a campaign may tighten it.
DEFAULT_MAX_TOUCHDOWN_MPS = 1.0


@dataclass(frozen=True)
class SuccessCriteria:
    """What a successful landing is (``[campaign.success]``).

    on_pad: the CG at rest must lie over the pad's footprint (true by default;
    false judges a landing anywhere, the lenient judge, only when asked for).
    max_error_m: optional limit on the CG's horizontal distance at rest from
    the pad centre, m (on top of on_pad).
    max_touchdown_mps: limit on the vertical speed at first skid contact, m/s.
    max_heading_deg: optional limit on the heading error to the pad's axes,
    folded by 90 degrees (0..45), deg.
    max_relative_touchdown_mps: optional limit on the speed at first skid
    contact relative to what was touched, all three axes, m/s: on a moving
    carrier the skids' slide over the deck as well as their descent onto it.
    """

    on_pad: bool = spec_field(True, doc="the CG at rest must lie over the pad's footprint")
    max_error_m: float | None = spec_field(None, lo=0.0, lo_open=True, doc="limit on the landing error, m")
    max_touchdown_mps: float = spec_field(DEFAULT_MAX_TOUCHDOWN_MPS, lo=0.0, lo_open=True,
                                          doc="limit on the touchdown vertical speed, m/s")
    max_heading_deg: float | None = spec_field(None, lo=0.0, hi=45.0, lo_open=True,
                                               doc="limit on the heading error to the pad's axes, deg")
    max_relative_touchdown_mps: float | None = spec_field(
        None, lo=0.0, lo_open=True, since="moving platforms",
        doc="limit on the speed at first contact relative to the surface touched (3-D), m/s")


def pad_margin_m(pos_ned_m, pad_corners_ned_m) -> float:
    """Signed distance of the CG (north, east) from the pad's edge, m: > 0 inside."""
    poly = np.ascontiguousarray(np.asarray(pad_corners_ned_m, np.float32)[:, :2]).reshape(-1, 1, 2)
    return float(cv2.pointPolygonTest(poly, (float(pos_ned_m[0]), float(pos_ned_m[1])), True))


def landed_outcome(margin_m: float) -> Outcome:
    """At rest on the skids: on the pad (the CG over its footprint, edge included) or off it."""
    return Outcome.LANDED_ON_PAD if margin_m >= 0.0 else Outcome.LANDED_OFF_PAD


def judge(
    outcome: Outcome,
    criteria: SuccessCriteria,
    landing_error_m: float | None = None,
    touchdown_speed_mps: float | None = None,
    heading_error_rad: float | None = None,
    relative_touchdown_mps: float | None = None,
    pad_blocked: bool = False,
) -> tuple[bool, str]:
    """(success, why not): the verdict of one episode; why not is "" on success.

    pad_blocked: an obstacle stands on the pad (harness.episode.score.pad_blocked):
    then aborting is right, and so is a landing on a clear part of the pad
    (one on the obstacle's top is LANDED_ON_OBSTACLE, a touch CRASHED_OBSTACLE);
    over a clear pad an abort is a failure.

    touchdown_speed_mps: vertical speed at first contact relative to the
    surface touched, m/s, down positive. heading_error_rad: already folded
    into 0..pi/4. relative_touchdown_mps: the speed at first contact relative
    to the surface touched, m/s.
    """
    if outcome is Outcome.ABORTED:
        return (True, "") if pad_blocked else (False, "aborted over a clear pad")
    if not outcome.landed:
        return False, outcome.lower().replace("_", " ")
    if criteria.on_pad and outcome is not Outcome.LANDED_ON_PAD:
        return False, "landed off the pad"
    err = math.nan if landing_error_m is None else float(landing_error_m)
    if criteria.max_error_m is not None and not err <= criteria.max_error_m:
        return False, f"landing error {err:.2f} m over the {criteria.max_error_m:g} m limit"
    vz = math.nan if touchdown_speed_mps is None else float(touchdown_speed_mps)
    if not vz <= criteria.max_touchdown_mps:
        return False, f"touchdown at {vz:.2f} m/s, over the {criteria.max_touchdown_mps:g} m/s limit"
    if criteria.max_heading_deg is not None:
        hdg = math.degrees(abs(heading_error_rad)) if heading_error_rad is not None else math.nan
        if not hdg <= criteria.max_heading_deg:
            return False, f"heading error {hdg:.1f} deg over the {criteria.max_heading_deg:g} deg limit"
    if criteria.max_relative_touchdown_mps is not None:
        rel = math.nan if relative_touchdown_mps is None else float(relative_touchdown_mps)
        if not rel <= criteria.max_relative_touchdown_mps:
            return False, (f"touchdown at {rel:.2f} m/s relative to the surface, over the "
                           f"{criteria.max_relative_touchdown_mps:g} m/s limit")
    return True, ""


#: Chosen here: the robustness margin of an episode that did not come to rest
#: (crashed, target lost, timed out, flew away, the stack raised). Below every
#: landed margin a campaign can produce (start offsets are within 20 m,
#: StartSpec), so a failure search ranks these worst; rank-based samplers
#: (TPE) use only the order.
NOT_LANDED_MARGIN = -100.0
#: Chosen here: how many degrees of heading margin weigh as one unit (1 m of
#: pad margin, 1 m/s of touchdown margin): 10 deg, the README's example limit.
HEADING_MARGIN_DEG_PER_UNIT = 10.0
#: Chosen here: the margin of a landing called off the pad whose recorded pad
#: margin is not below zero (or missing): just below zero, so the sign still
#: follows the verdict; 1 micrometre is far below any figure that matters.
OFF_PAD_MIN_MARGIN_M = 1e-6


def robustness_margin(row: dict, criteria: SuccessCriteria) -> float:
    """How far an episode was from failing: negative exactly when ``judge``
    calls it a failure, growing with the distance from failing.

    The smallest of the margins of each criterion the campaign sets, each in
    its own unit (m, m/s; the heading's divided by
    HEADING_MARGIN_DEG_PER_UNIT): ``pad_margin_m`` (with ``on_pad``),
    ``max_error_m - landing_error_m``, ``max_touchdown_mps -
    touchdown_speed_mps``, ``max_heading_deg - heading error``,
    ``max_relative_touchdown_mps - relative_touchdown_mps``. An episode
    that did not land scores NOT_LANDED_MARGIN (an abort 0 over a blocked
    pad, where it is right); a harness error has no
    verdict and no margin (nan). One definition beside the verdict, so the
    failure search (harness.search) minimises exactly what the verdict
    judges.
    """
    outcome = Outcome(row["outcome"])
    if outcome is Outcome.HARNESS_ERROR:
        return math.nan
    if outcome is Outcome.ABORTED:  # right exactly where the pad was blocked: at the line either way
        return 0.0 if row.get("pad_blocked") else NOT_LANDED_MARGIN
    if not outcome.landed:
        return NOT_LANDED_MARGIN

    def num(key: str) -> float:
        v = row.get(key)
        return math.nan if v is None else float(v)

    terms = [criteria.max_touchdown_mps - num("touchdown_speed_mps")]
    if criteria.on_pad:
        pad = num("pad_margin_m")
        # the outcome is the verdict's own word on the pad; the margin only says how far
        if outcome is Outcome.LANDED_OFF_PAD:
            terms.append(pad if pad < 0.0 else -OFF_PAD_MIN_MARGIN_M)
        else:
            terms.append(pad if pad >= 0.0 else 0.0)
    if criteria.max_error_m is not None:
        terms.append(criteria.max_error_m - num("landing_error_m"))
    if criteria.max_heading_deg is not None:
        hdg = math.degrees(abs(num("heading_error_rad")))
        terms.append((criteria.max_heading_deg - hdg) / HEADING_MARGIN_DEG_PER_UNIT)
    if criteria.max_relative_touchdown_mps is not None:
        terms.append(criteria.max_relative_touchdown_mps - num("relative_touchdown_mps"))
    if any(not math.isfinite(t) for t in terms):
        return NOT_LANDED_MARGIN  # the verdict fails a missing figure (nan <= limit is false)
    return float(min(terms))
