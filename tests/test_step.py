"""The control step: compiled (numba) and interpreted (the same functions as plain Python) give
the same timeseries, and the step keeps the control rate."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from acrc_jsb.control import jit
from acrc_jsb.studies import runner, scenario

# short flights with every feature switched on early: noise, turbulence, a gust, faults, the robust
# terms, the network, the throttle channel, the error-rate reading and a delay on the increment
DOCS = {
    "case2": {"duration_s": 4.0, "initial": {"altitude_m": 3000.0, "speed_kmh": 95.0},
              "controllers": {"acrc": {"channels": ["elevator", "throttle"]},
                              "nn": {"error_signal": "error_rate", "delay_s": 0.05}}},
    "disturbed": {"duration_s": 4.0, "initial": {"altitude_above_design_m": 0.0, "speed_factor_of_design": 1.0},
                  "commands": [{"time_s": 0.5, "altitude_change_m": 10.0}, {"time_s": 1.0, "heading_deg": 20.0}],
                  "disturbances": {"turbulence": {"severity": 4, "windspeed_20ft_mps": 15.0, "seed": 3},
                                   "gust": {"time_s": 1.0, "magnitude_mps": 3.0},
                                   "sensor_noise": {"seed": 2, "altitude_m": 0.3, "q_radps": 0.004}},
                  "faults": [{"time_s": 1.5, "kind": "elevator_effectiveness", "factor": 0.6},
                             {"time_s": 2.0, "kind": "cg_shift", "shift_m": 0.03}],
                  "controllers": {"acrc": {"sigma": 0.05, "projection_max_norm": 0.02, "deadzone": 1e-4},
                                  "nn": {"kappa": 0.3, "projection_max_norm": 0.5}}},
}
SCRIPT = """
import json, sys
import numpy as np
from acrc_jsb.studies import runner, scenario
docs = json.loads(sys.argv[1])
out = {}
for name, doc in docs.items():
    sc = scenario.from_document(doc, name + ".toml")
    dp = runner.design_point(sc)
    for c in ("baseline", "acrc", "nn"):
        out[name + "/" + c] = runner.fly(sc, c, dp=dp).timeseries.to_numpy()
np.savez(sys.argv[2], **out)
"""


def fly_all(mode, tmp_path):
    path = tmp_path / f"{mode}.npz"
    env = dict(os.environ, ACRC_JSB_KERNEL=mode)
    p = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(DOCS), str(path)], env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return dict(np.load(path))


@pytest.mark.skipif(not jit.COMPILED, reason="numba not installed (pip install -e '.[fast]')")
def test_compiled_and_interpreted_steps_give_the_same_timeseries(tmp_path):
    compiled, interpreted = fly_all("auto", tmp_path), fly_all("python", tmp_path)
    assert compiled.keys() == interpreted.keys()
    for key in compiled:
        a, b = compiled[key], interpreted[key]
        assert a.shape == b.shape and a.shape[0] == 401, key
        assert np.nanmax(np.abs(a - b)) < 1e-9, key


def test_the_step_keeps_the_control_rate(design):
    doc = {"duration_s": 5.0, "rates": {"sim_hz": 100, "control_hz": 50},
           "design_point": {"altitude_m": 200.0, "speed_kmh": 120.0},
           "initial": {"altitude_m": 1000.0, "speed_kmh": 100.0}, "controllers": {"run": ["acrc"]}}
    sc = scenario.from_document(doc, "rates.toml")
    a = runner.fly(sc, "acrc", dp=design).timeseries
    cmd = a.elevator_cmd_deg.to_numpy()
    assert np.all(cmd[1::2] == cmd[0::2][: len(cmd[1::2])])      # held between control steps
    assert not np.all(cmd[2::2] == cmd[0::2][: len(cmd[2::2])])  # and it does change at control steps
    assert np.isfinite(a.adaptive_param_norm).all()
