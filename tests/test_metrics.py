"""Metrics as pure functions of arrays."""
import numpy as np
import pandas as pd
import pytest

from acrc_jsb.outputs import metrics


def test_altitude_metrics_on_a_known_signal():
    t = np.arange(0, 80.01, 0.01)
    e = np.where(t < 70, 2.0, -0.5)
    m = metrics.altitude_metrics(t, e)
    assert m["altitude_error_max_abs_m"] == 2.0
    assert m["altitude_error_final_abs_m"] == pytest.approx(0.5)
    assert m["altitude_error_rms_m"] == pytest.approx(np.sqrt(np.mean(e**2)))


def test_step_response_of_a_second_order_system():
    zeta, wn = 0.5, 2.0
    t = np.arange(0, 20, 0.001)
    wd = wn * np.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    s = metrics.step_response(t, 10 + 5 * y, 0.0, 10.0, 15.0)
    assert s["overshoot"] == pytest.approx(np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)), rel=1e-3)


def test_settling_time():
    t = np.arange(0, 10, 0.1)
    e = np.where(t < 4.0, 3.0, 0.2)
    assert metrics.settling_time(t, e, 1.0) == pytest.approx(4.0)
    assert np.isnan(metrics.settling_time(t, np.full_like(t, 2.0), 1.0))


def test_summarize_has_the_contract_keys():
    t = np.arange(0, 20, 0.01)
    df = pd.DataFrame({"time_s": t, "altitude_error_m": np.sin(t), "airspeed_kmh": 95 + np.cos(t),
                       "airspeed_cmd_kmh": 95.0, "alpha_deg": 9 + 0.1 * t, "pitch_rate_degps": 0.0,
                       "elevator_left_deg": -4.0})
    m = metrics.summarize(df)
    for k in ("altitude_error_rms_m", "altitude_error_max_abs_m", "altitude_error_final_abs_m",
              "airspeed_max_dev_kmh", "alpha_max_dev_deg"):
        assert np.isfinite(m[k])
    assert m["airspeed_max_dev_kmh"] == pytest.approx(1.0, abs=1e-3)
    assert m["alpha_max_dev_deg"] == pytest.approx(0.1 * t[-1])
