"""Disturbances, faults and the robust modifications of the adaptive laws."""
import dataclasses

import numpy as np
import pytest

from acrc_jsb.control.element import make
from acrc_jsb.outputs import metrics
from acrc_jsb.studies import runner, scenario
from acrc_jsb.errors import AircraftError, ScenarioError

SCENARIOS = ["turbulence", "wind", "gust", "sensor_noise", "fault_elevator_effectiveness", "fault_elevator_stuck",
             "fault_cg_shift", "fault_mass_change", "fault_engine_power"]


@pytest.fixture(scope="module")
def flown(design):
    out = {}
    for name in SCENARIOS:
        sc = scenario.load(name)
        out[name] = {c: runner.fly(sc, c, dp=design) for c in sc.controllers}
    return out


@pytest.mark.parametrize("name", SCENARIOS)
def test_each_disturbance_and_fault_scenario_completes(flown, name):
    for c, r in flown[name].items():
        assert r.status == "ok", (name, c, r.reason)
        m = metrics.summarize(r.timeseries)
        assert np.isfinite(m["altitude_error_rms_m"]) and m["altitude_error_final_abs_m"] < 3.0


def after(df, t):
    return df[df.time_s >= t]


def test_the_faults_act(flown):
    base = lambda name: flown[name]["baseline"].timeseries  # noqa: E731
    stuck = after(base("fault_elevator_stuck"), 10.0)
    assert np.ptp(stuck.elevator_left_deg) < 1e-9 and np.ptp(stuck.elevator_right_deg) > 1.0
    # 40 % effectiveness: the elevator must move further for the same climb
    eff = after(base("fault_elevator_effectiveness"), 30.0)
    ref = after(base("fault_mass_change"), 30.0)
    assert np.ptp(eff.elevator_left_deg) > 1.5 * np.ptp(ref.elevator_left_deg)
    power = base("fault_engine_power")
    assert power.throttle_norm.iloc[-1] > 1.5 * power.throttle_norm.iloc[500]
    mass = base("fault_mass_change")
    assert mass.alpha_deg.iloc[-1] < mass.alpha_deg.iloc[900] - 0.1        # lighter: less alpha
    cg = base("fault_cg_shift")
    assert abs(cg.elevator_left_deg.iloc[2900] - cg.elevator_left_deg.iloc[900]) > 0.2   # new trim


def test_turbulence_and_noise_are_seeded(design):
    sc = scenario.load("turbulence", controllers=["baseline"])
    sc = scenario.with_duration(sc, 20.0)
    a = runner.fly(sc, "baseline", dp=design).timeseries
    b = runner.fly(sc, "baseline", dp=design).timeseries
    assert np.array_equal(a.to_numpy(), b.to_numpy())
    other = dataclasses.replace(sc, conditions=dataclasses.replace(
        sc.conditions, turbulence={**sc.conditions.turbulence, "seed": 2}))
    c = runner.fly(other, "baseline", dp=design).timeseries
    assert not np.array_equal(a.altitude_m.to_numpy(), c.altitude_m.to_numpy())
    assert np.std(a.airspeed_kmh) > 0.5                                  # it is turbulent


def test_sensor_noise_reaches_the_controller_not_the_log(design):
    sc = scenario.with_duration(scenario.load("sensor_noise", controllers=["baseline"]), 10.0)
    quiet = dataclasses.replace(sc, conditions=dataclasses.replace(sc.conditions, sensor_noise=None))
    noisy = runner.fly(sc, "baseline", dp=design).timeseries
    clean = runner.fly(quiet, "baseline", dp=design).timeseries
    assert np.std(np.diff(noisy.elevator_cmd_deg)) > 3 * np.std(np.diff(clean.elevator_cmd_deg))
    assert np.std(np.diff(noisy.altitude_m)) < 0.05           # the logged altitude is the true one


def test_a_fault_the_airframe_cannot_have_is_refused(design):
    doc = {"aircraft": "c172x", "duration_s": 5.0, "initial": {"altitude_above_design_m": 0.0, "speed_factor_of_design": 1.0},
           "faults": [{"time_s": 1.0, "kind": "engine_power", "factor": 0.5}]}
    sc = scenario.from_document(doc, "c172_fault.toml")
    with pytest.raises(AircraftError, match="fault 'engine_power' needs the property 'fault/engine-power-factor'"):
        runner.fly(sc, "baseline")


