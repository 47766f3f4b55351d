"""What happens when things go wrong: divergence, interruption, existing outputs, determinism."""
import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from acrc_jsb.outputs import results
from acrc_jsb.studies import runner, scenario
from acrc_jsb.errors import OutputError
from acrc_jsb.sim.jsbsim_adapter import Simulator


def cli(*args):
    return subprocess.run([sys.executable, "-m", "acrc_jsb.cli", *args], capture_output=True, text=True, timeout=600)


def test_a_diverging_controller_is_stopped_and_reported_while_others_run(design, tmp_path):
    doc = {"duration_s": 40.0, "initial": {"altitude_above_design_m": 2800.0, "speed_factor_of_design": 0.79},
           # the protections off, so that an absurd learning rate can drive the aircraft out of its envelope
           "controllers": {"run": ["baseline", "acrc"], "acrc": {
               "gamma": [400.0, 400.0], "authority_deg": 30.0, "input_filter_radps": 0.0,
               "alpha_protection_deg": [-90.0, 90.0], "airspeed_protection_kmh": [1.0, 0.5]}}}
    sc = scenario.from_document(doc, "diverge.toml")
    base = runner.fly(sc, "baseline", dp=design)
    bad = runner.fly(sc, "acrc", dp=design)
    assert base.status == "ok"
    assert bad.status == "diverged"
    assert "left the envelope" in bad.reason and "at t = " in bad.reason
    assert 0 < bad.extra["ended_at_s"] < 40.0
    assert len(bad.timeseries) < len(base.timeseries)
    m = results.metrics_document(sc, [base, bad])
    assert m["controllers"]["acrc"]["status"] == "diverged" and "reason" in m["controllers"]["acrc"]
    assert "diverged" in results.comparison_table(m)


def test_the_envelope_reason_names_the_quantity():
    env = runner.Envelope({"envelope": {"altitude_m": [0, 3500], "speed_kmh": [75, 160], "alpha_deg": [-15, 20]}})
    assert env.reason(3.0, 100.0, 30.0, np.radians(25)) == "alpha 25.0 deg left the envelope [-15, 20] deg at t = 3.00 s"
    assert env.reason(3.0, 100.0, 15.0, 0.0).startswith("airspeed 54.0 km/h left the envelope [75, 160] km/h")
    assert env.reason(1.0, float("nan"), 30.0, 0.0) == "non-finite state at t = 1.00 s"
    assert env.reason(1.0, 100.0, 30.0, 0.0) == ""


def test_an_interrupted_flight_keeps_what_it_flew(design, monkeypatch):
    sc = scenario.load("case1")
    real = Simulator.reader

    def reader(self):
        read = real(self)
        calls = {"n": 0}

        def interrupted_at_the_800th_step():
            calls["n"] += 1
            if calls["n"] == 801:          # the first read sets the step up, then one per step
                raise KeyboardInterrupt
            return read()
        return interrupted_at_the_800th_step
    monkeypatch.setattr(Simulator, "reader", reader)
    with pytest.raises(KeyboardInterrupt) as caught:       # re-raised, carrying what was flown
        runner.fly(sc, "acrc", dp=design)
    r = caught.value.partial
    assert r.status == "interrupted" and r.reason == "interrupted after t = 7.98 s"
    assert len(r.timeseries) == 799 and np.isfinite(r.timeseries.altitude_m).all()
    results = []
    interrupt = runner.fly_all(dataclasses.replace(sc, controllers=["baseline", "acrc", "nn"]), results)
    assert isinstance(interrupt, KeyboardInterrupt)
    assert [x.status for x in results] == ["interrupted", "interrupted", "interrupted"]
    assert len(results[0].timeseries) == 799 and len(results[2].timeseries) == 0


def test_partial_results_are_marked_and_never_replace_a_finished_run(design, tmp_path):
    sc = scenario.load("case1", controllers=["baseline"])
    r = runner.fly(sc, "baseline", dp=design)
    r.status, r.reason = "interrupted", "interrupted at t = 10.00 s"
    doc = results.write_run(tmp_path / "case1", sc, [r], plots=False, partial=True)
    assert doc["written_to"].endswith("case1.partial")
    on_disk = json.loads((tmp_path / "case1.partial" / "metrics.json").read_text())
    assert on_disk["complete"] is False and on_disk["controllers"]["baseline"]["status"] == "interrupted"
    assert not (tmp_path / "case1").exists()


def test_an_existing_output_folder_needs_force(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    p = cli("run", "--scenario", "case1", "--controllers", "baseline", "--out", str(out), "--no-plots")
    assert p.returncode == 2
    assert "already exists; pass --force to replace it" in p.stderr and "Traceback" not in p.stderr
    assert (out / "keep.txt").read_text() == "mine"
    with pytest.raises(OutputError, match="is a file"):
        results.check_destination(out / "keep.txt", True)


def test_identical_inputs_give_byte_identical_outputs(tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"r{k}"
        p = cli("run", "--scenario", "case2", "--out", str(out), "--no-plots")
        assert p.returncode == 0, p.stderr
        outs.append(out)
    for name in ("metrics.json", "timeseries_baseline.csv", "timeseries_acrc.csv", "timeseries_nn.csv"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


def test_a_crashing_controller_is_reported_and_the_others_still_fly(tmp_path, monkeypatch, capsys):
    from acrc_jsb import cli
    from acrc_jsb.control import network

    def broken(*args, **kwargs):
        raise ZeroDivisionError("simulated bug in the network element")
    monkeypatch.setattr(network.NetworkElement, "__init__", broken)
    out = tmp_path / "run"
    code = cli.main(["run", "--scenario", "case1", "--out", str(out), "--no-plots"])
    assert code == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["controllers"]["nn"]["status"] == "failed"
    assert "simulated bug" in doc["controllers"]["nn"]["reason"]
    assert doc["controllers"]["baseline"]["status"] == "ok" and doc["controllers"]["acrc"]["status"] == "ok"
    assert "failed" in capsys.readouterr().out
