"""The end rules' one answer (EpisodeEnd), the flight's ends mapped to outcomes by an explicit table, the
stack adapter's TARGET_LOST timeout, and the external estimator face's truthful ``accepted``."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from harness.dynamics.flight import FlightEnd
from harness.episode.end_rules import GO_ON, LOST_TIMEOUT_S, EndKind, EndRules, EpisodeEnd, flight_ends
from harness.episode.stack import ExternalStackAdapter, PluginStack
from harness.external.session import ExternalStack
from harness.types import Estimate, FlightPhase, Outcome, Setpoint


def test_every_flight_end_has_its_episode_end_by_name_not_by_an_equal_string():
    table = flight_ends()
    assert set(table) == set(FlightEnd)
    assert table[FlightEnd.LANDED] == (EndKind.LANDED, None)
    for end, (kind, outcome) in table.items():
        if end is not FlightEnd.LANDED:
            assert kind is EndKind.ENDED and isinstance(outcome, Outcome)
            EpisodeEnd(kind, outcome, "why")  # a valid end


def test_an_episode_end_is_one_of_three_kinds():
    assert not GO_ON.over and not GO_ON.landed
    landed = EpisodeEnd(EndKind.LANDED, None, "landed")
    assert landed.over and landed.landed and landed.outcome is None
    crashed = EpisodeEnd.ended(Outcome.CRASHED, "hard")
    assert crashed.over and not crashed.landed and crashed.outcome is Outcome.CRASHED
    with pytest.raises(ValueError):
        EpisodeEnd(EndKind.ENDED)  # an end without its outcome
    with pytest.raises(ValueError):
        EpisodeEnd(EndKind.LANDED, Outcome.LANDED_ON_PAD)  # where a landing is, is the score's


def _flying(t_s: float):
    """A flight in the air near the pad, going on."""
    return SimpleNamespace(obstacle_contact=None, phase=FlightPhase.FLYING, t_s=t_s,
                           status=SimpleNamespace(reason=""), nav_state=SimpleNamespace(alt_m=5.0),
                           vehicle=SimpleNamespace(pos_in_frame_m=lambda: (0.0, 0.0, -5.0)))


@pytest.mark.parametrize("lost_timeout_s", [LOST_TIMEOUT_S, None])
def test_target_lost_is_judged_where_the_stack_says_it_can_be(lost_timeout_s):
    rules = EndRules(120.0, lost_timeout_s)
    never = Estimate(None, accepted=False)
    sp = Setpoint([0.0, 0.0, 0.0], 0.0)
    ends = [rules.check(_flying(t), t, never, sp) for t in (1.0, LOST_TIMEOUT_S + 0.5)]
    assert ends[0] is GO_ON
    if lost_timeout_s is None:
        assert ends[1] is GO_ON
    else:
        assert ends[1].outcome is Outcome.TARGET_LOST and ends[1].reason == "no accepted detection for 10 s"


def test_plugin_stacks_judge_target_lost_and_external_ones_do_not():
    assert PluginStack(None, None, None).lost_timeout_s == LOST_TIMEOUT_S
    assert ExternalStackAdapter(ExternalStack()).lost_timeout_s is None


def test_the_external_estimator_face_accepts_only_when_the_autopilot_used_a_target():
    session = ExternalStack()
    face = session.estimator_role
    face.reset(None)
    assert not face.update(0.0, None, None).accepted  # before the session's autopilot exists
    session.pilot = SimpleNamespace(counters=SimpleNamespace(landing_targets=0))
    assert not face.update(0.05, None, None).accepted
    session.pilot.counters.landing_targets = 2  # two targets used since the last step
    est = face.update(0.10, None, None)
    assert est.accepted and not est.valid  # the harness sees no states of the stack's own estimate
    assert not face.update(0.15, None, None).accepted  # none since
