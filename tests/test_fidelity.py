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
    assert m["eigenvalue_within_bounds"], m
    assert m["linear"]["wn_radps"] == pytest.approx(m["nonlinear"]["wn_radps"], rel=0.10)
    assert abs(m["linear"]["zeta"] - m["nonlinear"]["zeta"]) <= 0.03


def test_the_identification_gives_back_the_linear_models_own_eigenvalues(check):
    # the method carries no bias of its own: on the linear model's response it finds its eigenvalues
    for name in ("phugoid", "short_period"):
        m = check["modes"][name]
        assert m["linear_fit"]["wn_radps"] == pytest.approx(m["linear"]["wn_radps"], rel=0.01), name
        assert abs(m["linear_fit"]["zeta"] - m["linear"]["zeta"]) <= 0.005, name


def test_throttle_step_airspeed_within_15_percent(check):
    st = check["throttle_step"]
    assert st["within_bounds"], st
    assert st["nonlinear_dv_mps"][0] == pytest.approx(st["linear_dv_mps"][0], rel=0.15)   # 1 s: the propeller's lag
    assert st["nonlinear_dv_mps"][1] == pytest.approx(st["linear_dv_mps"][1], rel=0.15)


def test_era_recovers_two_known_modes_from_several_outputs():
    import numpy as np

    t = np.arange(0, 4, 0.01)
    modes = [(7.3, 0.5), (9.8, 0.27)]
    y = np.zeros((len(t), 3))
    for j, (wn, z) in enumerate(modes):
        wd = wn * np.sqrt(1 - z * z)
        for k, (amp, phase) in enumerate(((1.0, 0.3), (0.2 + j, -1.0), (0.05, 2.0 * j))):
            y[:, k] += amp * np.exp(-z * wn * t) * np.cos(wd * t + phase)
    for wn, z in modes:
        found = fidelity.identify_mode(y, 0.01, {"wn_radps": wn * 1.05, "zeta": z + 0.05}, rows=60)
        assert found["wn_radps"] == pytest.approx(wn, rel=1e-4) and found["zeta"] == pytest.approx(z, abs=1e-4)
    # a guess between the two picks the nearer one, not a blend
    found = fidelity.identify_mode(y, 0.01, {"wn_radps": 7.0, "zeta": 0.4}, rows=60)
    assert found["wn_radps"] == pytest.approx(7.3, rel=1e-4)
