"""``harness run``: EKF2 by default, and ``--set NAME=VALUE`` for any campaign
parameter, validated like a spec."""

import json
import subprocess
import sys

from harness.cli import main

NAV_ERRORS = ("nav_pos_err_rms_m", "nav_vel_err_rms_mps", "nav_alt_err_rms_m", "nav_heading_err_rms_deg")


def _run(*args):
    return subprocess.run([sys.executable, "-m", "harness.cli", "run", "L3", "--detector", "oracle", "--seed", "1",
                           "--json", *args], capture_output=True, text=True, timeout=300)


def test_run_flies_on_ekf2_by_default_and_on_the_truth_when_set():
    default, ideal = _run(), _run("--set", "nav=ideal")
    assert default.returncode == 0 and ideal.returncode == 0, default.stderr + ideal.stderr
    d = json.loads(default.stdout.strip().splitlines()[-1])
    i = json.loads(ideal.stdout.strip().splitlines()[-1])
    assert d["nav"] == "ekf2" and i["nav"] == "ideal"
    assert all(d[k] > 0.0 for k in NAV_ERRORS) and all(i[k] == 0.0 for k in NAV_ERRORS)


def test_set_takes_several_conditions_and_reaches_the_row():
    out = _run("--set", "gnss=none", "--set", "optical_flow=true", "--set", "illumination=2",
               "--set", "ekf2_gps_v_noise=0.5")
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert (r["gnss"], r["optical_flow"], r["illumination"], r["ekf2_gps_v_noise"]) == ("none", True, 2.0, 0.5)
    assert r["ekf2_aid_mask"] == 2.0  # no receiver, optical flow: EKF2 is configured for what it carries


def test_a_bad_setting_is_one_error_line():
    for args, words in ((("--set", "navv=ideal"), "did you mean 'nav'"), (("--set", "gnss=x"), "m8n"),
                        (("--set", "illumination=20"), "out of range"), (("--set", "nav"), "NAME=VALUE")):
        out = _run(*args)
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, (args, out.stderr)
        assert out.stderr.startswith("error:") and words in out.stderr, (args, out.stderr)


def test_run_takes_an_estimator_as_it_takes_a_detector(capsys):
    assert main(["run", "L3", "--detector", "oracle", "--estimator", "passthrough", "--set", "start_alt_m=2",
                 "--json"]) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (row["detector"], row["estimator"], row["controller"]) == ("oracle", "passthrough", "paper")
    assert main(["run", "L3", "--estimator", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert "unknown estimator 'nope'; use one of kalman, passthrough" in err and "\n" not in err
