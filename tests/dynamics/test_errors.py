"""Bad input gives one clear HarnessError; the bench prints one JSON object."""

import json

import numpy as np
import pytest

from harness.cli import main
from harness.dynamics.flight import Flight
from harness.errors import HarnessError
from harness.seeding import Streams


def _flight(**kw):
    args = dict(aircraft="f450", physics_hz=240, control_hz=20, init_pos_ned_m=np.array([0.0, 0.0, -5.0]),
                streams=Streams.from_seed(0))
    args.update(kw)
    return Flight(**args)


def test_unknown_aircraft():
    with pytest.raises(HarnessError, match=r"unknown aircraft 'x'; known: f450"):
        _flight(aircraft="x")


@pytest.mark.parametrize("physics_hz, control_hz", [(0, 20), (-240, 20), (240, 0), (240, float("nan"))])
def test_non_positive_rate(physics_hz, control_hz):
    with pytest.raises(HarnessError, match="must be a positive number"):
        _flight(physics_hz=physics_hz, control_hz=control_hz)


def test_control_rate_must_divide_physics_rate():
    with pytest.raises(HarnessError, match=r"physics_hz=240 / control_hz=50"):
        _flight(control_hz=50)
    assert _flight(control_hz=240).steps_per_control == 1
    assert _flight(control_hz=30).steps_per_control == 8


def test_missing_streams_is_an_error():
    with pytest.raises(HarnessError, match="Streams"):
        _flight(streams=None)


def test_cli_error_is_one_line(capsys):
    assert main(["bench", "dynamics", "--control-hz", "7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: control rate must divide")


def test_bench_json_is_one_object(capsys):
    assert main(["bench", "dynamics", "--json", "--sim-s", "4", "--repeat", "2"]) == 0
    out = capsys.readouterr().out.strip()
    r = json.loads(out)
    assert r["real_time_factor"] > 0 and r["steps_per_s"] > 0
    assert r["sim_s"] == 4.0 and r["physics_hz"] == 240
