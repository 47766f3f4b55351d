"""The compiled control step (numba) against the Python reference: the same timeseries."""
import numpy as np
import pytest

from acrc_jsb.control import kernels
from acrc_jsb.studies import runner, scenario

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed (pip install -e '.[fast]')")


@pytest.mark.parametrize("case", ["nominal", "case2"])
@pytest.mark.parametrize("controller", ["baseline", "acrc", "nn"])
def test_compiled_and_python_loops_agree(case, controller, design):
    sc = scenario.load(case, controllers=[controller])
    a = runner.fly(sc, controller, dp=design, compiled=True)
    b = runner.fly(sc, controller, dp=design, compiled=False)
    assert list(a.timeseries.columns) == list(b.timeseries.columns)
    diff = np.abs(a.timeseries.to_numpy() - b.timeseries.to_numpy())
    assert np.nanmax(diff) < 1e-8, a.timeseries.columns[np.nanargmax(diff.max(axis=0))]
    assert a.extra == pytest.approx(b.extra, rel=1e-9)


@pytest.mark.parametrize("case", ["soak_robust", "fault_elevator_stuck", "gust", "sensor_noise"])
def test_compiled_and_python_agree_with_disturbances_faults_and_robust_laws(case, design):
    sc = scenario.with_duration(scenario.load(case), 25.0)
    for controller in sc.controllers:
        a = runner.fly(sc, controller, dp=design, compiled=True).timeseries
        b = runner.fly(sc, controller, dp=design, compiled=False).timeseries
        assert np.nanmax(np.abs(a.to_numpy() - b.to_numpy())) < 1e-7, (case, controller)


def test_compiled_loop_keeps_the_control_rate(design):
    doc = {"duration_s": 5.0, "rates": {"sim_hz": 100, "control_hz": 50},
           "design_point": {"altitude_m": 200.0, "speed_kmh": 120.0},
           "initial": {"altitude_m": 1000.0, "speed_kmh": 100.0}, "controllers": {"run": ["acrc"]}}
    sc = scenario.from_document(doc, "rates.toml")
    a = runner.fly(sc, "acrc", dp=design, compiled=True).timeseries
    b = runner.fly(sc, "acrc", dp=design, compiled=False).timeseries
    assert np.nanmax(np.abs(a.to_numpy() - b.to_numpy())) < 1e-8
    cmd = a.elevator_cmd_deg.to_numpy()
    assert np.all(cmd[1::2] == cmd[0::2][: len(cmd[1::2])])      # held between control steps
