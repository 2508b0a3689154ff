"""When an episode ends, and how: one ``EpisodeEnd`` after every control step.

The flight's own end rules (harness.dynamics.flight.flight_end: landed,
crashed, flew away, timed out), the airframe touching a solid obstacle, the
stack's abort, and TARGET_LOST (no accepted detection for ``LOST_TIMEOUT_S``
in flight, where the harness sees the stack's estimate). A landing is not yet
an Outcome: on the pad, off it or on an obstacle is decided by the score from
where the CG came to rest (harness.episode.score).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from harness.types import Estimate, FlightPhase, Outcome, Setpoint

LOST_TIMEOUT_S = 10.0
SETTLE_S = 1.0  # simulated after the land detector fires, to see the vehicle at rest


class EndKind(enum.Enum):
    """What the end rules decided after a control step."""

    GO_ON = "go on"  # no rule fired: fly the next control step
    LANDED = "landed"  # at rest on the skids: the score decides on the pad, off it or on an obstacle
    ENDED = "ended"  # any other end: EpisodeEnd.outcome says which


@dataclass(frozen=True)
class EpisodeEnd:
    """The end rules' one answer after a control step: go on, landed (the
    score refines it into LANDED_ON_PAD, LANDED_OFF_PAD or LANDED_ON_OBSTACLE),
    or ended with ``outcome``; ``reason``: why, in words (the row's ``reason``)."""

    kind: EndKind
    outcome: Outcome | None = None  # set exactly when kind is ENDED
    reason: str = ""

    def __post_init__(self):
        if (self.kind is EndKind.ENDED) != (self.outcome is not None):
            raise ValueError(f"an EpisodeEnd of kind {self.kind.name} with outcome {self.outcome!r}")

    @property
    def over(self) -> bool:
        """Whether the episode ends at this step."""
        return self.kind is not EndKind.GO_ON

    @property
    def landed(self) -> bool:
        """At rest on the skids, where exactly is the score's to decide."""
        return self.kind is EndKind.LANDED

    @classmethod
    def ended(cls, outcome: Outcome, reason: str) -> EpisodeEnd:
        return cls(EndKind.ENDED, outcome, reason)


GO_ON = EpisodeEnd(EndKind.GO_ON)


def flight_ends() -> dict:
    """{FlightEnd: the EpisodeEnd's kind and outcome it gives}, every member of
    harness.dynamics.flight.FlightEnd named: an explicit table, so a flight's
    end never becomes an Outcome by an equal string. LANDED and CRASHED end
    the episode after SETTLE_S more (``EndRules``)."""
    from harness.dynamics.flight import FlightEnd

    return {FlightEnd.LANDED: (EndKind.LANDED, None), FlightEnd.CRASHED: (EndKind.ENDED, Outcome.CRASHED),
            FlightEnd.FLEW_AWAY: (EndKind.ENDED, Outcome.FLEW_AWAY),
            FlightEnd.TIMEOUT: (EndKind.ENDED, Outcome.TIMEOUT)}


class EndRules:
    """The episode's end rules, checked after every control step: the
    flight's own (landed and crashed after SETTLE_S more, to see the vehicle
    at rest; flew away; timed out) and TARGET_LOST.

    lost_timeout_s: the TARGET_LOST rule's time without an accepted
    detection, s; None: not judged (an external stack, whose estimate lives
    in its own process: harness.episode.stack)."""

    def __init__(self, timeout_s: float, lost_timeout_s: float | None = LOST_TIMEOUT_S):
        from harness.dynamics.flight import FlightEnd, flight_end

        self.timeout_s, self.settle_until, self.last_seen_t = timeout_s, None, 0.0
        self.lost_timeout_s = lost_timeout_s
        self._flight_end, self._at_rest = flight_end, (FlightEnd.LANDED, FlightEnd.CRASHED)
        self._ends = flight_ends()

    def check(self, flight, t: float, est: Estimate, sp: Setpoint) -> EpisodeEnd:
        """The episode's end after the control step at ``t`` (s), GO_ON while it goes on."""
        if est.accepted:
            self.last_seen_t = t
        contact = flight.obstacle_contact
        if contact is not None:  # at once: the touch is the end, nothing after it is the stack's landing
            return EpisodeEnd.ended(Outcome.CRASHED_OBSTACLE, flight.status.reason)
        if sp.abort and flight.phase is FlightPhase.FLYING:
            return EpisodeEnd.ended(Outcome.ABORTED, f"the stack aborted the landing {flight.nav_state.alt_m:.1f} m up")
        end = self._flight_end(flight, self.timeout_s)
        if end is not None and end[0] in self._at_rest:
            if self.settle_until is None:  # simulate on a little, to see the vehicle at rest
                self.settle_until = t + SETTLE_S
            elif t >= self.settle_until:
                kind, outcome = self._ends[end[0]]
                return EpisodeEnd(kind, outcome, end[1])
        elif end is not None:
            kind, outcome = self._ends[end[0]]
            return EpisodeEnd(kind, outcome, end[1])
        elif self._lost(t) and not sp.land:  # a committed landing needs no target
            return EpisodeEnd.ended(Outcome.TARGET_LOST, f"no accepted detection for {self.lost_timeout_s:.0f} s")
        return GO_ON

    def _lost(self, t: float) -> bool:
        return self.lost_timeout_s is not None and t - self.last_seen_t > self.lost_timeout_s
