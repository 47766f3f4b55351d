"""The command line, as a user runs it: files written, one-line errors with exit status 2."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

CONTRACT_COLUMNS = ("time_s altitude_m altitude_cmd_m altitude_error_m airspeed_kmh airspeed_cmd_kmh alpha_deg "
                    "pitch_rate_degps pitch_deg heading_deg heading_cmd_deg bank_deg throttle_norm "
                    "elevator_left_deg elevator_right_deg aileron_left_deg aileron_right_deg rudder_deg").split()
METRIC_KEYS = ("status", "altitude_error_rms_m", "altitude_error_max_abs_m", "altitude_error_final_abs_m",
               "airspeed_max_dev_kmh", "alpha_max_dev_deg")


def cli(*args):
    return subprocess.run([sys.executable, "-m", "acrc_jsb.cli", *args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def case2_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "case2"
    p = cli("run", "--scenario", "case2", "--controllers", "baseline", "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out, p


def test_run_writes_the_contract(case2_out):
    out, p = case2_out
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["scenario"] == "case2"
    assert all(k in doc["controllers"]["baseline"] for k in METRIC_KEYS)
    ts = pd.read_csv(out / "timeseries_baseline.csv")
    assert all(c in ts.columns for c in CONTRACT_COLUMNS)
    assert np.allclose(ts.altitude_error_m, ts.altitude_cmd_m - ts.altitude_m, atol=1e-3)
    pngs = sorted(x.name for x in out.glob("*.png"))
    assert {"altitude.png", "altitude_error.png", "velocity.png", "alpha.png", "pitch_rate.png", "pitch.png",
            "throttle.png", "elevator_left.png", "elevator_right.png"} <= set(pngs)
    assert "h err RMS" in p.stdout and "baseline" in p.stdout


def test_metrics_match_the_written_timeseries(case2_out):
    from acrc_jsb.outputs.metrics import summarize

    out, _ = case2_out
    doc = json.loads((out / "metrics.json").read_text())
    again = summarize(pd.read_csv(out / "timeseries_baseline.csv"))
    assert again["altitude_error_rms_m"] == pytest.approx(doc["controllers"]["baseline"]["altitude_error_rms_m"], rel=1e-4)


def test_rerun_replaces_the_folder_whole(case2_out, tmp_path):
    out, _ = case2_out
    p = cli("run", "--scenario", "case2", "--controllers", "baseline", "--out", str(out), "--no-plots", "--force")
    assert p.returncode == 0, p.stderr
    assert not list(out.glob("*.png"))                  # nothing left over from the earlier run
    assert not [x for x in out.parent.iterdir() if x.name.startswith(".")]   # no temporary folders


def test_trim_prints_the_solution():
    p = cli("trim", "--altitude-m", "3000", "--speed-kmh", "95")
    assert p.returncode == 0, p.stderr
    for word in ("alpha_deg", "theta_deg", "elevator_deg", "throttle_norm", "engine_rpm", "power_kw"):
        assert word in p.stdout


@pytest.mark.parametrize("args,message", [
    (("trim", "--altitude-m", "200", "--speed-kmh", "60"), "--speed-kmh = 60: outside bwb_uav's envelope, speed_kmh from 75"),
    (("trim", "--altitude-m", "4400", "--speed-kmh", "80"), "airspeed_kmh = 80: JSBSim finds no steady level flight"),
    (("run", "--scenario", "case9"), "scenario = 'case9': no such scenario"),
    (("run", "--scenario", "case2", "--controllers", "lqr"), "--controllers = 'lqr': unknown controller"),
    (("trim", "--altitude-m", "200", "--speed-kmh", "100", "--aircraft", "nope"), "aircraft = 'nope': not found"),
])
def test_bad_input_is_one_line_and_exit_2(args, message):
    p = cli(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in p.stderr


def test_list_names_scenarios_and_aircraft():
    p = cli("list")
    assert p.returncode == 0
    for word in ("nominal", "case1", "case2", "bwb_uav"):
        assert word in p.stdout


def test_main_command_runs_all_three_controllers(tmp_path):
    out = tmp_path / "case2"
    p = cli("run", "--scenario", "case2", "--out", str(out))
    assert p.returncode == 0, p.stderr
    doc = json.loads((out / "metrics.json").read_text())
    assert list(doc["controllers"]) == ["baseline", "acrc", "nn"]
    for name in ("acrc", "nn"):
        ts = pd.read_csv(out / f"timeseries_{name}.csv")
        for c in ("u_ad_elevator_deg", "u_ad_throttle_norm", "model_error_altitude_m", "adaptive_param_norm"):
            assert c in ts.columns
    assert (out / "adaptive_elevator.png").is_file()
