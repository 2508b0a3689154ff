"""harness.validation: pydantic tables whose errors read like the harness's own."""

from dataclasses import dataclass

import pytest

from harness.config import ConfigError, spec_field
from harness.validation import dotted, table_of, validate


@dataclass(frozen=True)
class Gust:
    peak_mps: float = spec_field(2.0, lo=0.0, hi=10.0, doc="gust peak, m/s")
    shape: str = spec_field("1-cos", choices=("1-cos", "step"), doc="gust shape")
    rise_s: float = spec_field(1.0, lo=0.0, lo_open=True, doc="rise time, s")
    on: bool = spec_field(True, doc="gust on")

    def __post_init__(self):
        if self.shape == "step" and self.rise_s != 1.0:
            raise ValueError("a step has no rise time")


GustTable = table_of(Gust)


def test_a_dataclass_table_keeps_defaults_types_and_builds_the_dataclass():
    assert validate(GustTable, {}).build() == Gust()
    g = validate(GustTable, {"peak_mps": 3, "shape": "step"}).build()
    assert g == Gust(3.0, "step") and type(g.peak_mps) is float


def test_the_spec_field_docs_are_the_descriptions():
    assert {k: f.description for k, f in GustTable.model_fields.items()} == {
        "peak_mps": "gust peak, m/s", "shape": "gust shape", "rise_s": "rise time, s", "on": "gust on"}


@pytest.mark.parametrize("data, message", [
    ({"peak_mp": 1}, "g.toml: gust.peak_mp: unknown key (did you mean 'peak_mps'?)"),
    ({"peak_mps": 11}, "g.toml: gust.peak_mps: out of range: 11.0 (must be <= 10.0)"),
    ({"rise_s": 0}, "g.toml: gust.rise_s: out of range: 0.0 (must be > 0.0)"),
    ({"peak_mps": "2"}, "g.toml: gust.peak_mps: expected a number, got str '2'"),
    ({"peak_mps": True}, "g.toml: gust.peak_mps: expected a number, got bool True"),
    ({"peak_mps": float("nan")}, "g.toml: gust.peak_mps: must be finite, got nan"),
    ({"on": 1}, "g.toml: gust.on: expected true or false, got int 1"),
    ({"shape": "stepp"}, "g.toml: gust.shape: unknown value 'stepp'; choose from 1-cos, step (did you mean 'step'?)"),
    ({"shape": "step", "rise_s": 2}, "g.toml: gust: a step has no rise time"),
    (3, "g.toml: gust: expected a table, got int 3"),
])
def test_errors_name_the_file_the_dotted_path_and_the_problem(data, message):
    with pytest.raises(ConfigError) as e:
        validate(GustTable, data, source="g.toml", path="gust")
    assert str(e.value) == message


def test_paths_leave_union_tags_out():
    assert dotted(("campaign", "params", "x", "<uniform>", "uniform", 1)) == "campaign.params.x.uniform[1]"
    assert dotted(("sites", 0), "campaign") == "campaign.sites[0]"
