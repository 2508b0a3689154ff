"""The typed result row (harness.episode.result.EpisodeRow) and the outcome and
flight-phase enums: every campaign parameter reaches the rows, a row cannot be
built with a column missing or of the wrong kind, and the enums are the
strings stored rows hold."""

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from harness.campaign.params import PARAMS
from harness.campaign.sampler import sample_episodes
from harness.campaign.spec import campaign_from_dict
from harness.dynamics.navigation import LEVELS
from harness.episode.result import (
    COLUMN_OF,
    COLUMNS,
    KINDS,
    PARAM_COLUMNS,
    SPEC_COLUMNS,
    EpisodeRow,
    empty_metrics,
    error_row,
    provenance_columns,
    spec_columns,
)
from harness.episode.spec import EpisodeSpec
from harness.types import FlightPhase, Outcome

ROOT = Path(__file__).resolve().parents[2]


def _row(**changes) -> dict:
    spec = EpisodeSpec(site="L3", detector="oracle")
    m = empty_metrics()
    m.update(outcome=Outcome.CRASHED, reason="why", success=False, verdict_reason="crashed")
    return {**spec_columns(spec), **m, **provenance_columns(spec), **changes}


def test_every_campaign_parameter_has_a_column():
    for name, (owner, fname, _) in PARAMS.items():
        col = COLUMN_OF[name]
        assert col in SPEC_COLUMNS, name
        assert PARAMS[PARAM_COLUMNS[col]][:2] == (owner, fname), name  # the column shows that parameter's field
    # aliases of one field share its column; today's names are kept
    assert COLUMN_OF["camera_noise"] == COLUMN_OF["noise"] == "noise"
    assert COLUMN_OF["distortion"] == COLUMN_OF["camera_distortion_k1"] == "distortion_k1"
    assert {"gust_start_s", "wind_roughness_m", "device", "latency_jitter_ms", "nav_tilt_deg",
            "camera_gamma"} <= set(SPEC_COLUMNS)
    assert len(set(COLUMNS)) == len(COLUMNS) and tuple(f.name for f in EpisodeRow.__dataclass_fields__.values()) == COLUMNS


def test_each_varied_parameter_reaches_its_row_with_the_value_in_effect():
    spec = campaign_from_dict({"campaign": {
        "name": "c", "root_seed": 4, "episodes": 2, "sites": ["L3"], "detectors": ["oracle"],
        "params": {"gust_start_s": {"choice": [3.0, 7.0]}, "wind_roughness_m": 0.5, "device": "i3-4010u",
                   "camera_gamma": 2.0, "distortion": -0.1, "nav": "typical", "nav_tilt_deg": 2.0,
                   "fault": "gnss_jump", "fault_start_below_m": 4.0}}}, source="c.toml")
    for ep in sample_episodes(spec):
        row = spec_columns(ep)
        assert row["gust_start_s"] == ep.wind.gust_start_s and row["wind_roughness_m"] == 0.5
        assert row["device"] == "i3-4010u" and row["latency_ms"] == ep.latency.effective_latency_ms > 0
        assert row["camera_gamma"] == 2.0 and row["distortion_k1"] == -0.1
        assert row["nav"] == "typical" and row["nav_tilt_deg"] == 2.0
        # the level's figure (fitted to EKF2: harness/dynamics/nav_fit.json), not overridden
        assert row["nav_heading_deg"] == ep.nav.figure("heading_deg") == LEVELS["typical"]["heading_deg"]
        assert row["fault"] == "gnss_jump" and row["fault_start_below_m"] == 4.0 and row["fault_start_s"] is None


def test_a_row_cannot_miss_a_column_or_hold_the_wrong_kind():
    EpisodeRow(**_row())  # the full row builds
    values = _row()
    del values["gust_start_s"]
    with pytest.raises(TypeError, match="gust_start_s"):
        EpisodeRow(**values)
    with pytest.raises(TypeError, match=r"row column 'frames' holds float 3.5, not int"):
        EpisodeRow(**_row(frames=3.5))
    with pytest.raises(TypeError, match="'success' holds str"):
        EpisodeRow(**_row(success="yes"))
    with pytest.raises(TypeError, match="unknown column"):
        EpisodeRow.from_dict(_row(colour="red"))


def test_values_become_plain_scalars_bit_for_bit():
    x = 0.1 + 0.2
    r = EpisodeRow(**_row(landing_error_m=np.float64(x), frames=np.int64(7), on_pad=np.bool_(True), sim_time_s=3))
    assert type(r.landing_error_m) is float and r.landing_error_m == x
    assert type(r.frames) is int and r.on_pad is True and r.sim_time_s == 3.0 and type(r.sim_time_s) is float
    assert type(r.outcome) is str and r.outcome == "CRASHED"  # the enum member is stored as its string
    d = r.as_dict()
    assert list(d) == list(COLUMNS)
    back = EpisodeRow.from_dict(json.loads(json.dumps(d)))
    assert back == r or all(a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))
                            for a, b in zip(back.as_dict().values(), d.values()))


def test_a_stored_row_from_before_a_column_existed_reads_back_with_none():
    old = _row()
    del old["camera_gamma"]
    assert EpisodeRow.from_dict(old).camera_gamma is None


def test_error_rows_are_typed_rows():
    row = error_row(EpisodeSpec(site="L3", detector="oracle"), "boom", "Traceback ...", 0.5)
    assert list(row) == list(COLUMNS) and row["outcome"] == "HARNESS_ERROR" and row["success"] is None
    assert all(v is None or type(v) is KINDS[c] for c, v in row.items())


def test_outcome_and_phase_are_the_strings_rows_and_flights_hold():
    assert [o.value for o in Outcome] == ["LANDED_ON_PAD", "LANDED_OFF_PAD", "CRASHED", "TARGET_LOST", "TIMEOUT",
                                          "FLEW_AWAY", "CRASHED_OBSTACLE", "LANDED_ON_OBSTACLE", "ABORTED",
                                          "STACK_ERROR", "HARNESS_ERROR"]
    # at rest on an obstacle is no landing a lenient judge (on_pad = false) could pass
    assert not Outcome.LANDED_ON_OBSTACLE.landed and not Outcome.ABORTED.landed
    assert Outcome.CRASHED == "CRASHED" and json.dumps([Outcome.TIMEOUT]) == '["TIMEOUT"]'
    assert Outcome("LANDED_OFF_PAD").landed and not Outcome.HARNESS_ERROR.flown
    # the flight sets its phase only as FlightPhase members, every member somewhere (read from its source)
    tree = ast.parse((ROOT / "harness" / "dynamics" / "flight.py").read_text())
    assigned = [n.value for n in ast.walk(tree) if isinstance(n, ast.Assign)
                and any(isinstance(t, ast.Attribute) and t.attr == "_phase" for t in n.targets)]
    assert assigned and all(isinstance(v, ast.Attribute) and isinstance(v.value, ast.Name)
                            and v.value.id == "FlightPhase" for v in assigned), [ast.unparse(v) for v in assigned]
    assert {v.attr for v in assigned} == {p.name for p in FlightPhase}
    assert {p.value for p in FlightPhase} == {"flying", "landed", "crashed"} and FlightPhase.LANDED == "landed"
