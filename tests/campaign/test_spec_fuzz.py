"""Mutated campaign specs (harness.campaign.spec_fuzz) through ``--explain``: each explained or refused with
one ``error:`` line and exit 2, never a traceback; and the fuzzer's own check catches one that is neither."""

from __future__ import annotations

import random

import pytest

from harness.campaign.spec_fuzz import explain, fuzz_specs, mutate
from harness.cli import main


def test_two_hundred_mutated_specs_are_each_explained_or_refused_in_one_line(tmp_path):
    f = fuzz_specs(200, seed=5, folder=tmp_path / "specs")
    assert f["failures"] == [], f["failures"][:3]
    assert f["explained"] + f["refused"] == 200 and f["refused"] > 100 and f["explained"] > 0
    assert not list((tmp_path / "specs").iterdir())  # only failing specs are kept


def test_the_mutations_are_seeded_and_reach_bytes_and_values():
    text = '[campaign]\nname = "x"\nsites = ["L3"]\nepisodes = 2\n'
    a = [mutate(text, random.Random(7)) for _ in range(1)]
    assert a == [mutate(text, random.Random(7))]
    kinds = {mutate(text, random.Random(s)) for s in range(200)}
    assert any(b"\xff" in k or b"\x80" in k or b"\xc3" in k or b"\x00" in k for k in kinds)  # not UTF-8
    assert any(b"not_a_key_" in k for k in kinds) and len(kinds) > 50


def test_the_check_tells_a_traceback_from_an_error_line(tmp_path, monkeypatch):
    spec = tmp_path / "s.toml"
    spec.write_text('[campaign]\nname = "x"\nsites = ["L9"]\n')
    rc, err = explain(spec)
    assert rc == 2 and err.strip().startswith("error: ") and len(err.strip().splitlines()) == 1

    import harness.campaign.spec as spec_mod

    def broken(*a, **k):
        raise ZeroDivisionError("a bug in the validation")

    monkeypatch.setattr(spec_mod, "campaign_from_dict", broken)
    rc, err = explain(spec)
    assert rc != 0 and not (rc == 2 and err.startswith("error: ") and len(err.splitlines()) == 1), (rc, err)
    with pytest.raises(SystemExit) as stop:  # every mutated spec now fails: the command says so, exit 1
        main(["fuzz-specs", "--specs", "3", "--seed", "1", "--out", str(tmp_path / "f")])
    assert stop.value.code == 1 and list((tmp_path / "f").iterdir())  # the failing specs are kept (a spec cut
    # into malformed TOML is still refused by the parser, before the broken validation)
