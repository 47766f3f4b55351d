"""Envelope sweeps on Dask: the same metrics as serial runs; an interrupted sweep resumes exactly."""
import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from acrc_jsb.studies import scenario, sweep
from acrc_jsb.errors import OutputError, ScenarioError

ALT = [600.0, 1400.0]
SPD = [100.0, 115.0]


def metrics_of(records):
    return {r["key"]: (r["status"], round(r["altitude_error_rms_m"], 9)) for r in records}


@pytest.mark.slow
def test_two_dask_workers_give_the_serial_metrics(tmp_path):
    src = scenario.load("case1").source
    serial = sweep.run(src, tmp_path / "serial", ALT, SPD, ["baseline", "acrc"], workers=0, progress=False)
    dask = sweep.run(src, tmp_path / "dask", ALT, SPD, ["baseline", "acrc"], workers=2, progress=False)
    assert len(serial) == 8 and metrics_of(serial) == metrics_of(dask)
    df = pd.read_csv(tmp_path / "dask" / "sweep.csv")
    assert len(df) == 8 and set(df.status) == {"ok"}
    for name in ("heatmap_rms_baseline.png", "heatmap_rms_acrc.png", "heatmap_acrc_vs_baseline.png", "worst.md"):
        assert (tmp_path / "dask" / name).is_file()


def test_the_cell_is_the_scenario_moved_to_the_grid_point(tmp_path):
    src = scenario.load("case1").source
    rec = sweep.run_cell(src, None, None, {"key": "k", "altitude_m": 1000.0, "speed_kmh": 100.0,
                                           "controller": "baseline", "seed": 0})
    ref = json.loads(open(scenario.SCENARIO_DIR.parent / "tests" / "reference" / "metrics_case1.json").read())
    assert rec["altitude_error_rms_m"] == pytest.approx(ref["controllers"]["baseline"]["altitude_error_rms_m"], rel=1e-9)


def test_untrimmable_cells_are_recorded_not_fatal():
    src = scenario.load("case1").source
    rec = sweep.run_cell(src, None, None, {"key": "k", "altitude_m": 1000.0, "speed_kmh": 50.0,
                                           "controller": "baseline", "seed": 0})
    assert rec["status"] == "untrimmable" and "trim" in rec["reason"]


@pytest.mark.slow
def test_a_killed_sweep_resumes_losing_and_repeating_no_cell(tmp_path):
    out = tmp_path / "sw"
    args = [sys.executable, "-m", "acrc_jsb.cli", "sweep", "--scenario", "case1", "--altitude-m", "400:2400:4",
            "--speed-kmh", "95:125:3", "--controllers", "baseline,acrc", "--workers", "2", "--out", str(out)]
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    cells_file = out / "cells.jsonl"
    deadline = time.time() + 240
    while time.time() < deadline:
        if cells_file.exists() and len(cells_file.read_text().splitlines()) >= 5:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    before = sweep.Record(cells_file).done()
    assert 5 <= len(before) < 24, len(before)
    r = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in cells_file.read_text().splitlines() if x.strip()]
    keys = [x["key"] for x in lines]
    assert len(set(keys)) == 24                       # every cell, once
    assert len(keys) == 24                            # none repeated
    after = {x["key"]: x for x in lines}
    assert all(after[k] == v for k, v in before.items())     # finished cells kept as they were
    assert len(pd.read_csv(out / "sweep.csv")) == 24


def test_sweep_arguments_and_folders_are_checked(tmp_path):
    with pytest.raises(ScenarioError, match=r"--altitude-m = '200:3500': give lo:hi:n"):
        sweep.parse_grid("200:3500", "--altitude-m")
    with pytest.raises(ScenarioError, match="need lo <= hi"):
        sweep.parse_grid("900:100:3", "--speed-kmh")
    assert sweep.parse_grid("90:130:5", "s") == [90.0, 100.0, 110.0, 120.0, 130.0]
    (tmp_path / "x").mkdir()
    with pytest.raises(OutputError, match="pass --resume to finish it or --force"):
        sweep.run(scenario.load("case1").source, tmp_path / "x", [1000.0], [100.0], ["baseline"], workers=0)