@pytest.mark.parametrize("doc,message", [
    ({"disturbances": {"turbulence": {"severity": 9}}}, r"disturbances.turbulence.severity = 9: allowed 1 to 7"),
    ({"disturbances": {"turbulance": {}}}, r"disturbances.turbulance = \{\}: unknown key; did you mean 'turbulence'"),
    ({"disturbances": {"gust": {"time_s": 1.0}}}, r"disturbances.gust.magnitude_mps = \(not given\): is required"),
    ({"disturbances": {"gust": {"time_s": 1.0, "magnitude_mps": 2.0, "direction": [0, 0, 0]}}}, r"must be a non-zero"),
    ({"faults": [{"time_s": 1.0, "kind": "wing_off"}]}, r"faults\[0\].kind = 'wing_off': allowed: elevator_effectiveness"),
    ({"faults": [{"time_s": 1.0, "kind": "elevator_stuck", "side": "middle"}]}, r"faults\[0\].side = 'middle': allowed: left, right"),
    ({"faults": [{"time_s": 99.0, "kind": "engine_power", "factor": 0.5}]}, r"faults\[0\].time_s = 99.0: must be at least 2 control steps"),
    ({"faults": [{"time_s": 1.0, "kind": "engine_power", "factor": 1.5}]}, r"faults\[0\].factor = 1.5: allowed 0 to 1"),
])
def test_bad_disturbance_and_fault_documents(doc, message):
    base = {"duration_s": 10.0, "initial": {"altitude_above_design_m": 0.0, "speed_factor_of_design": 1.0}}
    with pytest.raises(ScenarioError, match=message):
        scenario.from_document({**base, **doc}, "bad.toml")


def cheb(**kw):
    a = make("acrc", {"intervals": [[-1.0, 1.0], [-1.0, 1.0]], "order": 2, **kw})
    a.evaluate(np.array([0.3, -0.2]))
    return a


def test_sigma_modification_leaks_the_parameters_away_without_error():
    a = cheb(sigma=0.5, gamma=[2.0, 2.0])
    a.theta[:] = 1.0
    for _ in range(1000):
        a.update(np.zeros(2), 0.001, np.ones(2))
    assert a.theta[1, 0] == pytest.approx(np.exp(-0.5 * 2.0 * 1.0), rel=1e-3)


def test_e_modification_leaks_in_proportion_to_the_error():
    a = cheb(kappa=1.0)
    a.theta[:] = 1.0
    a.update(np.zeros(2), 0.01, np.ones(2))
    assert np.all(a.theta == 1.0)                          # no error, no leakage
    a.update(np.array([0.5, 0.0]), 0.01, np.ones(2))
    assert a.theta[0, 1] < 1.0


def test_projection_bounds_the_parameter_norm():
    a = cheb(projection_max_norm=0.3, gamma=[100.0, 100.0])
    for _ in range(500):
        a.update(np.array([1.0, 1.0]), 0.01, np.ones(2))
    assert a.param_norm() == pytest.approx(0.3)


def test_dead_zone_stops_adaptation_on_small_errors():
    a = cheb(deadzone=0.1)
    a.update(np.array([0.05, 0.05]), 0.01, np.ones(2))
    assert a.param_norm() == 0.0
    a.update(np.array([0.2, 0.0]), 0.01, np.ones(2))
    assert a.param_norm() > 0.0


def test_network_robust_options():
    n = make("nn", {"sigma": 1.0, "kappa": 0.0, "projection_max_norm": 0.4})
    n.forward(np.array([30.0, 0.0]))
    v0 = n.V.copy()
    n.update(np.zeros(2), 0.01, np.ones(2))
    assert np.allclose(n.V, v0 * (1 - 0.01 * n.record[0].gamma_v * 1.0))
    for _ in range(300):
        n.forward(np.array([30.0, 0.0]))
        n.update(np.array([1.0, -1.0]), 0.05, np.ones(2))
    assert n.param_norm() <= 0.4 + 1e-12


@pytest.mark.slow
def test_soak_quick_form_bounded_with_robust_options(design):
    res = {}
    for name in ("soak", "soak_robust"):
        sc = scenario.with_duration(scenario.load(name), 180.0)
        res[name] = {c: runner.fly(sc, c, dp=design) for c in sc.controllers}
    for name, runs in res.items():
        assert all(r.status == "ok" for r in runs.values()), name
    plain = metrics.summarize(res["soak"]["acrc"].timeseries)
    robust = metrics.summarize(res["soak_robust"]["acrc"].timeseries)
    assert robust["adaptive_param_norm_max"] <= 0.5 + 1e-9
    assert robust["adaptive_param_norm_max"] < plain["adaptive_param_norm_max"]
    assert robust["altitude_error_rms_m"] < 1.2 * plain["altitude_error_rms_m"]
