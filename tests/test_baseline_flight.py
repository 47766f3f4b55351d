"""The baseline flying the nominal scenario in JSBSim: hold, altitude step, heading change."""
import numpy as np
import pytest

from acrc_jsb.outputs import metrics
from acrc_jsb.studies import runner, scenario


@pytest.fixture(scope="module")
def nominal(nominal_scenario, design):
    r = runner.fly(nominal_scenario, "baseline", dp=design)
    assert r.status == "ok"
    return r.timeseries


def window(df, t0, t1):
    return df[(df.time_s >= t0) & (df.time_s <= t1)]


def test_steady_hold_within_1_m_and_1_kmh(nominal):
    for t0, t1 in ((0, 9.99), (100, 120)):
        w = window(nominal, t0, t1)
        assert np.abs(w.altitude_error_m).max() < 1.0
        assert np.abs(w.airspeed_kmh - w.airspeed_cmd_kmh).max() < 1.0


def test_altitude_step_overshoot_at_most_20_percent(nominal):
    w = window(nominal, 10, 60)
    s = metrics.step_response(w.time_s, w.altitude_m, 10.0, 200.0, 220.0)
    assert s["overshoot"] <= 0.20
    assert s["rise_time_90_s"] < 20.0


def test_heading_change_overshoot_at_most_20_percent(nominal):
    w = window(nominal, 60, 120)
    s = metrics.step_response(w.time_s, w.heading_deg, 60.0, 0.0, 30.0)
    assert s["overshoot"] <= 0.20
    assert abs(w.heading_deg.iloc[-1] - 30.0) < 1.0
    assert np.abs(w.bank_deg).max() <= 27.5          # bank command limit 25 deg, +10 %


def test_every_step_is_logged_at_the_fixed_rate(nominal, nominal_scenario):
    t = nominal.time_s.to_numpy()
    assert len(t) == int(nominal_scenario.duration_s * nominal_scenario.sim_hz) + 1
    assert np.allclose(np.diff(t), 1.0 / nominal_scenario.sim_hz)
    assert set(runner.BASE_COLUMNS) <= set(nominal.columns)
    assert np.isfinite(nominal.to_numpy()).all()


def test_surfaces_stay_within_the_actuator_limits(nominal):
    for c in ("elevator_left_deg", "elevator_right_deg", "aileron_left_deg", "aileron_right_deg", "rudder_deg"):
        x = nominal[c].to_numpy()
        assert np.abs(x).max() <= 30.0
        assert np.abs(np.diff(x)).max() / 0.01 <= 60.0 + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("case", ["case1", "case2"])
def test_cases_fly_and_the_integrators_bring_the_error_back(case, design):
    sc = scenario.load(case)
    r = runner.fly(sc, "baseline", dp=design)
    m = metrics.summarize(r.timeseries)
    assert r.status == "ok"
    assert m["altitude_error_max_abs_m"] > 1.0            # the design mismatch shows
    assert m["altitude_error_final_abs_m"] < 1.0          # and the altitude integrator removes it


def test_integrator_off_leaves_a_standing_error(design):
    doc = {"duration_s": 80.0, "design_point": {"altitude_m": 200.0, "speed_kmh": 120.0},
           "initial": {"altitude_m": 3000.0, "speed_kmh": 95.0},
           "controllers": {"baseline": {"gains": {"altitude_integrator": False}}}}
    sc = scenario.from_document(doc, "inline.toml")
    r = runner.fly(sc, "baseline", dp=design)
    assert metrics.summarize(r.timeseries)["altitude_error_final_abs_m"] > 2.0
