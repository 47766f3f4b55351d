"""The linear model against the nonlinear model's own responses (acrc_jsb.studies.fidelity)."""
import pytest

from acrc_jsb.studies import fidelity, runner


@pytest.fixture(scope="module")
def check(nominal_scenario, design):
    gains = runner.make_baseline(nominal_scenario, design, 0.01).gains
    return fidelity.report(nominal_scenario, design, gains)


def test_phugoid_eigenvalue_matches_the_nonlinear_pulse_response(check):
    m = check["modes"]["phugoid"]
    assert m["linear"]["wn_radps"] == pytest.approx(m["nonlinear"]["wn_radps"], rel=0.10)
    assert abs(m["linear"]["zeta"] - m["nonlinear"]["zeta"]) <= 0.03
    assert 0.1 < m["nonlinear"]["zeta"] < 0.2       # lightly damped, not the 0.38 of JSBSim's linearization


def test_short_period_matches_the_nonlinear_pulse_response(check):
    m = check["modes"]["short_period"]
    # the same fit on both models (a single damped sinusoid reads the Dutch roll's coupling on both)
    assert m["fit_within_bounds"], m
    assert m["linear"]["wn_radps"] == pytest.approx(m["nonlinear"]["wn_radps"], rel=0.10)
    assert abs(m["linear"]["zeta"] - m["nonlinear"]["zeta"]) <= 0.1     # the eigenvalue, within the fit's bias


def test_throttle_step_airspeed_within_15_percent(check):
    st = check["throttle_step"]
    assert st["within_bounds"], st
    assert st["nonlinear_dv_mps"][0] == pytest.approx(st["linear_dv_mps"][0], rel=0.15)   # 1 s: the propeller's lag
    assert st["nonlinear_dv_mps"][1] == pytest.approx(st["linear_dv_mps"][1], rel=0.15)


def test_the_fit_recovers_a_known_damped_sinusoid():
    import numpy as np

    t = np.arange(0, 60, 0.05)
    y = 0.3 + 0.01 * t + 0.5 * np.exp(-0.12 * 0.35 * t) * np.cos(0.35 * np.sqrt(1 - 0.12**2) * t + 0.4)
    wn, zeta = fidelity.fit_damped_sinusoid(t, y, 0.3, 0.2)
    assert wn == pytest.approx(0.35, rel=1e-4) and zeta == pytest.approx(0.12, rel=1e-3)
