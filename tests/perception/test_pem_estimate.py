"""The multi-fidelity estimators where the answer is known: correlated
rendered and PEM failures drawn with a planted failure probability."""

import math

import numpy as np
import pytest

from harness.perception.pem.estimate import estimate, optimal_ratio


def _draw(rng, n, p_r=0.2, p_p_given_r=0.9, p_p_given_ok=0.05):
    """Paired failures: the rendered fails with p_r; the PEM fails with 0.9 where it does, 0.05 elsewhere."""
    yr = rng.random(n) < p_r
    yp = np.where(yr, rng.random(n) < p_p_given_r, rng.random(n) < p_p_given_ok)
    return yr.astype(float), yp.astype(float)


def test_control_variate_is_unbiased_covers_and_beats_plain_monte_carlo():
    rng = np.random.default_rng(0)
    p_true, n, N, trials = 0.2, 60, 600, 400
    cv, plain, cover, given = [], [], 0, 0
    for _ in range(trials):
        yr, yp = _draw(rng, N)
        e = estimate(yr[:n], yp[:n], yp[n:])
        cv.append(e.p_cv)
        plain.append(e.p_rendered)
        if e.cv_interval_95 is not None:  # withheld where the pairs hold fewer than 5 failures
            lo, hi = e.cv_interval_95
            cover, given = cover + (lo <= p_true <= hi), given + 1
    assert np.mean(cv) == pytest.approx(p_true, abs=0.01)
    # rho is about 0.85 here: the variance should fall to about (1 - 0.9 * 0.72) = 0.35 of plain Monte Carlo's
    assert np.var(cv) < 0.5 * np.var(plain)
    assert given >= 0.95 * trials and 0.91 <= cover / given <= 0.98


def test_exact_bound_holds_for_a_rare_failure_and_the_normal_interval_is_withheld():
    rng = np.random.default_rng(1)
    p_true, held = 0.01, 0
    for _ in range(300):
        yr, yp = _draw(rng, 2000, p_r=p_true)
        e = estimate(yr[:200], yp[:200], yp[200:])
        held += e.exact_upper_95 >= p_true
        if e.rendered_failures < 5:
            assert e.cv_interval_95 is None
    assert held / 300 >= 0.95


def test_optimal_ratio_follows_the_correlation_and_costs():
    assert optimal_ratio(0.0, 10.0, 0.1) == 1.0
    assert math.isinf(optimal_ratio(1.0, 10.0, 0.1))
    r = optimal_ratio(0.9, 6.0, 0.3)
    assert r == pytest.approx(math.sqrt(6.0 * 0.81 / (0.3 * 0.19)))
    assert optimal_ratio(0.95, 6.0, 0.3) > r
    with pytest.raises(ValueError):
        estimate([1.0], [1.0])


def test_estimate_refuses_what_is_not_one_condition(tmp_path, capsys):
    from harness.cli import main

    two = tmp_path / "two.toml"
    two.write_text('[campaign]\nname = "t"\nsites = ["L3"]\ncontrollers = ["paper", "improved"]\n')
    assert main(["pem", "estimate", str(two)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "give a campaign of one cell with the Faster R-CNN (frcnn) detector (it has 2 cells)" in err[0]
    assert main(["pem", "estimate", str(two), "--pairs", "10", "--pem-episodes", "5"]) == 2
    assert "fewer than --pairs" in capsys.readouterr().err
