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


def short_case1(tmp_path, duration_s=30.0):
    """Paper case 1 flown for ``duration_s`` instead of 80 s: the sweep machinery's tests need
    cells that fly, not whole flights (the suite's time)."""
    from pathlib import Path

    text = Path(scenario.load("case1").source).read_text()
    assert "duration_s = 80.0" in text
    path = tmp_path / "case1_short.toml"
    path.write_text(text.replace("duration_s = 80.0", f"duration_s = {duration_s}"))
    return path


def metrics_of(records):
    return {r["key"]: (r["status"], round(r["altitude_error_rms_m"], 9)) for r in records}


@pytest.mark.slow
def test_two_dask_workers_give_the_serial_metrics(tmp_path):
    src = short_case1(tmp_path)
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
    args = [sys.executable, "-m", "acrc_jsb.cli", "sweep", "--scenario", str(short_case1(tmp_path, 20.0)),
            "--altitude-m", "400:2400:3", "--speed-kmh", "95:125:3", "--controllers", "baseline,acrc", "--workers", "2", "--out", str(out)]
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
    assert 5 <= len(before) < 18, len(before)
    r = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in cells_file.read_text().splitlines() if x.strip()]
    keys = [x["key"] for x in lines]
    assert len(set(keys)) == 18                       # every cell, once
    assert len(keys) == 18                            # none repeated
    after = {x["key"]: x for x in lines}
    assert all(after[k] == v for k, v in before.items())     # finished cells kept as they were
    assert len(pd.read_csv(out / "sweep.csv")) == 18


def test_sweep_arguments_and_folders_are_checked(tmp_path):
    with pytest.raises(ScenarioError, match=r"--altitude-m = '200:3500': give lo:hi:n"):
        sweep.parse_grid("200:3500", "--altitude-m")
    with pytest.raises(ScenarioError, match="need lo <= hi"):
        sweep.parse_grid("900:100:3", "--speed-kmh")
    assert sweep.parse_grid("90:130:5", "s") == [90.0, 100.0, 110.0, 120.0, 130.0]
    (tmp_path / "x").mkdir()
    with pytest.raises(OutputError, match="pass --resume to finish it or --force"):
        sweep.run(scenario.load("case1").source, tmp_path / "x", [1000.0], [100.0], ["baseline"], workers=0)


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_worker_killed_half_way_through_a_sweep_on_a_real_scheduler(tmp_path):
    """A Dask scheduler and two worker processes on the loopback address, as on a cluster; one
    worker is killed half-way: the other finishes its cells, and every cell is recorded once."""
    from pathlib import Path

    dask = str(Path(sys.executable).with_name("dask"))
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(1.0)
        workers = [subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1",
                                     "--no-dashboard", "--name", f"w{k}"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
                   for k in range(2)]
        procs += workers
        from dask.distributed import Client

        with Client(address, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        out = tmp_path / "sw"
        p = subprocess.Popen([sys.executable, "-m", "acrc_jsb.cli", "sweep", "--scenario", str(short_case1(tmp_path)),
                              "--altitude-m", "400:2400:3", "--speed-kmh", "95:125:3", "--controllers",
                              "baseline,acrc", "--scheduler", address, "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        cells_file = out / "cells.jsonl"
        deadline = time.time() + 240
        while time.time() < deadline and p.poll() is None:
            if cells_file.exists() and len(cells_file.read_text().splitlines()) >= 6:
                break
            time.sleep(0.05)
        os.killpg(workers[0].pid, signal.SIGKILL)          # half-way: 6 of 18 cells recorded
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
        keys = [json.loads(x)["key"] for x in cells_file.read_text().splitlines() if x.strip()]
        assert len(keys) == 18 and len(set(keys)) == 18       # every cell, once
        assert len(pd.read_csv(out / "sweep.csv")) == 18
    finally:
        for q in procs:
            try:
                os.killpg(q.pid, signal.SIGKILL) if q is not procs[0] else q.kill()
            except ProcessLookupError:
                pass
            q.wait()


def test_an_unreachable_scheduler_fails_in_seconds_and_leaves_nothing(tmp_path):
    out = tmp_path / "sw"
    r = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "sweep", "--scenario", "case1", "--altitude-m",
                        "400:800:2", "--speed-kmh", "95:125:2", "--scheduler", f"tcp://127.0.0.1:{_free_port()}",
                        "--scheduler-timeout", "2", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 3 and "no Dask scheduler answered within 2 s" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_a_scheduler_killed_half_way_through_a_sweep_is_one_line_and_keeps_the_records(tmp_path):
    """Pass 34 (b2): the scheduler gone mid-study, tornado's "Exception in callback" lines (a lost
    scheduler's callbacks, several tracebacks long) reached stderr before the tool's one line."""
    from pathlib import Path

    dask = str(Path(sys.executable).with_name("dask"))
    address = f"tcp://127.0.0.1:{_free_port()}"
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                                  "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 start_new_session=True)
    worker = None
    try:
        time.sleep(1.0)
        worker = subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        from dask.distributed import Client

        with Client(address, timeout=30) as c:
            c.wait_for_workers(1, timeout=60)
        out = tmp_path / "sw"
        p = subprocess.Popen([sys.executable, "-m", "acrc_jsb.cli", "sweep", "--scenario",
                              str(short_case1(tmp_path, 10.0)), "--altitude-m", "400:2400:3", "--speed-kmh",
                              "95:125:3", "--controllers", "baseline", "--scheduler", address,
                              "--scheduler-timeout", "3", "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        cells_file = out / "cells.jsonl"
        deadline = time.time() + 240
        while time.time() < deadline and p.poll() is None:
            if cells_file.exists() and len(cells_file.read_text().splitlines()) >= 2:
                break
            time.sleep(0.05)
        os.killpg(scheduler.pid, signal.SIGKILL)          # two of nine cells recorded
        _, err = p.communicate(timeout=300)
        assert p.returncode == 3, err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert "what was finished is recorded there" in err, err
        keys = [json.loads(x)["key"] for x in cells_file.read_text().splitlines() if x.strip()]
        assert 2 <= len(keys) < 9 and len(set(keys)) == len(keys)
    finally:
        for q in (scheduler, worker):
            if q is not None:
                try:
                    os.killpg(q.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                q.wait()
