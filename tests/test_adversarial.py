"""What the adversarial passes found, each class kept as a test: one line and exit 2 for a bad
input, nothing written or lost, nothing accepted and then ignored."""
import json
import math
import os
import re
import shutil
import signal
import warnings
from pathlib import Path

import numpy as np
import pytest

from acrc_jsb import cli
from acrc_jsb.sim import airframe
from acrc_jsb.studies import tasks

SHORT = '''duration_s = 2.0
[initial]
altitude_above_design_m = 0.0
speed_factor_of_design = 1.0
[controllers]
run = ["baseline", "acrc"]
'''


def one_line(capsys, status, code=2):
    err = capsys.readouterr().err.strip().splitlines()
    assert status == code, err
    assert len(err) == 1 and err[0].startswith("acrc-jsb: error: "), err
    return err[0]


GRID = ["--altitude-m", "200:200:1", "--speed-kmh", "120:120:1"]


@pytest.mark.parametrize("argv,message", [
    (["sweep", "--scenario", "case1", *GRID, "--scheduler", "not a url"], "--scheduler = 'not a url': give a Dask"),
    (["sweep", "--scenario", "case1", *GRID, "--scheduler", ""], "--scheduler = '': give a Dask"),
    (["sweep", "--scenario", "case1", *GRID, "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
     "give one of them"),
    (["sweep", "--scenario", "case1", *GRID, "--scheduler-timeout", "3"], "applies to --scheduler only"),
    (["sweep", "--scenario", "case1", *GRID, "--out", ""], "--out = '': give a folder"),
    (["run", "--scenario", "case1", "--out", ""], "--out = '': give a folder"),
    (["margins", "--scenario", "case2", "--out", "x", "--workers", "0"], "--out 'x', --workers 0: given with --scenario"),
    (["margins", "--controllers", "baseline"], "the baseline is the reference, not an adaptive element"),
    (["tune", "--controllers", "baseline"], "--controllers = 'baseline': the baseline is the reference"),
    (["tune", "--controllers", "zzz"], "the command line: --controllers = 'zzz': unknown controller"),
    (["run", "--scenario", "case1", "--scenario", "case2"], "--scenario given twice"),
    (["run", "--scenario", "case1", "--duration-s", "abc"], "invalid float value: 'abc'"),
    (["run", "--scenario", "case1", "--bogus"], "unrecognized arguments: --bogus"),
    (["regression", "extra"], "acrc-jsb regression: unrecognized arguments: extra (see acrc-jsb regression --help)"),
    (["--frob", "run", "--scenario", "case1"], "acrc-jsb: unrecognized arguments: --frob (see acrc-jsb --help)"),
    (["run", "--scenario", "case1", "--bogus", "1"], "acrc-jsb run: unrecognized arguments: --bogus 1 (see acrc-jsb run"),
    (["evaluate", "--set", "acrc.gamma=1", "--set", "acrc.gamma=2"], "acrc.gamma is set twice"),
    (["reproduce", "--out", "/"], "give a folder of its own"),
    (["sweep", "--scenario", "case1", *GRID, "--out", "/proc/acrc-jsb-sweep"], "cannot write there"),
])
def test_command_line_combinations(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        status = cli.main(argv)
    except SystemExit as exc:               # argparse's own errors, in the project's one line
        status = exc.code
    assert message in one_line(capsys, status)
    assert list(tmp_path.iterdir()) == []


def test_json_files_are_checked_before_the_work_and_not_replaced_without_force(tmp_path, capsys):
    mine = tmp_path / "mine.json"
    mine.write_text("my notes")
    assert "already exists; pass --force" in one_line(capsys, cli.main(["design", "--no-check", "--json", str(mine)]))
    assert mine.read_text() == "my notes"
    assert "its folder does not exist" in one_line(capsys, cli.main(["bench", "--json", str(tmp_path / "no" / "b.json")]))
    assert "give a file name, not a folder" in one_line(capsys, cli.main(["design", "--json", str(tmp_path)]))


def _users_uav(tmp_path, edit=None, profile_dir=False):
    dst = tmp_path / "ac" / "bwb_uav"
    shutil.copytree(airframe.REPO_AIRCRAFT / "bwb_uav", dst)
    if profile_dir:
        (dst / "profile.toml").unlink()
        (dst / "profile.toml").mkdir()
    elif edit:
        text = (dst / "profile.toml").read_text()
        (dst / "profile.toml").write_text(edit(text))
    return str(tmp_path / "ac")


@pytest.mark.parametrize("case,message", [
    ("profile_dir", "profile.toml: is not a file"),
    ("narrow_alpha", "alpha_protection_deg = None: the default, the envelope's alpha_deg [-4, 6] narrowed"),
    ("unknown_gain", "baseline.gains.k_thetaa = 2.0: unknown key"),
])
def test_profiles_that_would_fly_wrongly_are_refused(case, message, tmp_path, capsys):
    edits = {"narrow_alpha": lambda t: t.replace("alpha_deg = [-15.0, 20.0]", "alpha_deg = [-4.0, 6.0]"),
             "unknown_gain": lambda t: t.replace('design = "fixed"', 'design = "fixed"\n[baseline.gains]\nk_thetaa = 2.0')}
    ac = _users_uav(tmp_path, edits.get(case), profile_dir=case == "profile_dir")
    scen = tmp_path / "s.toml"
    scen.write_text(SHORT)
    out = tmp_path / "out" / "deep" / "run"
    status = cli.main(["run", "--scenario", str(scen), "--aircraft-dir", ac, "--out", str(out), "--no-plots"])
    assert message in one_line(capsys, status)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text,message", [
    (SHORT + "[[faults]]\ntime_s = 1.0\nkind = 'mass_change'\ndelta_kg = -1000.0\n",
     "faults[0].delta_kg = -1000: takes off more than the payload"),
    (SHORT.replace("altitude_above_design_m = 0.0", "altitude_m = 4400.0").replace(
        "speed_factor_of_design = 1.0", "speed_kmh = 80.0"), "JSBSim finds no steady level flight"),
])
def test_bad_input_found_in_the_preflight_writes_nothing(text, message, tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(text)
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o" / "deep" / "run"), "--no-plots"])
    assert message in one_line(capsys, status)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_a_fault_the_aircraft_cannot_take_is_bad_input(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(SHORT + "[[faults]]\ntime_s = 1.0\nkind = 'pitch_damping'\nfactor = 0.5\n")
    status = cli.main(["run", "--scenario", str(scen), "--aircraft", "c172x", "--out", str(tmp_path / "o"), "--no-plots"])
    assert "needs the property 'fault/pitch-damping-factor'" in one_line(capsys, status)
    assert not (tmp_path / "o").exists()


def test_a_users_latest_is_left_alone(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "case1").mkdir(parents=True)
    (tmp_path / "runs" / "case1" / "latest").write_text("my file")
    assert cli.main(["run", "--scenario", "case1", "--controllers", "baseline", "--duration-s", "1", "--no-plots"]) == 0
    assert "is not a link this tool made" in capsys.readouterr().err
    assert (tmp_path / "runs" / "case1" / "latest").read_text() == "my file"


def test_records_that_are_not_their_tasks_are_flown_again(tmp_path):
    todo = [{"key": f"k{i}", "altitude_m": 200.0 + i, "controller": "acrc", "seed": 0} for i in range(3)]
    path = tmp_path / "cells.jsonl"
    good = {"key": "k0", "altitude_m": 200.0, "controller": "acrc", "seed": 0, "status": "ok",
            "altitude_error_rms_m": 1.0}
    lines = [json.dumps(good),
             json.dumps({"key": "k1"}),                                              # key only
             json.dumps({**good, "key": "k2", "altitude_m": 202.0, "controller": "nn"}),   # not its task's
             json.dumps({**good, "key": "k9"}),                                      # off the grid
             '{"key": "k2", "altitude_error_rms_m": NaN, "status": "ok"}',           # not strict JSON
             '{"key": "k2", "x": ' + "[" * 5000 + "]" * 5000 + "}",                   # nested beyond reason
             json.dumps({**good, "key": "k1", "altitude_m": 201.0, "altitude_error_rms_m": "1.0"})]  # a string metric
    path.write_text("\n".join(lines) + "\n")
    done = tasks.Record(path).done(todo, valid=lambda r: "status" in r and tasks.finite_or_none(
        r, ("altitude_error_rms_m",)))
    assert list(done) == ["k0"]
    flown = []
    tasks.run(todo, lambda t: flown.append(t["key"]) or {**t, "status": "ok", "altitude_error_rms_m": 1.0},
              tasks.Record(path), workers=0, progress=False)
    assert flown == ["k1", "k2"]


def test_resuming_after_the_inputs_changed_is_refused(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(SHORT.replace('run = ["baseline", "acrc"]', 'run = ["baseline"]'))
    out = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), *GRID, "--workers", "0", "--out", str(out)]
    assert cli.main(argv) == 0
    capsys.readouterr()
    scen.write_text(scen.read_text().replace("duration_s = 2.0", "duration_s = 3.0"))
    status = cli.main([*argv, "--resume"])
    assert "this folder holds a different study (acrc-jsb sweep; differs in inputs_sha256)" in one_line(capsys, status)


def test_sweep_force_removes_nothing_from_a_folder_it_did_not_write(tmp_path, capsys):
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    for name, text in (("sweep.json", "my own json"), ("worst.md", "my notes"), ("heatmap_holiday.png", "a photo")):
        (theirs / name).write_text(text)
    status = cli.main(["sweep", "--scenario", "case1", *GRID, "--workers", "0", "--out", str(theirs), "--force"])
    assert "this folder was not written by this command" in one_line(capsys, status)
    assert sorted(p.read_text() for p in theirs.iterdir()) == ["a photo", "my notes", "my own json"]


def test_finite_or_none():
    assert tasks.finite_or_none({"a": 1.0, "b": None}, ("a", "b", "c"))
    assert not tasks.finite_or_none({"a": math.inf}, ("a",))
    assert not tasks.finite_or_none({"a": True}, ("a",))


def test_a_second_study_into_a_folder_being_written_is_refused(tmp_path, capsys):
    """A --resume started while the first sweep still writes the same folder: the first holds the
    folder's lock (here: this test, through a file of its own)."""
    from acrc_jsb.outputs import results

    out = tmp_path / "sw"
    results.take_lock(tmp_path / ".sw.lock", out)
    try:
        status = cli.main(["sweep", "--scenario", "case1", *GRID, "--workers", "0", "--out", str(out)])
    finally:
        results.release_lock(tmp_path / ".sw.lock")
    assert f"another acrc-jsb process ({os.getpid()}) is writing this folder" in one_line(capsys, status)
    assert not out.exists()


# The second pass: what it found, each class kept as a test.

BARE = "duration_s = 2.0\n[initial]\naltitude_above_design_m = 0.0\nspeed_factor_of_design = 1.0\n"


@pytest.mark.parametrize("text,message", [
    (BARE + "[[faults]]\ntime_s = 1.0\nkind = ['engine_power']\nfactor = 0.5\n", "faults[0].kind = ['engine_power']"),
    (BARE + "[[faults]]\ntime_s = 1.0\nkind = {a = 1}\nfactor = 0.5\n", "faults[0].kind = {'a': 1}"),
    (BARE + "[disturbances]\ngust = { time_s = 1.0, magnitude_mps = 5.0, direction = [0.0, -0.0, 0.0] }\n",
     "disturbances.gust.direction = [0.0, -0.0, 0.0]: must be a non-zero"),
    (SHORT + "[controllers.acrc]\nintervals = [[-1e308, 1e308], [-0.6, 0.6]]\n", "controllers.acrc.intervals"),
    (SHORT + "[controllers.acrc]\ndelay_s = 0.004\n", "controllers.acrc.delay_s = 0.004: must be a whole number of "
                                                      "control steps (1/control_hz = 0.01 s): 0 or 0.01"),
    (BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 10.0\n[[commands]]\ntime_s = 1.0\naltitude_change_m = -10.0\n",
     "commands[1].time_s = 1.0: commands[0] sets the altitude command at the same time"),
    (BARE + "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\nfactor = 0.2\n"
            "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\nfactor = 0.9\n",
     "faults[1].time_s = 1.0: faults[0] is a engine_power fault at the same time"),
])
def test_second_pass_scenarios_refused_in_one_line(text, message, tmp_path, capsys):
    refused_run(text, message, tmp_path, capsys)


def refused_run(text, message, tmp_path, capsys):
    """``run`` of a scenario with ``text``: one line holding ``message``, exit 2, nothing written."""
    scen = tmp_path / "s.toml"
    scen.write_text(text)
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert message in one_line(capsys, status)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_a_step_and_another_command_at_the_same_time_both_fly(tmp_path):
    from acrc_jsb.studies import scenario

    sc = scenario.from_document({**__import__("tomllib").loads(BARE), "commands": [
        {"time_s": 1.0, "altitude_change_m": 10.0}, {"time_s": 1.0, "heading_change_deg": 5.0}]}, "ok.toml")
    assert len(sc.commands) == 2


def test_turbulence_that_the_low_altitude_model_ignores_is_named(tmp_path):
    from acrc_jsb.studies import scenario

    at_400_m = BARE.replace("altitude_above_design_m = 0.0", "altitude_above_design_m = 200.0")
    doc = {**__import__("tomllib").loads(at_400_m), "disturbances": {"turbulence": {"severity": 6}}}
    sc = scenario.from_document(doc, "t.toml")        # weaker between 1000 and 2000 ft (absent below: refused)
    assert any("windspeed_20ft_mps is 0" in w for w in sc.warnings), sc.warnings
    doc = {**__import__("tomllib").loads(BARE), "disturbances": {"turbulence": {"severity": 6}}}
    doc["disturbances"]["turbulence"]["windspeed_20ft_mps"] = 15.0      # at 200 m the wind alone sets it
    warnings = scenario.from_document(doc, "t.toml").warnings
    assert not any("is 0" in w for w in warnings) and any("severity changes nothing here" in w for w in warnings)


def _suite(tmp_path, part="held_out"):
    (tmp_path / "s.toml").write_text(BARE)
    (tmp_path / "g.toml").write_text(f'name = "g"\n[[scenarios]]\nscenario = "s.toml"\n'
                                     f'variants = ["calm"]\npart = "{part}"\n')
    return str(tmp_path / "g.toml")


@pytest.mark.parametrize("argv,message", [
    (["evaluate", "--controllers", "baseline,baseline", "--workers", "0"], "names 'baseline' twice"),
    (["sweep", "--scenario", "S", "--controllers", "acrc,acrc", *GRID, "--workers", "0"], "names 'acrc' twice"),
    (["margins", "--controllers", "baseline", "--workers", "0"], "the baseline is the reference"),
    (["margins", "--scenario", "S", "--controllers", "acrc,acrc"], "names 'acrc' twice"),
    (["tune", "--controllers", "acrc", "--workers", "0"], "no scenario has part = \"tuning\""),
    (["evaluate", "--workers", "0", "--resume", "--force"], "--resume, --force: give one of them"),
    (["sweep", "--scenario", "S", "--altitude-m", "200:200.0004:3", "--speed-kmh", "120:120:1"],
     "points 0.0002 apart; they must be at least 0.001 apart"),
    (["sweep", "--scenario", "S", "--altitude-m", "200:200:5", "--speed-kmh", "120:120:1"], "points 0 apart"),
    (["run", "--scenario", "S", "--out", "x" * 300], "is 300 bytes long; at most 215 are allowed"),
    (["design", "--no-check", "--json", "y" * 300], "--json: the name"),
])
def test_second_pass_command_lines(argv, message, tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    monkeypatch.chdir(tmp_path)
    argv = [a.replace("S", str(tmp_path / "s.toml")) if a == "S" else a for a in argv]
    if argv[0] in ("evaluate", "tune") or (argv[0] == "margins" and "--scenario" not in argv):
        argv += ["--suite", suite]
    before = sorted(p.name for p in tmp_path.iterdir())
    try:
        status = cli.main(argv)
    except SystemExit as exc:
        status = exc.code
    assert message in one_line(capsys, status)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_json_over_a_link_a_pipe_or_a_device_is_refused_even_with_force(tmp_path, capsys):
    link = tmp_path / "l.json"
    link.symlink_to(tmp_path / "nowhere.json")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for target, what in ((link, "is a symbolic link"), (fifo, "is not a regular file"),
                         (Path(os.devnull), "is not a regular file")):
        for force in ([], ["--force"]):
            assert what in one_line(capsys, cli.main(["design", "--no-check", "--json", str(target), *force]))
    assert link.is_symlink() and not (tmp_path / "nowhere.json").exists() and fifo.is_fifo()


def test_run_force_keeps_other_commands_folders_and_users_files(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    sw = tmp_path / "swp"
    assert cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "200:200:1", "--speed-kmh", "120:120:1",
                     "--workers", "0", "--out", str(sw)]) == 0
    before = sorted(p.name for p in sw.iterdir())
    capsys.readouterr()
    assert "holds an acrc-jsb" in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--no-plots",
                                                            "--out", str(sw), "--force"]))
    assert sorted(p.name for p in sw.iterdir()) == before
    mine = tmp_path / "mine"
    assert cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(mine)]) == 0
    (mine / "notes.txt").write_text("my analysis")
    capsys.readouterr()
    assert "also holds 'notes.txt'" in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--no-plots",
                                                                 "--out", str(mine), "--force"]))
    assert (mine / "notes.txt").read_text() == "my analysis"
    (mine / "notes.txt").unlink()
    assert cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(mine), "--force"]) == 0


def test_reproduce_does_not_replace_a_users_claims(tmp_path, capsys):
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "claims.md").write_text("MY OWN CLAIMS")
    for extra in ([], ["--force"]):
        status = cli.main(["reproduce", "--quick", "--no-plots", "--out", str(theirs), *extra])
        assert "already holds what acrc-jsb reproduce did not write" in one_line(capsys, status)
    assert (theirs / "claims.md").read_text() == "MY OWN CLAIMS"
    assert sorted(p.name for p in theirs.iterdir()) == ["claims.md"]


def test_a_record_that_is_a_link_is_not_written_through(tmp_path):
    outside = tmp_path / "outside.jsonl"
    outside.write_text('{"key": "a"}\n')
    rec = tmp_path / "study" / "tasks.jsonl"
    rec.parent.mkdir()
    rec.symlink_to(outside)
    from acrc_jsb.errors import OutputError

    with pytest.raises(OutputError, match="is a symbolic link"):
        tasks.Record(rec).done()
    with pytest.raises(OSError):
        tasks.Record(rec).append({"key": "b"})
    assert outside.read_text() == '{"key": "a"}\n'


def test_an_aircraft_folder_without_its_model_is_refused_not_replaced(tmp_path, capsys):
    ac = _users_uav(tmp_path)
    xml = tmp_path / "ac" / "bwb_uav" / "bwb_uav.xml"
    xml.unlink()
    xml.mkdir()
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["run", "--scenario", str(scen), "--aircraft-dir", ac, "--out", str(tmp_path / "o"), "--no-plots"])
    assert "has no model file bwb_uav.xml (not a file)" in one_line(capsys, status)


def _plugin(tmp_path, monkeypatch, name, body):
    (tmp_path / f"{name}.py").write_text(body)
    monkeypatch.syspath_prepend(str(tmp_path))


ELEMENT_HEAD = ("from acrc_jsb.control.element import AdaptiveElement\nfrom acrc_jsb.schema import Number\n"
                "class E(AdaptiveElement):\n    n_params = 1\n    def update(self, s, dt, active): pass\n"
                "    def param_norm(self): return 0.0\n")


@pytest.mark.parametrize("name,body,message", [
    ("exits_on_import", "import sys\nsys.exit(0)\n", "cannot import module 'exits_on_import': SystemExit: 0"),
    ("plain_settings", ELEMENT_HEAD + "    SETTINGS = {'gain': 1.0}\n    def evaluate(self, x): return self.u\n",
     "its SETTINGS['gain'] = 1.0 is not an acrc_jsb.schema field"),
])
def test_elements_that_break_the_interface_are_bad_input(name, body, message, tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, name, body)
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["run", "--scenario", str(scen), "--controllers", f"baseline,{name}:E", "--out",
                       str(tmp_path / "o"), "--no-plots"])
    assert message in one_line(capsys, status)
    assert not (tmp_path / "o").exists()


def test_an_element_that_exits_while_flying_fails_alone(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "exits_flying", ELEMENT_HEAD + "    SETTINGS = {'gain': Number(1.0, lo=0.0, hi=10.0)}\n"
            "    def evaluate(self, x): raise SystemExit(0)\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(scen), "--controllers", "baseline,exits_flying:E", "--out", str(out),
                     "--no-plots"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["controllers"]["baseline"]["status"] == "ok"
    assert doc["controllers"]["exits_flying:E"]["status"] == "failed"
    assert "SystemExit" in doc["controllers"]["exits_flying:E"]["reason"]


def test_set_baseline_gains_reach_the_autopilot_under_the_retrofits(tmp_path):
    from acrc_jsb.studies import suite as SU

    s = SU.load(_suite(tmp_path))
    todo = SU.tasks_of(s, ["baseline", "acrc"], settings={"baseline": {"gains": {"k_theta": 3.0}}})
    for t in todo:
        assert SU.scenario_of(t).settings["baseline"]["gains"] == {"k_theta": 3.0}, t["controller"]


def test_an_interrupted_run_never_replaces_an_earlier_partial(tmp_path):
    from acrc_jsb.outputs import results

    out = tmp_path / "pp"
    (tmp_path / "pp.partial").mkdir()
    (tmp_path / "pp.partial" / "mine.txt").write_text("mine")
    dest = results.Destination(out)
    (dest.tmp / "metrics.json").write_text("{}")
    landed = dest.commit(partial=True)
    assert landed.name.startswith("pp.partial.kept-") and (landed / "metrics.json").exists()
    assert (tmp_path / "pp.partial" / "mine.txt").read_text() == "mine"


def test_a_report_under_a_c_locale_with_a_non_ascii_folder(tmp_path):
    """Under LANG=C without UTF-8 coercion a folder named naïve reaches Python as surrogates; the
    report writes them back as the bytes they were, whole (not an empty file and a warning)."""
    from acrc_jsb.outputs import report
    from acrc_jsb.studies import scenario

    sc = scenario.load("nominal")
    folder = tmp_path / "na\udcc3\udcafve"
    folder.mkdir()
    doc = {"scenario": sc.name, "aircraft": sc.aircraft, "complete": True, "controllers": {}}
    path = report.write_report(folder, doc, sc, ["acrc-jsb", "run", "--out", str(folder)], [])
    raw = path.read_bytes()
    assert "naïve".encode() in raw and raw.rstrip().endswith(b"</html>")
    assert not list(folder.glob(".*part"))


def test_a_run_with_stdout_closed_flies_and_writes_its_folder(tmp_path):
    import subprocess
    import sys

    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"
    p = subprocess.run(["sh", "-c", f'"{sys.executable}" -m acrc_jsb.cli run --scenario "{scen}" --no-plots '
                                    f'--out "{out}" >&-'], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "acrc-jsb: warning: stdout is closed: what this command prints is lost; its outputs are still written" \
        in p.stderr
    assert json.loads((out / "metrics.json").read_text())["controllers"]["baseline"]["status"] == "ok"


def test_a_cache_folder_that_cannot_be_written_costs_the_cache_only(tmp_path):
    import os
    import subprocess
    import sys

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    env = {**os.environ, "ACRC_JSB_CACHE_DIR": str(blocker)}
    env.pop("NUMBA_CACHE_DIR", None)
    p = subprocess.run([sys.executable, "-c", "from acrc_jsb.control import jit; print(jit.COMPILED, jit.CACHE)"],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    if p.stdout.split()[0] == "True":           # numba installed: compiled, without a cache, and said so once
        assert p.stdout.split() == ["True", "False"]
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "the compile cache cannot be written" in lines[0], lines


GOOD_REF = json.dumps({"scenario": "case1", "tolerance": {"relative": 0.02, "absolute_m": 0.02}, "controllers": {
    c: {"altitude_error_rms_m": 1, "altitude_error_max_abs_m": 1, "altitude_error_final_abs_m": 1}
    for c in ("baseline", "acrc", "nn")}})


@pytest.mark.parametrize("text,message", [
    (None, "no such reference file"),
    ("{not json", "cannot be read as strict JSON"),
    ('{"controllers": {"acrc": {"altitude_error_rms_m": NaN}}}', "NaN is not strict JSON"),
    (GOOD_REF.replace('"altitude_error_rms_m": 1', '"altitude_error_rms_m": "1"', 1),
     "controllers.baseline.altitude_error_rms_m = '1': must be a finite number"),
    (GOOD_REF.replace('"altitude_error_rms_m": 1', '"altitude_error_rms_m": -1', 1),
     "controllers.baseline.altitude_error_rms_m = -1: must be a finite number, 0 or more"),
    ('{"scenario": "case1", "tolerance": {"relative": 0.02, "absolute_m": 0.02}, "controllers": {}}',
     "must hold the metrics of exactly the controllers"),
    ('{"scenario": "case1", "tolerance": {"relative": 0.5, "absolute_m": 0.02}, "controllers": {}}',
     "tolerance = {'relative': 0.5, 'absolute_m': 0.02}: must be the gate's"),
    ('{"scenario": "case9", "controllers": {}}', "scenario = 'case9': must be 'case1'"),
    # pass 21: what the gate would never read, and a key given twice
    (GOOD_REF.replace('"altitude_error_rms_m": 1', '"altitude_error_rms_m": 1, "airspeed_max_dev_kmh": 999', 1),
     "controllers.baseline.airspeed_max_dev_kmh = 999: not a metric the gate compares"),
    (GOOD_REF.replace('{"scenario"', '{"note": "hi", "scenario"', 1), "note = 'hi': unknown key"),
    (GOOD_REF.replace('"altitude_error_rms_m": 1', '"altitude_error_rms_m": 999.0, "altitude_error_rms_m": 1', 1),
     "the key 'altitude_error_rms_m' is given twice in one table"),
])
def test_a_broken_regression_reference_is_bad_input_not_a_pass_or_a_regression(text, message, tmp_path, monkeypatch,
                                                                              capsys):
    from acrc_jsb.studies import regression

    monkeypatch.setattr(regression, "REFERENCE_DIR", tmp_path)
    for case in regression.CASES:
        if text is not None:
            (tmp_path / f"metrics_{case}.json").write_text(text)
    assert message in one_line(capsys, cli.main(["regression"]))


def test_a_scenario_with_a_byte_order_mark_loads(tmp_path):
    from acrc_jsb.studies import scenario

    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + BARE.encode())
    assert scenario.load(str(p)).duration_s == 2.0


def test_a_scenario_path_that_is_a_folder_or_a_fifo_says_so(tmp_path, capsys):
    import os

    (tmp_path / "d.toml").mkdir()
    os.mkfifo(tmp_path / "f.toml")
    for name, what in (("d.toml", "is a folder"), ("f.toml", "is not a regular file")):
        status = cli.main(["run", "--scenario", str(tmp_path / name), "--out", str(tmp_path / "o")])
        assert what in one_line(capsys, status)


def test_resume_refuses_a_changed_aircraft_profile(tmp_path, capsys):
    ac = _users_uav(tmp_path)
    (tmp_path / "s.toml").write_text(f'aircraft_dir = "{ac}"\n' + BARE)
    (tmp_path / "su.toml").write_text('name = "fp"\n[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\n')
    args = ["evaluate", "--suite", str(tmp_path / "su.toml"), "--controllers", "baseline,acrc", "--workers", "0",
            "--out", str(tmp_path / "ev")]
    assert cli.main(args) in (0, 1)
    before = (tmp_path / "ev" / "tasks.jsonl").read_text()
    prof = tmp_path / "ac" / "bwb_uav" / "profile.toml"
    prof.write_text(prof.read_text().replace("order = 3", "order = 4"))
    capsys.readouterr()
    assert "inputs_sha256" in one_line(capsys, cli.main(args + ["--resume"]))
    assert (tmp_path / "ev" / "tasks.jsonl").read_text() == before


@pytest.mark.parametrize("kwargs,message", [
    ({"settings": {"acrc": None}}, "settings['acrc'] = None: must be a dict"),
    ({"settings": [1]}, "settings = [1]: must be a dict"),
    ({"controllers": "baseline,acrc"}, "controllers = 'baseline,acrc': must be a list"),
    ({"controllers": [1]}, "controllers = [1]: must be a list"),
    ({"duration_s": True}, "duration_s = True: must be a number"),
    ({"duration_s": "20"}, "duration_s = '20': must be a number"),
    ({"aircraft_dir": 5}, "aircraft_dir = 5: must be a name or a path"),
])
def test_the_api_refuses_bad_arguments_in_one_line(kwargs, message):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=None) as caught:
        api.Flight("nominal", **kwargs)
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_the_api_takes_numpy_numbers_and_refuses_bad_write_arguments(tmp_path):
    import numpy as np

    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match="scenario = None"):
        api.Flight(None)
    with pytest.warns(UserWarning, match=r"commands at 10 s, commands at 60 s not flown, being later than two "
                      r"control steps before its end \(0\.98 s\)"):    # named, not dropped silently
        f = api.Flight("nominal", settings={"acrc": {"order": np.int64(4)}}, controllers=["baseline", "acrc"],
                       duration_s=np.float64(1.0))
    result = f.fly()
    for kwargs, message in (({"out_dir": 5}, "out_dir = 5"), ({"out_dir": str(tmp_path / "o"), "plots": "no"},
                                                               "plots = 'no': must be True or False")):
        with pytest.raises(AcrcError, match=message):
            result.write(**kwargs)
    assert not (tmp_path / "o").exists()


def test_an_abstract_element_is_bad_input(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "abstract_el", "from acrc_jsb.control.element import AdaptiveElement\n"
                                                  "class E(AdaptiveElement):\n    SETTINGS = {}\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["run", "--scenario", str(scen), "--controllers", "baseline,abstract_el:E", "--out",
                       str(tmp_path / "o"), "--no-plots"])
    assert "is abstract: it does not define" in one_line(capsys, status)


def test_force_without_json_is_refused_where_it_would_do_nothing(capsys):
    for cmd in (["design", "--no-check", "--force"], ["bench", "--quick", "--force"]):
        assert "--force applies to --json only" in one_line(capsys, cli.main(cmd))


def test_run_force_keeps_a_users_file_that_looks_like_an_output(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(out)]) == 0
    for name in ("holiday.png", "timeseries_mine.csv"):
        (out / name).write_text("mine")
        capsys.readouterr()
        assert f"also holds {name!r}" in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--no-plots",
                                                                   "--out", str(out), "--force"]))
        assert (out / name).read_text() == "mine"
        (out / name).unlink()


def test_an_elevator_fault_on_both_sides_and_one_side_at_one_time_is_refused(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + "[[faults]]\ntime_s = 1.0\nkind = 'elevator_effectiveness'\nfactor = 0.2\nside = 'left'\n"
                           "[[faults]]\ntime_s = 1.0\nkind = 'elevator_effectiveness'\nfactor = 0.9\n")
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert "is a elevator_effectiveness fault at the same time" in one_line(capsys, status)


# The third pass

def test_a_duration_that_is_not_whole_steps_is_refused_and_one_that_drops_events_is_named(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE.replace("duration_s = 2.0", "duration_s = 2.005"))
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert "duration_s = 2.005: must be a whole number of simulation steps" in one_line(capsys, status)
    status = cli.main(["run", "--scenario", "fault_cg_shift", "--duration-s", "2", "--out", str(tmp_path / "o"),
                       "--no-plots", "--controllers", "baseline"])
    err = capsys.readouterr().err
    assert status == 0 and "duration 2 s: " in err and "faults[0] (cg_shift) at 10 s" in err and \
        "not flown, being later than two control steps before its end (1.98 s)" in err


def test_sweep_seeds_where_nothing_is_random_are_refused(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["sweep", "--scenario", str(scen), *GRID, "--seeds", "3",
                       "--workers", "0", "--out", str(tmp_path / "o")])
    assert "nothing in this scenario is random" in one_line(capsys, status)


def test_a_suites_low_altitude_turbulence_without_wind_is_named(tmp_path, capsys):
    from acrc_jsb.studies import suite as SU

    from acrc_jsb.errors import ScenarioError

    (tmp_path / "s.toml").write_text(BARE.replace("altitude_above_design_m = 0.0", "altitude_above_design_m = 200.0"))
    (tmp_path / "st.toml").write_text('name = "st"\nturbulence = { severity = 6, windspeed_20ft_mps = 0.0 }\n'
                                      '[[scenarios]]\nscenario = "s.toml"\nvariants = ["turbulent"]\n')
    SU.check(SU.load(str(tmp_path / "st.toml")), ["baseline"])          # at 400 m: weaker, a warning
    assert "its turbulent variant flies nearly or wholly calm" in capsys.readouterr().err
    (tmp_path / "s.toml").write_text(BARE)                                # at 200 m: none at all, refused
    with pytest.raises(ScenarioError, match=r"st\.toml: turbulence = .*: for s, it has no intensity at 200 m"):
        SU.check(SU.load(str(tmp_path / "st.toml")), ["baseline"])


def test_margins_of_an_element_without_learning_rates_is_bad_input(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "no_rates", ELEMENT_HEAD + "    SETTINGS = {'gain': Number(1.0, lo=0.0, hi=10.0)}\n"
            "    def evaluate(self, x): return self.u\n")
    status = cli.main(["margins", "--scenario", "nominal", "--controllers", "no_rates:E"])
    assert "declares no LEARNING_RATES" in one_line(capsys, status)


def test_the_laws_fly_interpreted_when_numba_is_told_not_to_compile(tmp_path):
    import os
    import subprocess
    import sys

    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "MPLBACKEND": "no_such_backend"}
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", str(scen), "--controllers",
                        "baseline,acrc", "--out", str(tmp_path / "o")], capture_output=True, text=True, env=env,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert {c: m["status"] for c, m in doc["controllers"].items()} == {"baseline": "ok", "acrc": "ok"}
    assert (tmp_path / "o" / "overview.png").exists()


def test_a_profile_delay_is_blamed_on_the_profile(tmp_path, capsys):
    ac = _users_uav(tmp_path, lambda t: t.replace("[retrofit.nn]\n", "[retrofit.nn]\ndelay_s = 0.003\n"))
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["run", "--scenario", str(scen), "--aircraft-dir", ac, "--controllers", "baseline,nn",
                       "--out", str(tmp_path / "o"), "--no-plots"])
    line = one_line(capsys, status)
    assert "profile.toml" in line and "retrofit.nn.delay_s = 0.003" in line


def test_set_baseline_gains_dotted_says_how_to_write_it(tmp_path, capsys):
    suite = _suite(tmp_path)
    status = cli.main(["evaluate", "--suite", suite, "--controllers", "baseline", "--workers", "0", "--out",
                       str(tmp_path / "e"), "--set", "baseline.gains.k_theta=3.0"])
    assert "write --set 'baseline.gains={k_theta = 3.0}'" in one_line(capsys, status)


def test_a_signal_that_arrives_wrapped_by_an_import_is_still_an_interrupt(monkeypatch, capsys):
    """A SIGTERM inside a module's import (a class body's __set_name__) reaches main as a
    RuntimeError caused by it: still exit 143 and one line, not a traceback."""
    from acrc_jsb.errors import Terminated

    def wrapped(args):
        try:
            raise Terminated()
        except Terminated as exc:
            raise RuntimeError("Error calling __set_name__") from exc
    monkeypatch.setattr(cli, "cmd_list", wrapped)
    assert cli.main(["list"]) == 143
    assert capsys.readouterr().err.strip() == "acrc-jsb: interrupted"



# The fourth pass

@pytest.mark.parametrize("text,message", [
    (BARE.replace("altitude_above_design_m = 0.0", "altitude_m = 4500.0").replace(
        "speed_factor_of_design = 1.0", "speed_kmh = 160.0"), "a flight starts inside its edges, not on them"),
    (BARE + 'aircraft_dir = ""\n', "aircraft_dir = '': is empty"),
    (BARE + "[disturbances.sensor_noise]\nseed = 5\n", "sets no standard deviation"),
    (BARE + "[disturbances]\ngust = { time_s = 1.0, magnitude_mps = 0.0 }\n", "a gust of 0 is no gust"),
    (BARE + "[[commands]]\ntime_s = 1.0\n", "commands[0] = {'time_s': 1.0}: sets no command"),
    (SHORT + "[controllers.acrc]\nauthority_throttle = 0.3\n", "sets the throttle channel, which does not adapt"),
    (SHORT + "[controllers.acrc]\nchannel_rates = [1.0, 50.0]\n", "controllers.acrc.channel_rates"),
])
def test_fourth_pass_scenarios_refused(text, message, tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(text.replace('aircraft_dir = ""\n', "") if text.startswith("aircraft_dir") else text)
    if 'aircraft_dir = ""' in text:           # a top-level key: before the first table
        scen.write_text('aircraft_dir = ""\n' + BARE)
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert message in one_line(capsys, status)
    assert not (tmp_path / "o").exists()


def test_a_scenarios_relative_aircraft_dir_is_beside_it(tmp_path, monkeypatch):
    from acrc_jsb.studies import scenario

    sub = tmp_path / "sub"
    shutil.copytree(airframe.REPO_AIRCRAFT / "bwb_uav", sub / "ac" / "bwb_uav")
    (sub / "s.toml").write_text('aircraft_dir = "ac"\n' + BARE)
    monkeypatch.chdir(tmp_path)
    assert scenario.load(str(sub / "s.toml")).aircraft_dir == str((sub / "ac").resolve())


@pytest.mark.parametrize("argv,message", [
    (["sweep", "--scenario", "nominal", "--altitude-m", "200:300:1", "--speed-kmh", "120:120:1"], "n = 1 flies lo only"),
    (["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft-dir", ""], "--aircraft-dir = '': is empty"),
    (["design", "--no-check", "--json", "/proc/x.json"], "its folder cannot be written"),
    (["reproduce", "--out", ""], "--out = '': give a folder"),
    (["run", "--scenario", "nominal", "--aircraft", ""], "--aircraft = '': is empty"),
])
def test_fourth_pass_command_lines(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert message in one_line(capsys, cli.main(argv))
    assert list(tmp_path.iterdir()) == []


def test_force_on_a_symbolic_link_is_refused(tmp_path, capsys):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    status = cli.main(["run", "--scenario", "nominal", "--controllers", "baseline", "--out", str(link), "--force"])
    assert "is a symbolic link" in one_line(capsys, status)
    assert link.is_symlink() and list(real.iterdir()) == []


def test_set_and_api_errors_name_where_the_value_came_from(tmp_path, capsys):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    suite = _suite(tmp_path)
    status = cli.main(["evaluate", "--suite", suite, "--controllers", "baseline,acrc", "--workers", "0", "--out",
                       str(tmp_path / "e"), "--set", "acrc.order=17"])
    assert one_line(capsys, status).startswith("acrc-jsb: error: --set: acrc.order = 17: allowed 1 to 16")
    with pytest.raises(AcrcError, match=r"^api.Flight settings: acrc.order = 17"):
        api.Flight("nominal", settings={"acrc": {"order": 17}}, controllers=["baseline", "acrc"])
    with pytest.raises(AcrcError, match=r"settings\['acrc'\]: 'acrc' is not flown"):
        api.Flight("nominal", settings={"acrc": {"order": 4}}, controllers=["baseline"])
    with pytest.raises(AcrcError, match="duration_s"):
        api.Flight("nominal", duration_s=10 ** 400)


def test_the_console_script_exits_with_the_interrupts_status(monkeypatch, capsys):
    """entry() leaves at once with main's status, 130/143 after an interrupt (the interpreter's
    shutdown, which a signal inside an import can leave aborting or re-raising, is skipped)."""
    import os

    from acrc_jsb import interrupts
    from acrc_jsb.errors import Terminated

    handlers = {s: signal.getsignal(s) for s in interrupts.SIGNALS}
    try:
        monkeypatch.setattr(cli, "main", lambda _ending=False: 143)
        left = []
        monkeypatch.setattr(os, "_exit", lambda status: left.append(status))
        cli.entry()
        assert left == [143]
        monkeypatch.setattr(cli, "main", lambda _ending=False: 2)
        cli.entry()
        assert left == [143, 2]

        def signalled_while_parsing(_ending=False):      # before main's own handling began
            raise Terminated()
        monkeypatch.setattr(cli, "main", signalled_while_parsing)
        monkeypatch.setattr(cli, "_parsed", [])
        cli.entry()
        assert left == [143, 2, 143]
        assert capsys.readouterr().err.strip() == "acrc-jsb: interrupted; nothing was flown yet"
    finally:
        interrupts.restore(handlers)


def test_an_interrupted_study_says_resume_only_where_something_was_recorded(tmp_path, capsys):
    import argparse

    from acrc_jsb.errors import Terminated

    args = argparse.Namespace(command="evaluate", resolved_out=tmp_path / "ev")
    assert cli._interrupted(args, Terminated()) == 143
    assert capsys.readouterr().err.strip() == "acrc-jsb: interrupted; nothing was recorded yet"
    (tmp_path / "ev").mkdir()
    (tmp_path / "ev" / "tasks.jsonl").write_text("")
    cli._interrupted(args, KeyboardInterrupt())
    err = capsys.readouterr().err
    assert f"recorded in {tmp_path / 'ev'}: rerun with --resume" in err


def test_the_apis_write_speaks_of_its_own_arguments(tmp_path):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    from acrc_jsb.studies import runner, scenario

    sc = scenario.with_duration(scenario.load("nominal", controllers=["baseline"]), 1.0)
    result = api.Result(sc, (runner.fly(sc, "baseline"),))
    out = tmp_path / "o"
    result.write(str(out), plots=False)
    with pytest.raises(AcrcError, match=r"out_dir = .*already exists; pass force=True"):
        result.write(str(out), plots=False)


def test_an_out_through_a_missing_folder_and_dotdot_is_the_folder_it_names(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "o2").mkdir()
    (tmp_path / "o2" / "mine.txt").write_text("mine")
    (tmp_path / "s.toml").write_text(BARE)
    for argv in (["run", "--scenario", "s.toml", "--no-plots", "--out", "newdir/../o2"],
                 ["sweep", "--scenario", "s.toml", *GRID, "--workers", "0",
                  "--out", "nd/../o2"]):
        assert "already exists" in one_line(capsys, cli.main(argv))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o2", "s.toml"]
    assert [p.name for p in (tmp_path / "o2").iterdir()] == ["mine.txt"]



# The fifth pass

@pytest.mark.parametrize("text,message", [
    (BARE + "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\nfactor = 1.0\n", "factor = 1 changes nothing"),
    (BARE + "[[faults]]\ntime_s = 1.0\nkind = 'mass_change'\ndelta_kg = 0.0\n", "delta_kg = 0 changes nothing"),
    (BARE + "[[faults]]\ntime_s = 0.5\nkind = 'elevator_stuck'\nside = 'left'\n"
            "[[faults]]\ntime_s = 1.0\nkind = 'elevator_stuck'\nside = 'left'\n", "stuck by an earlier fault"),
    (SHORT + "[controllers.acrc]\nchannels = ['throttle']\nauthority_deg = 0.5\n",
     "sets the elevator channel, which does not adapt"),
    (SHORT + "[controllers.acrc]\nk_obs = 1e-300\n", "controllers.acrc.k_obs = 1e-300: allowed 0.001 to 100"),
])
def test_fifth_pass_scenarios_refused(text, message, tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(text)
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert message in one_line(capsys, status)


def test_wind_speed_above_the_low_altitude_model_is_named():
    from acrc_jsb.studies import scenario

    doc = {**__import__("tomllib").loads(BARE.replace("altitude_above_design_m = 0.0", "altitude_m = 3000.0")),
           "disturbances": {"turbulence": {"severity": 4, "windspeed_20ft_mps": 15.0}}}
    assert any("acts only below 2000 ft" in w for w in scenario.from_document(doc, "t.toml").warnings)


def test_an_aircraft_dir_one_level_too_deep_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path)
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["run", "--scenario", str(scen), "--aircraft-dir", ac + "/bwb_uav", "--out", str(tmp_path / "o"),
                       "--no-plots"])
    assert "is the aircraft's own folder; give the folder that holds it" in one_line(capsys, status)


def test_a_command_line_aircraft_is_blamed_on_the_command_line(capsys):
    status = cli.main(["run", "--scenario", "nominal", "--aircraft", "../bwb_uav", "--out", "/tmp/never-written"])
    assert one_line(capsys, status).startswith("acrc-jsb: error: the command line: --aircraft = '../bwb_uav'")


def test_suite_seeds_or_turbulence_without_a_turbulent_variant_are_refused(tmp_path):
    from acrc_jsb.errors import AcrcError
    from acrc_jsb.studies import suite as SU

    (tmp_path / "s.toml").write_text(BARE)
    for extra in ("seeds = [1, 2]\n", "turbulence = { severity = 4 }\n"):
        (tmp_path / "g.toml").write_text('name = "g"\n' + extra + '[[scenarios]]\nscenario = "s.toml"\n'
                                         'variants = ["calm"]\n')
        with pytest.raises(AcrcError, match="only turbulent variants use it"):
            SU.load(str(tmp_path / "g.toml"))


@pytest.mark.parametrize("text,message", [
    (SHORT + "[controllers.acrc]\nalpha_protection_deg = [-90.0, -89.95]\nalpha_protection_band_deg = 0.1\n",
     "excludes the trim alpha where the flight starts"),
    (BARE + "[controllers.baseline.gains]\naltitude_integrator = false\nki_h_rad_per_m_s = 999.0\n",
     "acts on the integrator that altitude_integrator = false switches off"),
    # left from the fifth pass: a setting another makes inert
    (BARE + "[controllers]\nrun = ['baseline', 'nn']\n[controllers.nn]\nv_init_std = 0.0\nseed = 4\n",
     "controllers.nn.seed = 4: does nothing here: V starts at zero"),
    (BARE + "[controllers]\nrun = ['baseline', 'nn']\n[controllers.nn]\nhidden = 1\nactivation_max = 3.0\n",
     "controllers.nn.activation_max = 3.0: does nothing here: one hidden neuron"),
])
def test_contradictions_refused(text, message, tmp_path, capsys):
    refused_run(text, message, tmp_path, capsys)


def test_empty_api_arguments_are_refused(tmp_path):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    for controllers in ([], ["baseline", "baseline"]):
        with pytest.raises(AcrcError, match="api.Flight: controllers = .*at least one controller, each once"):
            api.Flight("nominal", controllers=controllers)


def test_an_api_baseline_setting_outside_gains_is_blamed_on_the_api():
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=r"^api.Flight settings: baseline.k_theta = 2.0: unknown key"):
        api.Flight("nominal", settings={"baseline": {"k_theta": 2.0}})


# Left from the fifth pass

def test_sweep_seeds_of_a_network_that_starts_at_zero_are_refused(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + "[controllers]\nrun = ['baseline', 'nn']\n[controllers.nn]\nv_init_std = 0.0\n")
    status = cli.main(["sweep", "--scenario", str(scen), *GRID, "--seeds", "2", "--workers", "0",
                       "--out", str(tmp_path / "o")])
    assert "nothing in this scenario is random" in one_line(capsys, status)


@pytest.mark.parametrize("argv,message", [
    (["run", "--scenario", "case1", "--duration-s", "-inf"], "--duration-s = -inf: must be finite"),
    (["run", "--scenario", "case1", "--duration-s", "-1e3"], "--duration-s = -1000.0: allowed"),
    (["trim", "--altitude-m", "-inf", "--speed-kmh", "100"], "--altitude-m = -inf: must be finite"),
    (["sweep", "--scenario", "case1", "--altitude-m", "-100:300:2", "--speed-kmh", "110:120:2"],
     "--altitude-m = -100: outside bwb_uav's envelope"),
])
def test_a_negative_value_that_argparse_would_take_for_an_option_is_named(argv, message, capsys, tmp_path,
                                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert message in one_line(capsys, cli.main(argv))
    assert list(tmp_path.iterdir()) == []


# The sixth pass

def test_a_resumed_study_never_writes_through_a_link_in_its_folder(tmp_path):
    """A link at a name the study writes is the user's: refused (pass 58: it had been replaced),
    never written through, and left where it stands."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    sw = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline", "--workers", "0", "--out", str(sw)]
    assert cli.main(argv) == 0
    victims = {}
    for name in ("worst.md", "heatmap_rms_baseline.png", "sweep.csv"):
        victims[name] = tmp_path / f"victim_{name}"
        victims[name].write_text("VICTIM")
        (sw / name).unlink()
        (sw / name).symlink_to(victims[name])
    assert cli.main(argv + ["--resume"]) == 2
    for name, victim in victims.items():
        assert victim.read_text() == "VICTIM", name
        assert (sw / name).is_symlink(), name
    assert not [p.name for p in sw.iterdir() if "acrc-part" in p.name]
    victim = tmp_path / "victim_marker"               # a marker that is a link to someone's file: not ours,
    victim.write_text("VICTIM")                       # so the folder is neither resumed nor written through
    (sw / ".acrc-jsb").unlink()
    (sw / ".acrc-jsb").symlink_to(victim)
    assert cli.main(argv + ["--resume"]) == 2 and victim.read_text() == "VICTIM"


def test_a_file_replaced_atomically_follows_the_umask_and_leaves_nothing_on_failure(tmp_path):
    from acrc_jsb.outputs import results

    old = os.umask(0o027)
    try:
        results.replace_text(tmp_path / "a.md", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "a.md").stat().st_mode & 0o777 == 0o640

    def broken(tmp):
        tmp.write_text("half")
        raise OSError(28, "No space left on device")
    with pytest.raises(OSError):
        results.replace_file(tmp_path / "a.md", broken)
    assert (tmp_path / "a.md").read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["a.md"]


def test_a_spec_with_tuples_resumes(tmp_path):
    """tune's grid holds tuples; read back from JSON they are lists, and must still be the same study."""
    from acrc_jsb.studies import sweep as SW

    spec = {"kind": "acrc-jsb test", "grid": {"gamma": (0.1, 0.3)}}
    SW.prepare_folder(tmp_path / "t", spec, "spec.json", resume=False, force=False, outputs=())
    from acrc_jsb.outputs import results

    results._HELD.clear()
    (tmp_path / ".t.lock").unlink(missing_ok=True)
    SW.prepare_folder(tmp_path / "t", spec, "spec.json", resume=True, force=False, outputs=())


def test_reproduce_keeps_an_evaluation_and_a_claims_md_it_did_not_write(tmp_path):
    from acrc_jsb.errors import OutputError
    from acrc_jsb.outputs import results
    from acrc_jsb.studies import reproduce

    out = tmp_path / "rp"
    (out / "suite_quick").mkdir(parents=True)
    (out / "suite_quick" / "summary.csv").write_text("the user's evaluation")
    results.mark(out / "suite_quick", "acrc-jsb evaluate")
    results.mark(out, "reproduce")                       # reproduce's folder, holding a user's evaluation
    with pytest.raises(OutputError, match="suite_quick: --out = .*already exists; pass --force"):
        reproduce._check_folders(out, ["case1"], "suite_quick", force=False)
    reproduce._check_folders(out, ["case1"], "suite_quick", force=True)      # this tool's evaluation: --force may
    (out / "suite_quick" / ".acrc-jsb").write_text('{"tool": "acrc-jsb", "kind": "acrc-jsb sweep"}')
    with pytest.raises(OutputError, match="was not written by acrc-jsb evaluate"):
        reproduce._check_folders(out, ["case1"], "suite_quick", force=True)
    shutil.rmtree(out / "suite_quick")
    (out / "claims.md").write_text("reproduce's claims")
    results.mark(out, "reproduce", digests=("claims.md",))
    reproduce._check_folders(out, ["case1"], "suite_quick", force=True)
    (out / "claims.md").write_text("my own claims")
    with pytest.raises(OutputError, match="is not the claims.md acrc-jsb reproduce wrote"):
        reproduce._check_folders(out, ["case1"], "suite_quick", force=True)


def test_a_diagnostic_that_cannot_be_written_costs_nothing(tmp_path):
    import subprocess
    import sys

    with open("/dev/full", "w") as full:
        p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", "nominal", "--duration-s", "2",
                            "--controllers", "baseline", "--no-plots", "--out", str(tmp_path / "o")],
                           stdout=subprocess.DEVNULL, stderr=full, timeout=300)
        assert p.returncode == 0 and (tmp_path / "o" / "metrics.json").is_file()
        p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", "nosuch"],
                           stdout=subprocess.DEVNULL, stderr=full, timeout=300)
        assert p.returncode == 2


def test_an_aircraft_dir_that_does_not_hold_the_aircraft_is_refused(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    status = cli.main(["run", "--scenario", "nominal", "--aircraft-dir", str(tmp_path / "empty"), "--out",
                       str(tmp_path / "o")])
    assert "--aircraft-dir = " in (line := one_line(capsys, status)) and "holds no bwb_uav/bwb_uav.xml" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]


def _broken_uav(tmp_path):
    """A copy of the UAV whose actuator system is left out: the aircraft loads, but properties its
    functions read are defined by nothing (JSBSim aborts when it tears such a model down)."""
    ac = _users_uav(tmp_path)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text("\n".join(ln for ln in xml.read_text().splitlines() if "split_surface_actuators" not in ln))
    return ac


@pytest.mark.parametrize("argv", [
    ["run", "--scenario", "S", "--no-plots", "--out", "o"],
    ["trim", "--aircraft-dir", "AC", "--altitude-m", "200", "--speed-kmh", "120"],
    ["evaluate", "--suite", "SU", "--workers", "0", "--controllers", "baseline,acrc", "--out", "o"],
    ["sweep", "--scenario", "S", *GRID, "--workers", "0", "--out", "o"],
])
def test_a_model_jsbsim_cannot_tear_down_is_one_line_and_no_folder(argv, tmp_path):
    import subprocess
    import sys

    ac = _broken_uav(tmp_path)
    (tmp_path / "s.toml").write_text(f'aircraft_dir = "{ac}"\n' + BARE)
    (tmp_path / "su.toml").write_text('name = "x"\n[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\n')
    argv = [{"S": "s.toml", "AC": ac, "SU": "su.toml"}.get(a, a) for a in argv]
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", *argv], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300)
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and err[0].startswith("acrc-jsb: error: "), p.stderr
    assert not (tmp_path / "o").exists() and not (tmp_path / ".o.lock").exists()


@pytest.mark.parametrize("text,message", [
    (BARE + "[[commands]]\ntime_s = 2.0\naltitude_change_m = 20.0\n", "commands[0].time_s = 2.0: must be at least 2 control"),
    (BARE + "[[commands]]\ntime_s = 1.995\naltitude_change_m = 20.0\n", "commands[0].time_s = 1.995: must be at least"),
    (BARE + "[[faults]]\ntime_s = 2.0\nkind = 'engine_power'\nfactor = 0.5\n", "faults[0].time_s = 2.0: must be at"),
    (BARE + "[[faults]]\ntime_s = 1.99\nkind = 'pitch_damping'\nfactor = 0.5\n", "faults[0].time_s = 1.99: must be"),
    (BARE + "[[faults]]\ntime_s = 0.5\nkind = 'pitch_damping'\nfactor = 0.5\n[[faults]]\ntime_s = 1.0\n"
            "kind = 'pitch_damping'\nfactor = 0.5\n", "faults[1].factor = 0.5: an earlier pitch_damping fault"),
    (BARE + "[[faults]]\ntime_s = 0.5\nkind = 'elevator_effectiveness'\nfactor = 0.5\n[[faults]]\ntime_s = 1.0\n"
            "kind = 'elevator_effectiveness'\nside = 'left'\nfactor = 0.5\n", "has set it to 0.5 already"),
    (BARE + "[disturbances]\ngust = { time_s = 2.0, magnitude_mps = 5.0 }\n", "disturbances.gust.time_s = 2.0"),
    (SHORT + "[controllers.acrc]\ngamma = [0.0, 0.0]\n", "every learning rate (gamma) is 0"),
    (SHORT + "[controllers.acrc]\nauthority_deg = 0.0\n", "it holds the elevator increment at 0"),
    (SHORT + "[controllers.acrc]\nchannel_rates = [0.0, 0.1]\n", "its elevator rate is 0"),
    (BARE + "[controllers]\nrun = ['baseline', 'nn']\n[controllers.nn]\ngamma_w = 0.0\ngamma_v = 10.0\n",
     "controllers.nn.gamma_w = 0.0: W starts at zero"),
    (BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 0.0\n", "commands what is already in force at 1 s"),
    (BARE + "[[commands]]\ntime_s = 1.0\nspeed_factor_of_initial = 1.0\n", "(speed_kmh 120), so it changes nothing"),
    (BARE + "[[commands]]\ntime_s = 0.5\naltitude_change_m = 10.0\n[[commands]]\ntime_s = 1.0\n"
            "altitude_change_m = 10.0\n", "commands[1] = "),
    (BARE + "[disturbances]\nwind = {}\n", "sets no wind (every component 0)"),
    ('name = "-rf"\n' + BARE, "starting with a letter or digit"),
])
def test_sixth_pass_scenarios_refused(text, message, tmp_path, capsys):
    refused_run(text, message, tmp_path, capsys)


def test_a_set_value_that_fails_across_keys_is_blamed_on_set(tmp_path, capsys):
    status = cli.main(["evaluate", "--suite", "quick", "--set", "acrc.delay_s=0.015", "--out", str(tmp_path / "o")])
    assert one_line(capsys, status).startswith("acrc-jsb: error: --set (over ")


def test_a_suites_calm_variant_is_calm_and_says_so(tmp_path, capsys):
    from acrc_jsb.studies import suite as SU

    (tmp_path / "s.toml").write_text(BARE + "[disturbances]\nturbulence = { severity = 6, windspeed_20ft_mps = 20.0 }\n")
    (tmp_path / "su.toml").write_text('name = "x"\n[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\n')
    s = SU.load(str(tmp_path / "su.toml"))
    SU.check(s, ["baseline"])
    assert "its own turbulence is not flown" in capsys.readouterr().err
    task = SU.tasks_of(s, ["baseline"])[0]
    assert SU.scenario_of(task).conditions.turbulence is None


@pytest.mark.parametrize("passes,message", [
    ("[[0.0, 1.0], [0.5, 1.5]]", "the second pass starts before the first ends"),
    ("[[0.0, 1.0], [1.0, 1.5]]", "a pass shorter than 1 s"),
    ("[[0.0, 1.0], [1.0, 2.5]]", "the two passes last 1 and 1.5 s"),
])
def test_overlapping_passes_and_passes_of_unequal_length_are_refused(passes, message, tmp_path):
    from acrc_jsb.errors import AcrcError
    from acrc_jsb.studies import suite as SU

    (tmp_path / "s.toml").write_text(BARE.replace("duration_s = 2.0", "duration_s = 3.0"))
    (tmp_path / "su.toml").write_text('name = "x"\n[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\n'
                                      f"passes = {passes}\n")
    with pytest.raises(AcrcError, match=message):
        SU.load(str(tmp_path / "su.toml"))


def test_the_api_speaks_of_its_own_arguments_and_takes_numpy_booleans():
    import numpy as np

    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=r"^api.Flight: aircraft = '../x'"):
        api.Flight("nominal", aircraft="../x")
    api.Flight("nominal", settings={"acrc": {"freeze_when_saturated": np.bool_(False)}})


@pytest.mark.parametrize("argv,message", [
    (["run", "--scenario", "nominal", "--no-plots", "--no-plots"], "--no-plots given twice"),
    (["sweep", "--scenario", "case1", "--altitude-m", "200:inf:2", "--speed-kmh", "100:110:2"],
     "lo and hi must be finite"),
    (["run", "--scenario", ""], "scenario = '': is empty"),
    (["evaluate", "--suite", ""], "--suite = '': is empty"),
])
def test_sixth_pass_command_lines(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    try:
        status = cli.main(argv)
    except SystemExit as exc:
        status = exc.code
    assert message in one_line(capsys, status)
    assert list(tmp_path.iterdir()) == []


def test_a_lock_that_is_a_folder_or_names_a_reused_pid_is_told_apart(tmp_path, capsys):
    (tmp_path / ".o.lock").mkdir()
    (tmp_path / "s.toml").write_text(BARE)
    status = cli.main(["run", "--scenario", str(tmp_path / "s.toml"), "--no-plots",
                       "--out", str(tmp_path / "o")])
    assert "is in the way of the folder's lock" in one_line(capsys, status)
    (tmp_path / ".o.lock").rmdir()
    (tmp_path / ".o.lock").write_text("1 5\n")        # pid 1, alive, but holding no lock: a file left behind
    assert cli.main(["run", "--scenario", str(tmp_path / "s.toml"), "--no-plots",
                     "--out", str(tmp_path / "o")]) == 0


def test_an_evaluation_with_nothing_judged_says_so():
    from acrc_jsb.studies import evaluation

    r = {"flights": 0, "worst_ratio": float("nan"), "median_ratio": float("nan")}
    assert evaluation.worst_text(r).startswith("none (the baseline completed no flight")
    assert evaluation.median_text(r) == "-"


# The seventh pass

@pytest.mark.parametrize("text,message", [
    (BARE + "[[commands]]\ntime_s = 0.0\naltitude_change_m = 20.0\n", "would skip the altitude command's prefilter"),
    (BARE + "[baseline]\n".replace("[baseline]\n", "") + "[controllers.baseline.gains]\nki_h_rad_per_m_s = 0.0\n"
            "altitude_integral_limit_rad = 0.1\n", "bounds an integrator whose gain ki_h_rad_per_m_s is 0"),
    (BARE + "[[commands]]\ntime_s = 1.0\nheading_change_deg = 360.0\n", "(heading_deg 0), so it changes nothing"),
])
def test_seventh_pass_scenarios_refused(text, message, tmp_path, capsys):
    refused_run(text, message, tmp_path, capsys)


def test_changed_inputs_take_their_own_intervals_not_the_profiles_by_position(tmp_path):
    from acrc_jsb.studies import runner, scenario

    (tmp_path / "s.toml").write_text(SHORT + "[controllers.acrc]\ninputs = ['q', 'Vt']\n")
    sc = scenario.load(str(tmp_path / "s.toml"))
    assert runner.element_settings(sc, "acrc")[2]["intervals"] == [[-0.6, 0.6], [20.0, 45.0]]
    over = runner.with_settings(scenario.load("nominal"), {"acrc": {"inputs": ["q", "Vt"], "gamma": [3.0, 3.0]}})
    assert runner.element_settings(over, "acrc")[2]["intervals"] == [[-0.6, 0.6], [20.0, 45.0]]


def test_turbulence_a_severity_has_none_of_at_that_altitude_is_named():
    from acrc_jsb.studies import scenario

    assert "severity 1 has no intensity at 3000 m" in scenario.calm_turbulence({"severity": 1}, 3000.0)
    assert scenario.calm_turbulence({"severity": 1}, 2000.0) == ""
    assert scenario.calm_turbulence({"severity": 3}, 3000.0) == ""


def test_a_resumed_record_with_a_status_or_metric_this_tool_never_writes_is_flown_again():
    assert not tasks.finite_or_none({"status": "weird"}, ())
    assert not tasks.finite_or_none({"status": "ok", "a": -1.0}, ("a",))
    assert not tasks.finite_or_none({"status": "ok", "reason": 3}, ())
    assert tasks.finite_or_none({"status": "diverged", "a": 0.5, "reason": "x"}, ("a",))


def test_a_study_or_reproduce_into_a_link_is_refused(tmp_path, capsys):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    for argv in (["sweep", "--scenario", str(scen), *GRID, "--workers", "0", "--force", "--out", str(tmp_path / "link")],
                 ["reproduce", "--quick", "--out", str(tmp_path / "link")]):
        assert "is a symbolic link" in one_line(capsys, cli.main(argv))
    assert list((tmp_path / "real").iterdir()) == []


def test_json_force_replaces_only_a_file_this_tool_wrote(tmp_path, capsys):
    mine = tmp_path / "mine.json"
    mine.write_text('{"mine": 1}')
    assert "is no --json result of acrc-jsb" in one_line(capsys, cli.main(["design", "--no-check", "--json", str(mine),
                                                                       "--force"]))
    assert mine.read_text() == '{"mine": 1}'


@pytest.mark.parametrize("argv,message", [
    (["margins", "--suite", ""], "--suite = '': is empty"),
    (["margins", "--scenario", ""], "--scenario = '': is empty"),
    (["run", "--scenario", "nominal", "--controllers", "baseline,"], "an empty name between commas"),
    (["run", "--scenario", "nominal", "--out", "/".join(chr(97 + i) * 200 for i in range(22))], "the path is"),
])
def test_seventh_pass_command_lines(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert message in one_line(capsys, cli.main(argv))
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_study_with_a_folder_and_no_records_says_how_to_go_on(tmp_path, capsys):
    import argparse

    (tmp_path / "sw").mkdir()
    args = argparse.Namespace(command="sweep", resolved_out=tmp_path / "sw")
    cli._interrupted(args, KeyboardInterrupt())
    assert "nothing was recorded yet in " in (err := capsys.readouterr().err) and "--resume, or --force" in err


def test_a_lock_taken_over_is_said_and_a_held_one_released(tmp_path, capsys):
    from acrc_jsb.outputs import results

    lock = tmp_path / ".o.lock"
    lock.write_text("4000000\n")               # a process id whose process holds no lock
    results.take_lock(lock, tmp_path / "o", hold_for_process=True)
    assert "took over " in capsys.readouterr().err and lock.is_file()
    results.release_held()
    assert not lock.exists()


def test_a_model_jsbsim_refuses_says_what_jsbsim_said(tmp_path, capsys):
    ac = _users_uav(tmp_path)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    import re

    # a row of the lift table: JSBSim prints why and returns "not loaded" (no exception)
    xml.write_text(re.sub(r"0\.0524 +0\.35530", "0.0524 inf", xml.read_text(), count=1))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    line = one_line(capsys, status)
    assert "JSBSim could not load it: Illegal character found in line" in line and " inf" in line


# The eighth pass

def test_a_fault_that_restores_the_aircraft_is_accepted_and_one_that_sets_nothing_new_refused(tmp_path, capsys):
    from acrc_jsb.sim import disturbances as DS

    faults = [{"time_s": 0.5, "kind": "engine_power", "factor": 0.5}, {"time_s": 1.0, "kind": "engine_power",
                                                                      "factor": 1.0}]
    assert [f["factor"] for f in DS.parse("t.toml", {}, faults).faults] == [0.5, 1.0]
    refused_run(BARE + "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\nfactor = 1.0\n", "factor = 1 changes nothing",
                tmp_path, capsys)


def test_a_profile_key_nothing_reads_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path, edit=lambda t: t.replace("limit_deg = 30.0", "limit_deg = 30.0\nrate_limit_degps = 60.0"))
    (tmp_path / "s.toml").write_text(f'aircraft_dir = "{ac}"\n' + BARE)
    status = cli.main(["run", "--scenario", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--no-plots"])
    assert "rate_limit_degps" in one_line(capsys, status)


def test_sensor_noise_on_alpha_where_only_the_baseline_flies_is_named():
    from acrc_jsb.studies import scenario

    doc = {**__import__("tomllib").loads(BARE), "disturbances": {"sensor_noise": {"alpha_rad": 0.01}}}
    assert any("only the adaptive elements read alpha" in w
               for w in scenario.from_document(doc, "t.toml", controllers=["baseline"]).warnings)
    assert not any("read alpha" in w for w in scenario.from_document(doc, "t.toml", controllers=["baseline", "acrc"]).warnings)


@pytest.mark.parametrize("argv,message", [
    (["run", "--scenario", "./case2"], "no such file; give a .toml file"),
    (["design", "--no-check", "--json", "d.json/"], "give a file name, not a folder"),
])
def test_eighth_pass_command_lines(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert message in one_line(capsys, cli.main(argv))
    assert list(tmp_path.iterdir()) == []


def test_a_folder_of_this_tool_appearing_while_a_run_flies_is_kept_without_force(tmp_path, short_run_dest):
    from acrc_jsb.errors import RuntimeFault
    from acrc_jsb.outputs import results

    sc, runs = short_run_dest
    dest = results.Destination(tmp_path / "o")
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "cells.jsonl").write_text("a sweep's records\n")
    results.mark(tmp_path / "o", "acrc-jsb sweep")
    with pytest.raises(RuntimeFault, match="is not a folder this run may replace"):
        results.write_run(dest, sc, runs, plots=False)
    assert (tmp_path / "o" / "cells.jsonl").read_text() == "a sweep's records\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith("o.kept-")]


def test_an_interrupted_run_with_force_keeps_an_earlier_partial(tmp_path, short_run_dest):
    from acrc_jsb.outputs import results

    sc, runs = short_run_dest
    first = results.write_run(tmp_path / "o", sc, runs, plots=False, partial=True)
    assert first["written_to"].endswith("o.partial")
    second = results.write_run(tmp_path / "o", sc, runs, plots=False, partial=True, force=True)
    assert ".partial.kept-" in second["written_to"] and (tmp_path / "o.partial" / "metrics.json").is_file()


@pytest.fixture(scope="module")
def short_run_dest():
    from acrc_jsb.studies import runner, scenario

    sc = scenario.with_duration(scenario.load("case1", controllers=["baseline"]), 2.0)
    return sc, [runner.fly(sc, "baseline")]


def test_a_negative_point_mass_in_the_xml_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace('<weight unit="LBS">6.614</weight>', '<weight unit="LBS">-6.614</weight>'))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert "point mass 0 weighs -3.00006 kg; a mass must not be negative" in one_line(capsys, status)


def test_an_out_that_is_a_device_is_named_so(tmp_path, capsys):
    status = cli.main(["run", "--scenario", "nominal", "--out", os.devnull])
    assert "is a device; give a folder" in one_line(capsys, status)


@pytest.mark.parametrize("sig, status", [(signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_a_signal_keeps_what_was_flown_and_one_ignored_at_the_start_stays_ignored(tmp_path, sig, status):
    """nohup starts a program with SIGHUP ignored, a shell script's ``cmd &`` with SIGINT ignored
    (pass 13: SIGINT was taken over even so)."""
    import subprocess
    import sys
    import time

    def started(out, disposition, duration_s):
        p = subprocess.Popen([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", "case2", "--duration-s",
                              duration_s, "--no-plots", "--controllers", "baseline", "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(sig, disposition))
        lock = out.with_name(f".{out.name}.lock")
        end = time.monotonic() + 120
        while not lock.exists() and time.monotonic() < end and p.poll() is None:
            time.sleep(0.02)
        time.sleep(0.3)
        assert p.poll() is None, "the run ended before the signal: nothing is tested"
        p.send_signal(sig)
        p.wait(timeout=300)
        return p
    p = started(tmp_path / "o", signal.SIG_DFL, "3000")
    assert p.returncode == status and "Traceback" not in p.stderr.read(), p.returncode
    doc = json.loads((tmp_path / "o.partial" / "metrics.json").read_text())
    assert doc["complete"] is False and doc["controllers"]["baseline"]["status"] == "interrupted"
    p = started(tmp_path / "n", signal.SIG_IGN, "200")
    assert p.returncode == 0 and (tmp_path / "n" / "metrics.json").is_file()


# --- what the eighth pass left, fixed in the next session ----------------------------------------

CG_AFTER_MASS = BARE + ('[controllers]\nrun = ["baseline"]\n[[faults]]\nkind = "mass_change"\ntime_s = 0.5\n'
                        'delta_kg = {delta}\n[[faults]]\nkind = "cg_shift"\ntime_s = 1.0\nshift_m = 0.05\n')


def test_a_cg_shift_that_would_move_a_light_payload_off_the_airframe_is_refused(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(CG_AFTER_MASS.format(delta=-2.99))     # 10 g left: it would go 258 m aft
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    line = one_line(capsys, status)
    assert "faults[1].shift_m = 0.05: a CG shift moves the payload (0.0101 kg then)" in line
    assert "beyond half the wing span (1.50 m)" in line and not (tmp_path / "o").exists()
    scen.write_text(CG_AFTER_MASS.format(delta=-1.0))      # 2 kg left: 1.33 m, on the airframe
    assert cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"]) == 0


def test_the_payload_move_of_a_cg_shift_matches_jsbsims_mass_balance():
    from acrc_jsb.sim import disturbances as DS
    from acrc_jsb.sim import properties as P
    from acrc_jsb.sim.jsbsim_adapter import Simulator

    sim = Simulator("bwb_uav", None, 1 / 120)
    sim.trim(200.0, 120.0)
    cg0, iyy0 = sim.get(P.CG_X), sim.get(P.IYY)
    cond = DS.parse("<t>", {}, [{"kind": "cg_shift", "time_s": 1.0, "shift_m": 0.05}])
    DS.check(sim, cond)                                    # applies the shift to this scratch model
    assert sim.get(P.CG_X) - cg0 == pytest.approx(0.05, rel=1e-6)
    assert sim.get(P.IYY) / iyy0 == pytest.approx(1.24, abs=0.01)    # the documented +24 %


@pytest.mark.parametrize("table,key", [
    ({"controllers": {"acrc": {"projection_max_norm": 1e-300}}}, "controllers.acrc.projection_max_norm"),
    ({"controllers": {"acrc": {"authority_deg": 1e-300}}}, "controllers.acrc.authority_deg"),
    ({"disturbances": {"sensor_noise": {"altitude_m": 1e-300}}}, "disturbances.sensor_noise.altitude_m"),
    ({"faults": [{"kind": "mass_change", "time_s": 1.0, "delta_kg": 1e-300}]}, "faults[0].delta_kg"),
    ({"faults": [{"kind": "cg_shift", "time_s": 1.0, "shift_m": -1e-300}]}, "faults[0].shift_m"),
])
def test_values_too_fine_to_act_are_refused(table, key, tmp_path, capsys):
    lines = [BARE]
    if "controllers" in table:
        (name, settings), = table["controllers"].items()
        lines.append(f'[controllers]\nrun = ["baseline", "{name}"]\n[controllers.{name}]\n' +
                     "".join(f"{k} = {v!r}\n" for k, v in settings.items()))
    if "disturbances" in table:
        lines.append("[disturbances.sensor_noise]\n" + "".join(
            f"{k} = {v!r}\n" for k, v in table["disturbances"]["sensor_noise"].items()))
    for f in table.get("faults", []):
        lines.append("[[faults]]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in f.items()))
    scen = tmp_path / "s.toml"
    scen.write_text("".join(lines))
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    line = one_line(capsys, status)
    assert f"{key} = " in line and "is finer than this field resolves" in line, line


def test_a_factor_a_rounding_away_from_one_changes_nothing_and_is_refused(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + '[[faults]]\nkind = "engine_power"\ntime_s = 1.0\nfactor = 0.9999999999999999\n')
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert "faults[0].factor = 0.9999999999999999: factor = 1 changes nothing" in one_line(capsys, status)


def test_the_finest_step_of_a_number_is_a_part_of_its_range():
    from acrc_jsb import schema as S

    f = S.Number(lo=0.0, hi=100.0)
    assert f.finest == pytest.approx(1e-7) and f.check(1e-7) == 1e-7 and f.check(0.0) == 0.0
    with pytest.raises(S.Invalid, match="give 0 or a magnitude of at least"):
        f.check(5e-8)
    with pytest.raises(S.Invalid, match="give a magnitude of at least"):
        S.Number(lo=0.0, above=True, hi=10.0).check(1e-300)
    assert S.Number(lo=0.0).finest is None and S.Number(lo=0, hi=10, integer=True).check(1) == 1


PLUGIN_HEAD = ("import math\nfrom acrc_jsb.control.element import AdaptiveElement\nfrom acrc_jsb.schema import Number\n"
               "class E(AdaptiveElement):\n    SETTINGS = {'gain': Number(1.0, lo=0.0, hi=10.0)}\n"
               "    LEARNING_RATES = ('gain',)\n    def evaluate(self, x): return self.u\n"
               "    def update(self, s, dt, active): pass\n")


@pytest.mark.parametrize("name,body,reason", [
    ("nan_norm", PLUGIN_HEAD + "    n_params = 1\n    def param_norm(self): return math.nan\n",
     "param_norm() returned nan at t = 0.000 s: it must be a finite number, 0 or more"),
    ("neg_count", PLUGIN_HEAD + "    n_params = -5\n    def param_norm(self): return 0.0\n",
     "n_params is -5: it must be a whole number from 0 to"),
    ("own_ctrl_c", PLUGIN_HEAD + "    n_params = 1\n    def param_norm(self): raise KeyboardInterrupt\n",
     "the element raised KeyboardInterrupt itself, with no signal: a failure of the element, not an interrupt"),
])
def test_an_element_that_breaks_the_protocol_while_flying_fails_alone(name, body, reason, tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, name, body)
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(scen), "--controllers", f"baseline,{name}:E", "--out", str(out),
                     "--no-plots"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["controllers"]["baseline"]["status"] == "ok" and doc["complete"] is True
    assert doc["controllers"][f"{name}:E"]["status"] == "failed"
    assert reason in doc["controllers"][f"{name}:E"]["reason"]


def test_an_element_raising_ctrl_c_on_import_is_bad_input_not_an_interrupt(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "ctrl_c_import", "raise KeyboardInterrupt\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["run", "--scenario", str(scen), "--controllers", "baseline,ctrl_c_import:E", "--out",
                       str(tmp_path / "o"), "--no-plots"])
    assert "cannot import module 'ctrl_c_import': KeyboardInterrupt" in one_line(capsys, status)


def test_a_signals_interrupt_is_told_from_codes_own():
    from acrc_jsb import interrupts

    previous = interrupts.install()
    try:
        assert interrupts.is_signal(interrupts.interrupt_for(signal.SIGTERM))
        assert not interrupts.is_signal(KeyboardInterrupt())
    finally:
        interrupts.restore(previous)
    # outside the handlers (the API): any is taken for Ctrl-C, but where SIGINT is ignored none is
    assert interrupts.is_signal(KeyboardInterrupt()) is (signal.getsignal(signal.SIGINT) is not signal.SIG_IGN)


def _short(tmp_path):
    scen = tmp_path / "short.toml"
    scen.write_text(BARE + '[controllers]\nrun = ["baseline"]\n')
    return scen


def _chattr(flag, path):
    import subprocess

    return shutil.which("chattr") and subprocess.run(["chattr", flag, str(path)], capture_output=True).returncode == 0


@pytest.mark.parametrize("where", ["file", "folder"])
def test_force_onto_what_cannot_be_removed_is_refused_before_flying(where, tmp_path, capsys):
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    target = out / "metrics.json" if where == "file" else out
    if not _chattr("+i", target):
        pytest.skip("chattr +i needs a file system with attributes and the right to set them")
    try:
        before = sorted(p.name for p in out.iterdir())
        status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots", "--force"])
        line = one_line(capsys, status)
        assert "is immutable (chattr), so it cannot be removed" in line and "nothing was run or written" in line
        assert sorted(p.name for p in out.iterdir()) == before
        assert not list(tmp_path.glob(".o.*"))
    finally:
        _chattr("-i", target)


def test_force_onto_a_mount_point_is_refused_before_flying(tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"
    out.mkdir()
    real = os.path.ismount
    monkeypatch.setattr(os.path, "ismount", lambda p: Path(p) == out or real(p))
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots", "--force"])
    assert "this folder is a mount point, which cannot be renamed or removed" in one_line(capsys, status)


def test_a_cg_shift_after_the_whole_payload_is_taken_off_is_refused_before_flying(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(CG_AFTER_MASS.format(delta=-3.000059935))     # all of 6.614 lb, to the 10th digit
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    line = one_line(capsys, status)
    assert "faults[1]" in line and ("leave no payload to move" in line or "beyond half the wing span" in line), line
    scen.write_text(CG_AFTER_MASS.format(delta=-3.0001))
    status = cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    assert "faults[0].delta_kg = -3.0001: takes off more than the payload (3.00005993" in one_line(capsys, status)


# --- the ninth pass (documents, the API, plug-ins) ----------------------------------------------

def _run_text(tmp_path, text, *extra):
    scen = tmp_path / "s.toml"
    scen.write_text(text)
    return cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots", *extra])


@pytest.mark.parametrize("text,message", [
    (BARE.replace("duration_s = 2.0", "duration_s = 1" + "0" * 400), "duration_s = 1000000"),
    (BARE + "[disturbances.turbulence]\nseverity = " + "9" * 400 + "\n", "disturbances.turbulence.severity = 999"),
    (BARE + '[[commands]]\ntime_s = 1.003\naltitude_change_m = 5.0\n',
     "commands[0].time_s = 1.003: must be a whole number of control steps"),
    (BARE + '[[faults]]\nkind = "engine_power"\ntime_s = 1.0005\nfactor = 0.5\n',
     "faults[0].time_s = 1.0005: must be a whole number of control steps"),
    (BARE + '[[faults]]\nkind = "cg_shift"\ntime_s = 1.5\nshift_m = 0.05\n'
            '[[faults]]\nkind = "mass_change"\ntime_s = 0.5\ndelta_kg = -4.0\n',
     "faults[1].delta_kg = -4: takes off more than the payload"),
    (BARE + '[controllers]\nrun = ["baseline", "acrc"]\n[controllers.acrc]\nairspeed_protection_kmh = [200.0, 190.0]\n',
     "airspeed_protection_kmh = [200.0, 190.0]: starts at or above every airspeed the flight is flown at"),
    (BARE.replace("duration_s = 2.0", "duration_s = 0.5") +
     '[controllers]\nrun = ["baseline", "acrc"]\n[controllers.acrc]\ndelay_s = 0.5\n',
     "delay_s = 0.5: the increment would first reach the aircraft after the flight's last control steps"),
    (BARE + '[controllers]\nrun = ["baseline", "acrc"]\n[controllers.acrc]\nchannels = ["throttle"]\n'
            'channel_rates = [2.0, 0.1]\n', "channel_rates = [2.0, 0.1]: sets the elevator channel"),
])
def test_ninth_pass_scenarios_refused_in_one_line(text, message, tmp_path, capsys):
    assert message in one_line(capsys, _run_text(tmp_path, text))
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("limit_deg = 30.0", "limit_deg = 60.0"),
     "surfaces.limit_deg = 60.0: must be at most full_scale_deg = 30"),
    (lambda t: t + '\n[engine.set]\n"a b//" = 1.0\n', "engine.set.'a b//' = 1.0: the key must be a JSBSim property name"),
    (lambda t: t + '\n[engine.set]\n"propulsion/no-such-thing" = 1.0\n',
     "engine.set.'propulsion/no-such-thing' = 1.0: bwb_uav.xml has no property 'propulsion/no-such-thing'"),
    (lambda t: t.replace('elevator_left = "fcs/elevator-left-pos-deg"', 'elevator_left = "fcs/nosuch-pos-deg"'),
     "profile.toml: surfaces.elevator_left = 'fcs/nosuch-pos-deg': bwb_uav.xml has no property"),
    (lambda t: t + '\n[engine.set]\n"fcs/mixture-cmd-norm" = 1' + "0" * 400 + "\n", "must be a number"),  # pass 10
])
def test_ninth_pass_profiles_refused_naming_the_profile(edit, message, tmp_path, capsys):
    ac = _users_uav(tmp_path, edit=edit)
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert message in one_line(capsys, status)


def test_a_scenarios_integrator_gain_under_a_profile_that_switches_it_off_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path, edit=lambda t: t + "\n[baseline.gains]\naltitude_integrator = false\n")
    status = _run_text(tmp_path, BARE + "[controllers]\nrun = [\"baseline\"]\n[controllers.baseline.gains]\n"
                       "ki_h_rad_per_m_s = 0.002\n", "--aircraft-dir", ac)
    assert "ki_h_rad_per_m_s = 0.002: acts on the integrator that altitude_integrator = false (in the gains these " \
           "are laid over) switches off" in one_line(capsys, status)
    assert not (tmp_path / "o").exists()


def test_set_baseline_gains_lay_over_the_scenarios_own_one_by_one(tmp_path):
    from acrc_jsb.studies import runner, scenario

    scen = tmp_path / "s.toml"
    scen.write_text(BARE + "[controllers.baseline.gains]\nk_theta = 2.5\n")
    sc = runner.with_settings(scenario.load(str(scen)), {"baseline": {"gains": {"k_q_s": 0.3}}}, "--set")
    assert sc.settings["baseline"]["gains"] == {"k_theta": 2.5, "k_q_s": 0.3}


def test_set_reaches_an_element_in_a_dotted_module():
    assert cli._settings_overrides(["pkg.mod:Cls.gamma=2.0", "acrc.order=3"]) == {
        "pkg.mod:Cls": {"gamma": 2.0}, "acrc": {"order": 3}}


@pytest.mark.parametrize("kwargs,message", [
    ({"settings": {"baseline": {"gains": 3}}}, "api.Flight settings: baseline.gains = 3: must be a table"),
    ({"aircraft": ""}, "api.Flight: aircraft = '': must not be empty"),
    ({"settings": {"acrc": {"order": 10 ** 400}}}, "acrc.order = 1000"),
])
def test_ninth_pass_api_errors_name_the_api(kwargs, message):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=None) as info:
        api.Flight("nominal", **kwargs)
    assert message in str(info.value) and "nominal.toml" not in str(info.value).split(":")[0]


DECL = ("from acrc_jsb.control.element import AdaptiveElement\nfrom acrc_jsb.schema import Number, ListOf\n"
        "class E(AdaptiveElement):\n    n_params = 1\n    def evaluate(self, x): return self.u\n"
        "    def update(self, s, dt, active): pass\n    def param_norm(self): return 0.0\n")


@pytest.mark.parametrize("name,body,message", [
    ("lr_bad", DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('nosuch',)\n",
     "its LEARNING_RATES = ('nosuch',) must name settings it declares"),
    ("no_default", DECL + "    SETTINGS = {'g': Number(lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('g',)\n",
     "its SETTINGS['g'] declares no default"),
    ("collide", DECL + "    SETTINGS = {'k_obs': Number(5.0, lo=0.0, hi=10.0)}\n",
     "its SETTINGS['k_obs'] has the name of a key of the harness's machinery"),
    ("default_out", DECL + "    SETTINGS = {'g': Number(500.0, lo=0.0, hi=100.0)}\n    LEARNING_RATES = ('g',)\n",
     "its SETTINGS['g'] default 500.0 is outside its own declaration: allowed 0 to 100"),
    ("acts_bad", DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('g',)\n"
                        "    ACTS_ONLY_IF = {'g': 'nope'}\n", "its ACTS_ONLY_IF = {'g': 'nope'} must map"),
    ("check_raises", DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('g',)\n"
                            "    @classmethod\n    def check_settings(cls, *a): raise ValueError('bad')\n",
     "the element's check_settings failed: ValueError: bad"),
    ("check_exits", DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('g',)\n"
                           "    @classmethod\n    def check_settings(cls, *a): raise SystemExit(5)\n",
     "the element's check_settings failed: SystemExit: 5"),
    ("gen_exit_import", "raise GeneratorExit\n", "cannot import module 'gen_exit_import': GeneratorExit"),
])
def test_ninth_pass_element_declarations_are_bad_input(name, body, message, tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, name, body)
    status = _run_text(tmp_path, BARE, "--controllers", f"baseline,{name}:E")
    assert message in one_line(capsys, status)
    assert not (tmp_path / "o").exists()


PLAIN = (PLUGIN_HEAD.replace("    def evaluate(self, x): return self.u\n", "") +
         "    n_params = 1\n    def param_norm(self): return 0.0\n")


@pytest.mark.parametrize("name,body,reason", [
    ("gen_exit", PLAIN + "    def evaluate(self, x): raise GeneratorExit\n", "GeneratorExit"),
    ("own_base", "class Mine(BaseException): pass\n" + PLAIN + "    def evaluate(self, x): raise Mine('mine')\n",
     "Mine: mine"),
    ("inf_inc", PLAIN + "    def evaluate(self, x): return [math.inf, 0.0]\n",
     "the element's evaluate() returned [inf, 0.0] at t = 0.000 s: it must be two finite real numbers"),
    ("nan_inc", PLAIN + "    def evaluate(self, x): return [math.nan, 0.0]\n", "the element's evaluate() returned [nan"),
    ("complex_inc", PLAIN + "    def evaluate(self, x): return [1j, 0.0]\n", "the element's evaluate() returned [1j"),
    ("masked_inc", PLAIN + "    def evaluate(self, x): return __import__('numpy').ma.masked_array([0.0, 0.1], [True, False])\n",
     "returned masked_array(data=[--, 0.1], mask=[ True, False], fill_value=1e+20) at t = 0.000 s: it must be two "
     "finite real numbers, [elevator, throttle] (a vector of shape (2,)) (a masked entry is none)"),     # pass 71 a
    ("late_ctrl_c", PLAIN.replace("    def param_norm(self): return 0.0\n",    # after the loop: one call more
                                  "    calls = 0\n    evals = 0\n    def param_norm(self):\n        self.calls += 1\n"
                                  "        if self.calls > self.evals: raise KeyboardInterrupt\n        return 0.0\n") +
     "    def evaluate(self, x):\n        self.evals += 1\n        return self.u\n",
     "raised KeyboardInterrupt itself, with no signal"),
])
def test_ninth_pass_elements_that_fail_flying_fail_alone(name, body, reason, tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, name, body)
    assert _run_text(tmp_path, BARE, "--controllers", f"baseline,{name}:E") == 0
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["complete"] is True and doc["controllers"]["baseline"]["status"] == "ok"
    assert doc["controllers"][f"{name}:E"]["status"] == "failed"
    assert reason in doc["controllers"][f"{name}:E"]["reason"], doc["controllers"][f"{name}:E"]["reason"]


def test_a_subclass_of_a_built_in_element_runs_its_own_methods(tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, "sub_acrc", "import numpy as np\nfrom acrc_jsb.control.acrc import ChebyshevElement\n"
            "class E(ChebyshevElement):\n    def evaluate(self, x):\n        super().evaluate(x)\n"
            "        self.u[0] += 0.01\n        return self.u\n")
    assert _run_text(tmp_path, BARE, "--controllers", "acrc,sub_acrc:E") == 0
    a = (tmp_path / "o" / "timeseries_acrc.csv").read_bytes()
    b = (tmp_path / "o" / "timeseries_sub_acrc_E.csv")
    b = b if b.exists() else next((tmp_path / "o").glob("timeseries_sub*.csv"))
    assert a != b.read_bytes()


# --- the ninth pass (command lines, folders, records) -------------------------------------------

def _sweep(tmp_path, out, *extra):
    scen = _short(tmp_path)
    return cli.main(["sweep", "--scenario", str(scen), *GRID, "--workers", "0",      # its own list: baseline
                     "--out", str(out), *extra])


def test_a_study_force_onto_an_unremovable_file_removes_nothing(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    capsys.readouterr()
    if not _chattr("+i", out / "sweep.json"):
        pytest.skip("chattr +i needs a file system with attributes and the right to set them")
    try:
        before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
        line = one_line(capsys, _sweep(tmp_path, out, "--force"))
        assert "'sweep.json' is immutable (chattr)" in line and "nothing was run or removed" in line
        assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    finally:
        _chattr("-i", out / "sweep.json")


def test_an_append_only_parent_is_refused_before_flying(tmp_path, capsys):
    parent = tmp_path / "p"
    parent.mkdir()
    if not _chattr("+a", parent):
        pytest.skip("chattr +a needs a file system with attributes and the right to set them")
    try:
        status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(parent / "r"), "--no-plots"])
        assert "its folder is append-only (chattr)" in one_line(capsys, status)
        status = cli.main(["design", "--no-check", "--json", str(parent / "d.json")])
        assert "its folder is append-only (chattr)" in one_line(capsys, status)
        status = cli.main(["reproduce", "--quick", "--no-plots", "--out", str(parent / "rp")])     # pass 11
        assert "its folder is append-only (chattr)" in one_line(capsys, status)
        assert list(parent.iterdir()) == []              # no lock, no temporary folder, no probe
    finally:
        _chattr("-a", parent)


def test_json_force_onto_an_immutable_file_is_refused_before_the_work(tmp_path, capsys):
    j = tmp_path / "d.json"
    assert cli.main(["design", "--no-check", "--json", str(j)]) == 0
    capsys.readouterr()
    if not _chattr("+i", j):
        pytest.skip("chattr +i needs a file system with attributes and the right to set them")
    try:
        status = cli.main(["design", "--no-check", "--json", str(j), "--force"])
        assert "--json = " in (line := one_line(capsys, status)) and "is immutable (chattr)" in line
    finally:
        _chattr("-i", j)


def test_force_onto_a_folder_holding_a_mount_point_is_refused(tmp_path, capsys, monkeypatch):
    from acrc_jsb.outputs import results

    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    inner = os.path.realpath(out / "metrics.json")
    monkeypatch.setattr(results, "_mount_points", lambda: ["/", inner])
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots", "--force"])
    assert "'metrics.json' in this folder is a mount point" in one_line(capsys, status)


def test_mount_points_are_read_from_the_system():
    from acrc_jsb.outputs import results

    points = results._mount_points()
    assert not points or "/" in points


def test_run_force_keeps_a_users_folder_at_a_name_the_marker_lists(tmp_path, capsys):
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    (out / "timeseries_baseline.csv").unlink()
    (out / "timeseries_baseline.csv").mkdir()
    (out / "timeseries_baseline.csv" / "keep").write_text("mine")
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots", "--force"])
    assert "holds 'timeseries_baseline.csv', a folder, and a run writes files only" in one_line(capsys, status)
    assert (out / "timeseries_baseline.csv" / "keep").read_text() == "mine"


def test_a_marker_without_its_list_of_files_is_not_taken_as_license(tmp_path, capsys):
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    marker = out / ".acrc-jsb"
    doc = json.loads(marker.read_text())
    doc.pop("files")
    marker.write_text(json.dumps(doc))
    (out / "overview.png").write_text("the user's")
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots", "--force"])
    assert "does not list the files the run wrote" in one_line(capsys, status)
    assert (out / "overview.png").read_text() == "the user's"


def test_a_resumed_ok_record_without_its_metrics_is_flown_again():
    keys = ("a", "b")
    assert not tasks.finite_or_none({"status": "ok", "a": 1.0, "b": None}, keys, needed=keys)
    assert not tasks.finite_or_none({"status": "ok", "a": 1.0}, keys, needed=keys)
    assert tasks.finite_or_none({"status": "failed", "reason": "x"}, keys, needed=keys)
    assert tasks.finite_or_none({"status": "ok", "a": 1.0, "b": 0.0}, keys, needed=keys)


def test_a_sweeps_record_with_a_null_metric_is_flown_again_on_resume(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    rec = out / "cells.jsonl"
    line = json.loads(rec.read_text().splitlines()[0])
    line["altitude_error_rms_m"] = None
    rec.write_text(json.dumps(line) + "\n")
    assert _sweep(tmp_path, out, "--resume") == 0
    again = [json.loads(x) for x in rec.read_text().splitlines()]
    assert again[-1]["altitude_error_rms_m"] is not None


def test_a_write_that_fails_names_the_file_given_not_its_temporary(tmp_path):
    from acrc_jsb.outputs import results

    def full(tmp):
        raise OSError(28, "No space left on device")
    with pytest.raises(OSError) as info:
        results.replace_file(tmp_path / "x.csv", full)
    assert info.value.filename == str(tmp_path / "x.csv") and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,message", [
    (["run", "--scenario", "case1", "--controllers", "BASELINE", "--duration-s", "2"],
     "the command line: --controllers = 'BASELINE': unknown controller"),
    (["run", "--scenario", "case1", "--aircraft", "", "--duration-s", "2"], "error: --aircraft = '': is empty"),
])
def test_command_line_values_are_blamed_on_the_command_line(argv, message, capsys):
    assert message in one_line(capsys, cli.main(argv))


def test_a_resumed_margin_record_is_checked_like_the_others():
    from acrc_jsb.studies import margins

    task = {"key": "k", "scenario": "s", "variant": "calm", "seed": 0, "controller": "acrc", "margin": "gain"}
    ok = {**task, "status": "ok", "margin_value": 2.5, "bounded": False, "flights": 7, "wall_s": 1.0,
          "reason": "q RMS 3x the baseline's"}
    assert margins.valid_record(ok) and margins.valid_record({**task, "status": "failed", "reason": "x", "wall_s": 1.0})
    for broken in ({**ok, "margin_value": None}, {**ok, "margin_value": "2"}, {**ok, "margin_value": -1.0},
                   {**ok, "bounded": 1}, {**ok, "flights": -2}, {**ok, "status": "weird"},
                   {k: v for k, v in ok.items() if k != "controller"}):      # (pass 45: a task's field missing)
        assert not margins.valid_record(broken), broken


# --- the tenth pass ------------------------------------------------------------------------------

@pytest.mark.parametrize("name,acts,message", [
    ("acts_array", "lambda s: __import__('numpy').array([1.0, 2.0]) > 0",
     "the element's ACTS_ONLY_IF['g'] failed: ValueError"),
    ("acts_exit", "lambda s: __import__('sys').exit(4)", "the element's ACTS_ONLY_IF['g'] failed: SystemExit: 4"),
])
def test_an_acts_only_if_whose_truth_cannot_be_taken_is_one_line(name, acts, message, tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, name, DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n"
            f"    LEARNING_RATES = ('g',)\n    ACTS_ONLY_IF = {{'g': ({acts}, 'why')}}\n")
    text = BARE + f'[controllers."{name}:E"]\ng = 2.0\n'
    assert message in one_line(capsys, _run_text(tmp_path, text, "--controllers", f"baseline,{name}:E"))


def _tiny_suite(tmp_path, scen_text=BARE):
    scen = tmp_path / "s.toml"
    scen.write_text(scen_text)
    suite = tmp_path / "su.toml"
    suite.write_text(f'name = "su"\n[[scenarios]]\nscenario = "{scen}"\nvariants = ["calm"]\n')
    return suite


def test_evaluate_refuses_an_element_that_would_never_act_as_run_does(tmp_path, capsys):
    status = cli.main(["evaluate", "--suite", str(_tiny_suite(tmp_path)), "--workers", "0", "--out", str(tmp_path / "e"),
                       "--controllers", "baseline,acrc", "--set", "acrc.airspeed_protection_kmh=[130.0, 100.0]"])
    line = one_line(capsys, status)
    assert "--set (over " in line and "controllers.acrc.airspeed_protection_kmh = [130.0, 100.0]: starts at or above" in line
    assert not (tmp_path / "e").exists()


def test_evaluate_blames_a_bad_controller_name_on_the_command_line(tmp_path, capsys):
    status = cli.main(["evaluate", "--suite", str(_tiny_suite(tmp_path)), "--workers", "0", "--out", str(tmp_path / "e"),
                       "--controllers", "baseline,bogus"])
    assert "the command line: --controllers = 'bogus': unknown controller" in one_line(capsys, status)


def test_a_profiles_retrofit_value_is_blamed_on_the_profile(tmp_path, capsys):
    ac = _users_uav(tmp_path, edit=lambda t: t.replace("[retrofit.acrc]", "[retrofit.acrc]\ndelay_s = 0.5", 1))
    text = BARE.replace("duration_s = 2.0", "duration_s = 0.5") + '[controllers]\nrun = ["baseline", "acrc"]\n'
    line = one_line(capsys, _run_text(tmp_path, text, "--aircraft-dir", ac))
    assert "profile.toml: retrofit.acrc.delay_s = 0.5: the increment would first reach" in line, line


@pytest.mark.parametrize("kwargs,message", [
    ({"controllers": ["bogus"]}, "api.Flight: controllers = 'bogus': unknown controller"),
    ({"settings": {"acrc": {"airspeed_protection_kmh": [200.0, 100.0]}}},
     "api.Flight settings (over "),
])
def test_tenth_pass_api_messages_name_the_api(kwargs, message):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError) as info:
        api.Flight("nominal", **kwargs).fly()
    assert message in str(info.value), str(info.value)


def test_an_elements_own_ctrl_c_fails_it_alone_in_the_api(tmp_path, monkeypatch):
    from acrc_jsb import api

    _plugin(tmp_path, monkeypatch, "api_ki", PLAIN + "    def evaluate(self, x): raise KeyboardInterrupt\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    result = api.Flight(str(scen), controllers=["baseline", "api_ki:E", "acrc"]).fly()
    status = {r.controller: r.status for r in result.runs}
    assert status == {"baseline": "ok", "api_ki:E": "failed", "acrc": "ok"}


def test_an_elements_own_ctrl_c_fails_it_alone_where_sigint_is_ignored(tmp_path, monkeypatch):
    """A job a shell starts in the background ignores SIGINT: no signal can raise a KeyboardInterrupt
    there, so the element's own is its failure, not Ctrl-C (pass 13: the suite, started with nohup,
    stopped on this test's element)."""
    import signal

    from acrc_jsb import api

    _plugin(tmp_path, monkeypatch, "api_ki_ign", PLAIN + "    def evaluate(self, x): raise KeyboardInterrupt\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        result = api.Flight(str(scen), controllers=["baseline", "api_ki_ign:E"]).fly()
    finally:
        signal.signal(signal.SIGINT, old)
    assert {r.controller: r.status for r in result.runs} == {"baseline": "ok", "api_ki_ign:E": "failed"}


@pytest.mark.parametrize("value", ["4\nx = 5", "4 # a comment is fine\n"])
def test_set_takes_one_toml_value(value, capsys):
    if "x" in value:
        with pytest.raises(Exception) as info:
            cli._settings_overrides([f"acrc.order={value}"])
        assert "is not a TOML value" in str(info.value)
    else:
        assert cli._settings_overrides([f"acrc.order={value}"]) == {"acrc": {"order": 4}}


def test_a_run_folder_whose_marker_lists_nothing_says_so(tmp_path, capsys):
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    (out / ".acrc-jsb").write_text('{"tool": "acrc-jsb", "kind": "run"}')
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots", "--force"])
    assert "does not list the files the run wrote" in one_line(capsys, status)


def test_a_study_claim_that_cannot_write_its_marker_leaves_no_folder(tmp_path, monkeypatch, capsys):
    from acrc_jsb.outputs import results

    def full(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(results, "mark", full)
    status = _sweep(tmp_path, tmp_path / "sw")
    assert "No space left on device" in one_line(capsys, status)
    assert not (tmp_path / "sw").exists()


def test_tune_names_what_its_grid_covers_for_an_element_it_cannot_tune(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "untunable", PLAIN + "    def evaluate(self, x): return self.u\n")
    assert "the tuning grid covers" in one_line(capsys, cli.main(["tune", "--controllers", "untunable:E"]))


# --- the eleventh pass: the edges of a claim ----------------------------------------------------

def test_a_study_claim_that_fails_leaves_none_of_the_parents_it_made(tmp_path, monkeypatch, capsys):
    from acrc_jsb.outputs import results

    def full(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(results, "mark", full)
    assert "No space left on device" in one_line(capsys, _sweep(tmp_path, tmp_path / "new" / "a" / "sw"))
    assert not (tmp_path / "new").exists()


def test_resume_into_an_append_only_study_folder_writes_nothing(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    capsys.readouterr()
    before = sorted(p.name for p in out.iterdir())
    if not _chattr("+a", out):
        pytest.skip("chattr +a needs a file system with attributes and the right to set them")
    try:
        assert "its folder is append-only (chattr)" in one_line(capsys, _sweep(tmp_path, out, "--resume"))
        assert sorted(p.name for p in out.iterdir()) == before
    finally:
        _chattr("-a", out)


def test_reproduce_whose_first_claim_fails_leaves_nothing(tmp_path, monkeypatch, capsys):
    from acrc_jsb.errors import OutputError
    from acrc_jsb.outputs import results

    def refused(self, out_dir, force=False, kind="run"):
        raise OutputError(f"{out_dir}: --out: cannot write there: No space left on device (nothing was run)")
    monkeypatch.setattr(results.Destination, "__init__", refused)
    status = cli.main(["reproduce", "--quick", "--no-plots", "--out", str(tmp_path / "new" / "rp")])
    assert "No space left on device" in one_line(capsys, status)
    assert not (tmp_path / "new").exists()


MASS_FAULT = BARE + '[[faults]]\nkind = "mass_change"\ntime_s = 1.0\ndelta_kg = -10.0\n'


@pytest.mark.parametrize("command", ["evaluate", "sweep", "margins", "tune"])
def test_every_study_checks_what_run_checks_before_flying(command, tmp_path, capsys):
    suite = _tiny_suite(tmp_path, MASS_FAULT)
    if command == "tune":
        suite.write_text(suite.read_text() + 'part = "tuning"\n')
    out = tmp_path / "o"
    argv = {"evaluate": ["evaluate", "--suite", str(suite)],
            "sweep": ["sweep", "--scenario", str(tmp_path / "s.toml"), *GRID],
            "margins": ["margins", "--scenario", str(tmp_path / "s.toml"), "--controllers", "acrc"],
            "tune": ["tune", "--suite", str(suite), "--controllers", "acrc"]}[command]
    argv += ["--workers", "0", "--out", str(out)] if command != "margins" else []
    line = one_line(capsys, cli.main(argv))
    assert "faults[0].delta_kg = -10: takes off more than the payload" in line, line
    assert not out.exists()


def test_a_sweep_refuses_an_element_that_would_act_in_no_cell(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + '[controllers.acrc]\nairspeed_protection_kmh = [125.0, 100.0]\n')
    status = cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "200:200:1", "--speed-kmh", "110:120:2",
                       "--controllers", "baseline,acrc", "--workers", "0", "--out", str(tmp_path / "o")])
    assert "airspeed_protection_kmh = [125.0, 100.0]: starts at or above every airspeed" in one_line(capsys, status)


def test_evaluate_refuses_a_start_that_does_not_trim_as_run_does(tmp_path, capsys):
    suite = _tiny_suite(tmp_path, "duration_s = 2.0\n[initial]\naltitude_m = 4400.0\nspeed_kmh = 76.0\n")
    status = cli.main(["evaluate", "--suite", str(suite), "--controllers", "baseline", "--workers", "0",
                       "--out", str(tmp_path / "e")])
    line = one_line(capsys, status)
    assert "s.toml: initial: " in line and "finds no steady level flight there" in line
    assert not (tmp_path / "e").exists()


# --- the twelfth pass ----------------------------------------------------------------------------

def test_a_signal_wrapped_by_a_native_call_is_still_the_signal(monkeypatch):
    from acrc_jsb import interrupts
    from acrc_jsb.sim import jsbsim_adapter as JA

    previous = interrupts.install()
    try:
        import contextlib

        @contextlib.contextmanager
        def landing(captured=None):                # what the binding raises when a signal lands inside it
            try:
                raise interrupts.interrupt_for(signal.SIGTERM)
            except KeyboardInterrupt as exc:
                raise SystemError("returned a result with an exception set") from exc
            yield
        monkeypatch.setattr(JA, "_quiet_stdout", landing)
        with pytest.raises(KeyboardInterrupt) as info:
            JA.Simulator("bwb_uav", None, 1 / 120)
        assert info.value.signum == signal.SIGTERM
    finally:
        interrupts.restore(previous)


def test_a_failed_append_takes_back_what_it_wrote(tmp_path, monkeypatch):
    rec = tasks.Record(tmp_path / "r.jsonl")
    rec.append({"key": "a", "status": "ok"})
    before = (tmp_path / "r.jsonl").read_bytes()
    real = os.fsync

    def full(fd):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as info:
        rec.append({"key": "b", "status": "ok"})
    monkeypatch.setattr(os, "fsync", real)
    assert info.value.filename == str(tmp_path / "r.jsonl")
    assert (tmp_path / "r.jsonl").read_bytes() == before


def test_parents_never_made_do_not_stop_the_undoing_of_those_that_were(tmp_path):
    from acrc_jsb.outputs import results

    (tmp_path / "a").mkdir()
    results.remove_empty([tmp_path / "a" / "b" / "c", tmp_path / "a" / "b", tmp_path / "a"])
    assert not (tmp_path / "a").exists()


@pytest.mark.parametrize("marker", ['{"tool": "acr', '{"tool": "other-tool", "kind": "acrc-jsb sweep"}', "{}",
                                    '{"tool": "acrc-jsb", "kind": "acrc-jsb evaluate", "files": []}'])
def test_a_study_force_or_resume_needs_its_own_marker(marker, tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    capsys.readouterr()
    (out / ".acrc-jsb").write_text(marker)
    before = sorted(p.name for p in out.iterdir())
    for flag in ("--force", "--resume"):
        line = one_line(capsys, _sweep(tmp_path, out, flag))
        assert "this folder's marker says" in line and "nothing in it is used or removed" in line
    assert sorted(p.name for p in out.iterdir()) == before


def test_a_json_file_that_is_a_mount_point_is_refused_before_the_work(tmp_path, monkeypatch, capsys):
    from acrc_jsb.outputs import results

    j = tmp_path / "d.json"
    j.write_text('{"written_by": "acrc-jsb 0"}')
    monkeypatch.setattr(results, "_mount_points", lambda: ["/", os.path.realpath(j)])
    status = cli.main(["design", "--no-check", "--json", str(j), "--force"])
    assert "is a mount point, so it cannot be replaced" in one_line(capsys, status)


def test_an_element_cannot_widen_the_harness_bounds_by_editing_its_settings(tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, "widens", PLAIN.replace("    n_params = 1\n", "    n_params = 1\n"
            "    def __init__(self, settings, retrofit):\n        super().__init__(settings, retrofit)\n"
            "        retrofit['authority_deg'] = 90.0\n        retrofit['channels'] = ['elevator', 'throttle']\n") +
            "    def evaluate(self, x): return [0.9, 0.9]\n")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,widens:E") == 0
    import pandas as pd

    df = pd.read_csv(next((tmp_path / "o").glob("timeseries_widens*.csv")))
    assert df["u_ad_elevator_deg"].abs().max() <= 8.0 + 1e-9
    assert df["u_ad_throttle_norm"].abs().max() == 0.0


# --- the thirteenth pass ------------------------------------------------------------------------

def test_an_out_under_a_folder_called_tilde_is_that_folder_not_home(tmp_path, monkeypatch, capsys):
    """'~/x' quoted past the shell names ./~/x; pandas read it as $HOME/x and the flight was lost."""
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", "~/x", "--no-plots"]) == 0
    assert (tmp_path / "~" / "x" / "metrics.json").is_file()
    assert not (home / "x").exists() and not list(home.glob(".x*"))      # (matplotlib keeps its cache there)


@pytest.mark.parametrize("address", ["tcp://[::1", "tcp://127.0.0.1:99999", "tcp://127.0.0.1:0",
                                     "tcp://:8786", "tcp://[::zz]:99", "tcp://a..b:8786", "tcp://127.0.0.1:٣",
                                     "tcp://127.0.0.1:1_0", "tcp://127.0.0.1:+1", "tcp://127.0.0.1:01",
                                     "tcp://999.1.1.1:1", "tcp://256.256.256.256:1"])
def test_a_scheduler_address_that_cannot_be_read_is_bad_input(address, capsys):
    status = cli.main(["sweep", "--scenario", "case1", *GRID, "--scheduler", address])
    assert f"--scheduler = {address!r}: give a Dask scheduler's address" in one_line(capsys, status)


def test_a_scheduler_that_accepts_and_never_answers_fails_within_the_timeout(tmp_path, capsys):
    import socket
    import threading
    import time

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    held = []
    threading.Thread(target=lambda: held.append(server.accept()), daemon=True).start()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    t0 = time.monotonic()
    try:
        status = cli.main(["sweep", "--scenario", "case1", *GRID, "--scheduler", address, "--scheduler-timeout", "1",
                           "--out", str(tmp_path / "sw")])
    finally:
        server.close()
    assert "no Dask scheduler answered within 1 s" in one_line(capsys, status, 3)
    assert time.monotonic() - t0 < 30 and not (tmp_path / "sw").exists()


@pytest.mark.parametrize("env, message", [
    ({"ACRC_JSB_KERNEL": "bogus"}, "ACRC_JSB_KERNEL = 'bogus': allowed 'auto'"),
    ({"ACRC_JSB_KERNEL": "PYTHON"}, "ACRC_JSB_KERNEL = 'PYTHON': allowed 'auto'"),
    ({"NUMBA_DISABLE_JIT": "banana"}, "NUMBA_DISABLE_JIT = 'banana': allowed an integer"),
])
def test_a_kernel_variable_that_cannot_be_read_is_one_line(env, message, tmp_path):
    """It was ignored (a typo kept the compiled kernel) or ignored with numba's own traceback."""
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", "case2", "--duration-s", "1",
                        "--no-plots", "--out", str(tmp_path / "o")], env={**os.environ, **env},
                       capture_output=True, text=True, timeout=300)
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and message in err[0], p.stderr
    assert not (tmp_path / "o").exists()


def test_an_empty_kernel_variable_is_as_unset():
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-c", "from acrc_jsb.control import jit; print(jit.REQUESTED, jit.PROBLEM)"],
                       env={**os.environ, "ACRC_JSB_KERNEL": ""}, capture_output=True, text=True, timeout=120)
    assert p.stdout.split() == ["auto", "None"], p.stderr


BAD_STR = "class BadStr(Exception):\n    def __str__(self): raise RuntimeError('no text')\n"


@pytest.mark.parametrize("name,body,message", [
    ("badstr_check", BAD_STR + DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('g',)\n"
     "    @classmethod\n    def check_settings(cls, *a): raise BadStr()\n",
     "the element's check_settings failed: BadStr: (its message cannot be shown"),
    ("badstr_import", BAD_STR + "raise BadStr()\n", "cannot import module 'badstr_import': BadStr: (its message"),
])
def test_a_plugin_exception_whose_text_raises_is_still_one_line(name, body, message, tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, name, body)
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--controllers", f"baseline,{name}:E",
                       "--no-plots", "--out", str(tmp_path / "o")])
    assert message in one_line(capsys, status)


def test_a_plugin_exception_whose_text_raises_in_flight_fails_it_alone(tmp_path, monkeypatch):
    from acrc_jsb import api

    _plugin(tmp_path, monkeypatch, "badstr_fly", BAD_STR + PLAIN + "    def evaluate(self, x): raise BadStr()\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    runs = api.Flight(str(scen), controllers=["baseline", "badstr_fly:E"]).fly().runs
    assert [r.status for r in runs] == ["ok", "failed"] and "BadStr: (its message cannot be shown" in runs[1].reason
    assert runs[1].reason.startswith("an exception while flying: ")        # not "internal error", as if ours


def test_check_settings_gets_copies_and_cannot_change_what_flies(tmp_path, monkeypatch):
    """It set the harness's authority to NaN and the channels to both: 15 deg and a throttle increment
    flew, against the 8 deg and the elevator channel configured."""
    from acrc_jsb import api

    _plugin(tmp_path, monkeypatch, "mut_check", DECL.replace("    def evaluate(self, x): return self.u\n",
            "    def evaluate(self, x): return [-0.5, 0.3]\n") +
            "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('g',)\n"
            "    @classmethod\n    def check_settings(cls, source, prefix, own, retro):\n"
            "        retro['authority_deg'] = float('nan'); retro['channels'] = ['elevator', 'throttle']\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    run = api.Flight(str(scen), controllers=["mut_check:E"]).fly().runs[0]
    ts = run.timeseries
    assert run.status == "ok" and (ts.u_ad_throttle_norm == 0).all()
    assert ts.u_ad_elevator_deg.abs().max() <= 8.0 + 1e-9


SEED_TEXT = DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0), 'seed': Text('abc')}\n    LEARNING_RATES = ('g',)\n"


def test_seeds_refuse_an_element_seed_that_is_not_an_integer(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "seed_text", SEED_TEXT.replace("Number, ListOf", "Number, ListOf, Text"))
    status = cli.main(["sweep", "--scenario", str(_short(tmp_path)), *GRID, "--controllers", "baseline,seed_text:E",
                       "--workers", "0", "--seeds", "2", "--out", str(tmp_path / "sw")])
    assert "controllers.seed_text:E.seed = 'abc': --seeds shifts an element's integer seed" in one_line(capsys, status)
    assert not (tmp_path / "sw").exists()


@pytest.mark.parametrize("table, message", [
    ("[controllers.nn]\nseed = 2147483647\n", "controllers.nn.seed = 2147483648: allowed 0 to 2147483647"),
    ("[disturbances.sensor_noise]\nseed = 2147483647\naltitude_m = 0.1\n",
     "disturbances.sensor_noise.seed = 2147483647 is shifted to 2147483648"),
])
def test_seeds_refuse_a_shift_beyond_a_seeds_range_before_flying(table, message, tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + table)
    status = cli.main(["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline,nn", "--workers", "0",
                       "--seeds", "2", "--out", str(tmp_path / "sw")])
    line = one_line(capsys, status)
    assert "--seeds = 2:" in line and message in line, line
    assert not (tmp_path / "sw").exists()


def test_the_gain_search_stays_inside_the_declared_learning_rates():
    """gamma 1000 (allowed to 10 000): the search flew 100 000 and reported a NaN margin, exit 0."""
    from acrc_jsb.control.acrc import ChebyshevElement
    from acrc_jsb.studies import margins

    assert margins.largest_factor({"gamma": [1000.0, 10.0]}, ChebyshevElement) == pytest.approx(10.0)
    assert margins.largest_factor({"gamma": [1000.0, 10.0]}, ChebyshevElement) * 1000.0 <= 10000.0
    assert margins.largest_factor({"gamma": [1.0, 1.0]}, ChebyshevElement) == margins.GAIN_MAX


@pytest.mark.parametrize("step", ["altitude_m = 200.000001", "speed_kmh = 120.000000001",
                                  "speed_factor_of_initial = 1.000000001"])
def test_a_step_within_the_resolution_of_what_is_in_force_is_refused(step, tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE.replace("altitude_above_design_m = 0.0\nspeed_factor_of_design = 1.0",
                                 "altitude_m = 200.0\nspeed_kmh = 120.0") + f"[[commands]]\ntime_s = 1.0\n{step}\n")
    status = cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(tmp_path / "o")])
    assert "commands what is already in force" in one_line(capsys, status)


def test_an_engine_setting_jsbsim_does_not_take_is_refused(tmp_path, capsys):
    ac = tmp_path / "ac"
    shutil.copytree(airframe.REPO_AIRCRAFT, ac)
    prof = ac / "bwb_uav" / "profile.toml"
    prof.write_text(prof.read_text().replace("[engine]\n", '[engine]\nset = { "inertia/mass-slugs" = 1.0 }\n', 1))
    status = cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"])
    assert "engine.set.'inertia/mass-slugs' = 1.0: JSBSim keeps 'inertia/mass-slugs' at 3.76" in one_line(capsys, status)


# --- the fourteenth pass ------------------------------------------------------------------------

def test_a_resumed_metric_beyond_a_float_or_a_reason_beyond_reason_is_flown_again():
    assert not tasks.finite_or_none({"status": "ok", "a": 10 ** 400}, ("a",))       # OverflowError, exit 1, before
    assert not tasks.finite_or_none({"status": "ok", "reason": "x" * (tasks.REASON_MAX_CHARS + 1)}, ())


@pytest.mark.parametrize("damage", ["repeat", "key_twice", "not_utf8"])
def test_a_resumed_record_the_writer_never_writes_is_dropped_and_flown_once(damage, tmp_path):
    """Two records of one cell (the last won, silently), a key given twice in one record (a forged
    'failed' kept its metrics and was never flown again), bytes that are not UTF-8 (kept as U+FFFD)."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    rec = out / "cells.jsonl"
    good = rec.read_bytes().splitlines()[0]
    forged = json.loads(good)
    forged["altitude_error_rms_m"] = 99.0
    if damage == "repeat":
        rec.write_bytes(good + b"\n" + json.dumps(forged).encode() + b"\n")
    elif damage == "key_twice":
        rec.write_bytes(good[:-1] + b', "status": "failed"}\n')
    else:
        rec.write_bytes(good[:-1] + b', "note": "\xff\xfe"}\n')
    assert _sweep(tmp_path, out, "--resume") == 0
    lines = [json.loads(x) for x in rec.read_text(encoding="utf-8").splitlines()]
    assert len(lines) == 1 and lines[0]["status"] == "ok" and lines[0]["altitude_error_rms_m"] != 99.0
    assert "note" not in lines[0]


@pytest.mark.parametrize("address", ["tls://127.0.0.1:1", "ucx://127.0.0.1:1", "ws://127.0.0.1:1"])
def test_a_scheduler_scheme_this_tool_cannot_configure_is_bad_input(address, capsys):
    status = cli.main(["sweep", "--scenario", "case1", *GRID, "--scheduler", address])
    assert "tls, ucx and websockets need a configuration" in one_line(capsys, status)


def test_a_server_that_is_not_dask_is_named_as_such(tmp_path, capsys):
    """Noticed in pass 57: an HTTP server's reply was "no Dask scheduler answered within 2 s
    (MemoryError)", Dask's reading of the reply as a frame length given as the reason."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def answer():
        for _ in range(4):
            try:
                conn, _ = server.accept()
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
            except OSError:
                return
    threading.Thread(target=answer, daemon=True).start()
    try:
        status = cli.main(["sweep", "--scenario", "case1", *GRID, "--scheduler",
                           f"tcp://127.0.0.1:{server.getsockname()[1]}", "--scheduler-timeout", "2",
                           "--out", str(tmp_path / "sw")])
    finally:
        server.close()
    line = one_line(capsys, status, 3)
    assert "something answers at that address, but not as a Dask scheduler" in line and "Error" not in line
    assert not (tmp_path / "sw").exists()


def test_a_cluster_lost_mid_study_is_a_runtime_fault_and_keeps_the_records(tmp_path):
    """The scheduler killed mid-sweep: 57 lines of traceback and exit 1, before."""
    from acrc_jsb.errors import RuntimeFault

    class Lost:
        def submit(self, fn, t, key, pure):
            return key

    class Gone(Exception):
        pass

    import dask.distributed
    rec = tasks.Record(tmp_path / "cells.jsonl")
    todo = [{"key": "a"}, {"key": "b"}]
    original = dask.distributed.as_completed
    lost = _Future(None, Gone("scheduler-connection-lost"))
    lost.status = "cancelled"                  # the futures of a client whose scheduler is gone
    dask.distributed.as_completed = lambda futures, **kw: _Completed([_Future({"key": "a", "status": "ok"}), lost])
    try:
        with pytest.raises(RuntimeFault) as info:
            tasks.run(todo, None, rec, workers=1, client=Lost(), progress=False)
    finally:
        dask.distributed.as_completed = original
    assert "the Dask cluster was lost during the study (Gone)" in str(info.value)
    assert str(info.value).startswith(f"{tmp_path / 'cells.jsonl'}: ") and "what was finished is recorded there" \
        in str(info.value)
    assert [json.loads(x)["key"] for x in (tmp_path / "cells.jsonl").read_text().splitlines()] == ["a"]


class _Completed:
    """dask.distributed.as_completed(with_results=True, raise_errors=False) as the study reads it:
    batches of (future, result) of what has finished; an error's result is (type, exception, tb)."""

    def __init__(self, futures):
        self.futures = list(futures)

    def is_empty(self):
        return not self.futures

    def next_batch(self, block=True):
        if not self.futures:
            return []
        f = self.futures.pop(0)
        if f.status == "cancelled":            # with_results gives a cancelled future's exception itself
            return [(f, f.exc)]
        return [(f, (type(f.exc), f.exc, None) if f.exc is not None else f.value)]


class _Future:
    def __init__(self, value, exc=None):
        self.value, self.exc = value, exc
        self.status = "finished" if exc is None else "error"


def test_a_registered_element_name_that_is_a_path_is_refused(monkeypatch, capsys):
    """Registered as 'sub/dir' it flew and was lost at the writing; '/../../escaped' wrote outside."""
    from importlib import metadata

    from acrc_jsb.control import element

    class EP:
        def __init__(self, name):
            self.name = name

        def load(self):
            from acrc_jsb.control.acrc import ChebyshevElement
            return ChebyshevElement
    monkeypatch.setattr(metadata, "entry_points",
                        lambda group: [EP("sub/dir"), EP(".hidden"), EP("a b"), EP("ok_name")])
    for name in ("sub/dir", ".hidden", "a b"):
        with pytest.raises(Exception) as info:
            element.element_class(name)
        assert "not a plain name" in str(info.value)
    assert element.element_class("ok_name").__name__ == "ChebyshevElement"


def test_number_subclasses_that_lie_on_conversion_are_caught():
    import numpy as np

    from acrc_jsb.control import element
    from acrc_jsb.errors import ElementError

    class F(float):
        def __float__(self):
            return float("nan")

    class I(int):
        def __int__(self):
            return -5
    with pytest.raises(ElementError):
        element.checked_norm(F(1.0), 0.0)
    with pytest.raises(ElementError):
        element.checked_count(I(3))
    assert element.checked_norm(np.float32(2.0), 0.0) == 2.0 and element.checked_count(np.int64(4)) == 4


def test_a_sweep_refuses_cells_that_move_a_command_out_of_its_range(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text("duration_s = 2.0\n[initial]\naltitude_m = 1000.0\nspeed_kmh = 100.0\n"
                    "[[commands]]\ntime_s = 1.0\naltitude_m = 500.0\n")
    status = cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "50:1000:2", "--speed-kmh", "100:100:1",
                       "--workers", "0", "--out", str(tmp_path / "sw")])
    assert "the cell at 50 m and 100 km/h moves" in one_line(capsys, status) and not (tmp_path / "sw").exists()


def test_an_exception_python_can_only_ignore_is_one_line(tmp_path):
    """A plug-in's __del__ that raises printed Python's raw traceback (in a process of its own: pytest
    takes such exceptions over itself)."""
    import subprocess
    import sys

    (tmp_path / "del_raises.py").write_text(PLAIN + "    def evaluate(self, x): return self.u\n"
                                            "    def __del__(self): raise ValueError('in __del__')\n")
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", str(_short(tmp_path)),
                        "--controllers", "baseline,del_raises:E", "--no-plots", "--out", str(tmp_path / "o")],
                       env={**os.environ, "PYTHONPATH": str(tmp_path)}, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    assert "was ignored: ValueError: in __del__" in p.stderr, p.stderr
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]["del_raises:E"]["status"] == "ok"


def test_a_report_in_a_folder_whose_name_is_not_utf8_stays_utf8(tmp_path):
    """A folder named with a raw 0xff: its byte went into report.html, a page declared UTF-8."""
    from acrc_jsb.outputs import report
    from acrc_jsb.studies import scenario

    sc = scenario.load("nominal")
    folder = tmp_path / "bad\udcff"
    folder.mkdir()
    doc = {"scenario": sc.name, "aircraft": sc.aircraft, "complete": True, "controllers": {}}
    raw = report.write_report(folder, doc, sc, ["acrc-jsb", "run", "--out", str(folder)], []).read_bytes()
    assert raw.decode("utf-8").rstrip().endswith("</html>") and "bad\\xff" in raw.decode("utf-8")


def test_a_profile_retrofit_table_for_the_baseline_or_an_unknown_element_names_its_table(tmp_path, capsys):
    """'retrofit = baseline: unknown controller; did you mean baseline?' before."""
    for table, message in (("[retrofit.baseline]\ngamma = 1.0\n", "retrofit.baseline: the baseline is no adaptive "
                                                                  "element"),
                           ("[retrofit.foo]\ngamma = 1.0\n", "retrofit.foo = 'foo': unknown controller")):
        ac = tmp_path / table[9:13]
        shutil.copytree(airframe.REPO_AIRCRAFT, ac)
        prof = ac / "bwb_uav" / "profile.toml"
        prof.write_text(prof.read_text() + "\n" + table)
        status = cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"])
        assert message in one_line(capsys, status)


def test_api_settings_keyed_by_a_non_name_say_the_key_is_wrong():
    from acrc_jsb import api
    from acrc_jsb.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"its key 1 must be a controller's name"):
        api.Flight("case2", settings={1: {"order": 3}})


def test_an_element_that_ignores_signals_when_made_does_not_switch_off_ctrl_c(tmp_path, monkeypatch):
    """Its __init__ set SIGINT and SIGTERM to be ignored: a Ctrl-C in its flight did nothing, exit 0."""
    from acrc_jsb import api

    _plugin(tmp_path, monkeypatch, "ignores_sig", "import signal\n" + PLAIN + "    seen = []\n"
            "    def __init__(self, *a):\n        super().__init__(*a)\n"
            "        signal.signal(signal.SIGINT, signal.SIG_IGN); signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
            "    def evaluate(self, x):\n        E.seen.append(signal.getsignal(signal.SIGINT)); return self.u\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    before = signal.getsignal(signal.SIGTERM)
    api.Flight(str(scen), controllers=["ignores_sig:E"]).fly()
    import ignores_sig
    assert ignores_sig.E.seen and signal.SIG_IGN not in ignores_sig.E.seen
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_relative_initial_key_outside_the_envelope_is_named_as_written(tmp_path, capsys):
    """'initial.altitude_m = 4600' for a file that holds altitude_above_design_m = 200, before."""
    scen = tmp_path / "s.toml"
    scen.write_text("duration_s = 2.0\n[design_point]\naltitude_m = 4400.0\nspeed_kmh = 120.0\n"
                    "[initial]\naltitude_above_design_m = 200.0\nspeed_factor_of_design = 1.0\n")
    status = cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(tmp_path / "o")])
    assert ("initial.altitude_above_design_m = 200.0 resolves to initial.altitude_m = 4600: outside"
            in one_line(capsys, status))


# --- the fifteenth pass ------------------------------------------------------------------------

@pytest.mark.parametrize("json_name,clash", [("mC", "the --out folder itself"), (".mC.lock", "the --out folder's lock"),
                                             ("mC.partial", "interrupted or kept results")])
def test_margins_json_at_its_own_out_folder_or_lock_is_refused_before_anything_flies(json_name, clash, tmp_path,
                                                                                       capsys, monkeypatch):
    """--json mC with --out mC flew the whole study, then exit 3; --json .mC.lock: exit 0 and the file
    gone (the lock's release removed it)."""
    suite = _suite(tmp_path)
    monkeypatch.chdir(tmp_path)
    status = cli.main(["margins", "--suite", suite, "--controllers", "acrc", "--workers", "0", "--out", "mC",
                       "--json", json_name])
    assert clash in one_line(capsys, status)
    assert not (tmp_path / "mC").exists() and not (tmp_path / json_name).exists()


def test_a_studys_inputs_are_the_same_however_their_path_is_spelled(tmp_path, capsys, monkeypatch):
    """A relative scenario went to the workers as typed (another working folder: every task 'failed',
    exit 0), and --resume with its absolute path was refused as a different study."""
    from acrc_jsb.studies import suite as SU

    monkeypatch.chdir(tmp_path)
    _short(tmp_path)
    args = ["sweep", *GRID, "--controllers", "baseline", "--workers", "0", "--out", "sw"]
    assert cli.main(["sweep", "--scenario", "short.toml", *args[1:]]) == 0
    spec = json.loads((tmp_path / "sw" / "sweep.json").read_text())
    assert spec["scenario"] == str(tmp_path / "short.toml")
    assert cli.main(["sweep", "--scenario", str(tmp_path / "short.toml"), *args[1:], "--resume"]) == 0
    assert cli.main(["sweep", "--scenario", "./short.toml", *args[1:], "--resume"]) == 0
    assert tasks.digest(["short.toml"]) == tasks.digest([str(tmp_path / "short.toml")])
    _suite(tmp_path)
    assert all(os.path.isabs(t["source"]) for t in SU.tasks_of(SU.load("g.toml"), ["baseline"]))


def test_a_worker_that_does_not_see_the_inputs_stops_the_study_and_keeps_the_records(tmp_path):
    """Checked: on each worker, once, the study's files as the submitting process read them."""
    from acrc_jsb.errors import RuntimeFault

    f = tmp_path / "in.toml"
    f.write_text("a = 1\n")
    checked = tasks.Checked(lambda t: {"key": t["key"], "status": "ok"}, [str(f)])
    f.write_text("a = 2\n")
    with pytest.raises(tasks.InputsDiffer, match=r"in\.toml is a different file"):
        checked({"key": "x"})
    f.unlink()
    with pytest.raises(tasks.InputsDiffer, match=r"in\.toml is missing"):
        checked({"key": "x"})
    f.write_text("a = 1\n")
    assert checked({"key": "x"}) == {"key": "x", "status": "ok"}

    class Client:
        def submit(self, fn, t, key, pure):
            return key
    import dask.distributed
    rec = tasks.Record(tmp_path / "cells.jsonl")
    original = dask.distributed.as_completed
    dask.distributed.as_completed = lambda futures, **kw: _Completed([_Future({"key": "a", "status": "ok"}),
                                                               _Future(None, tasks.InputsDiffer("x is missing"))])
    try:
        with pytest.raises(RuntimeFault, match="a worker cannot fly the study as this process checked it: "
                                               "x is missing"):
            tasks.run([{"key": "a"}, {"key": "b"}], None, rec, client=Client(), progress=False, inputs=[str(f)])
    finally:
        dask.distributed.as_completed = original
    assert [json.loads(x)["key"] for x in (tmp_path / "cells.jsonl").read_text().splitlines()] == ["a"]


def test_a_scheduler_with_no_worker_stops_the_study_within_its_timeout(tmp_path, capsys):
    """A scheduler nobody started workers for (or whose last worker was lost) waited for ever."""
    from acrc_jsb.errors import RuntimeFault

    class Client:
        def submit(self, fn, t, key, pure):
            return key

        def scheduler_info(self):
            return {"workers": {}}

    class Never:
        def __init__(self, futures, **kw):
            pass

        def is_empty(self):
            return False

        def next_batch(self, block=True):
            return []
    import dask.distributed
    original = dask.distributed.as_completed
    dask.distributed.as_completed = Never
    try:
        with pytest.raises(RuntimeFault, match=r"the scheduler at tcp://127\.0\.0\.1:1 has had no worker for 0\.2 s, "
                                               r"so nothing can run: start workers") as info:
            tasks.run([{"key": "a"}], None, tasks.Record(tmp_path / "r.jsonl"), client=Client(),
                      scheduler="tcp://127.0.0.1:1", scheduler_timeout=0.2, progress=False)
    finally:
        dask.distributed.as_completed = original
    # nothing was recorded: the line names the study's folder, not a record that was never written
    assert str(info.value).startswith(f"{tmp_path}: ") and str(info.value).endswith(
        "; nothing was recorded yet: rerun with --resume")
    assert not (tmp_path / "r.jsonl").exists()
    assert "has no worker; waiting up to 0.2 s for one" in capsys.readouterr().err


def test_a_resume_names_the_key_a_foreign_spec_adds(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    spec = json.loads((out / "sweep.json").read_text())
    (out / "sweep.json").write_text(json.dumps({**spec, "extra": 5}))
    capsys.readouterr()
    assert "differs in extra)" in one_line(capsys, _sweep(tmp_path, out, "--resume"))


def test_a_study_that_takes_a_dead_runs_name_removes_its_temporary_folder(tmp_path, capsys):
    """A run killed into s7 left .s7.acrc-tmp-<pid>-*; a sweep then claimed s7 and left it for good."""
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()                                            # a process id that is gone
    dead = tmp_path / f".sw.acrc-tmp-{p.pid}-abcdefgh"
    dead.mkdir()
    (dead / "timeseries_baseline.csv").write_text("x\n")
    assert _sweep(tmp_path, tmp_path / "sw") == 0
    assert not dead.exists() and f"removed {dead}, left by a run that died" in capsys.readouterr().err


def test_a_local_cluster_leaves_port_8787_alone(tmp_path):
    """Dask's scheduler took 8787 for its HTTP server: with it in use (another study), four lines of
    Dask's own warning on stderr."""
    import socket
    import warnings

    taken = socket.socket()
    try:
        taken.bind(("127.0.0.1", 8787))
        taken.listen()
    except OSError:
        pass                                            # in use already: the case itself
    try:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            client, cluster = tasks.client_for(1)
            client.close()
            cluster.close()
    finally:
        taken.close()
    assert not [w for w in seen if "8787" in str(w.message)], [str(w.message) for w in seen]


@pytest.mark.parametrize("argv,message", [
    (["run", "--scenario", "case2", "--duration-s", "3_0"], "invalid float value: '3_0' (plain ASCII digits"),
    (["trim", "--altitude-m", "\uff12\uff10\uff10", "--speed-kmh", "120"], "invalid float value"),
    (["sweep", "--scenario", "case1", "--altitude-m", "1_00:200:2", "--speed-kmh", "120:120:1"], "give lo:hi:n"),
    (["sweep", "--scenario", "case1", *GRID, "--workers", "1_0"], "invalid int value: '1_0'"),
    (["trim", "--speed-kmh", "120", "--altitude-m", "1e400"], "argument --altitude-m: invalid float value: '1e400' "
                                                             "(beyond the largest float in magnitude"),
    (["run", "--scenario", "case2", "--duration-s=-1e999"], "invalid float value: '-1e999' (beyond the largest"),
])
def test_numbers_python_reads_but_a_reader_would_not_are_refused(argv, message, capsys):
    """--duration-s 3_0 flew 30 s; full-width or Arabic-Indic digits were read (TOML refuses both);
    --altitude-m 1e400 was refused as "--altitude-m = inf", not the value given (left from pass 39)."""
    try:
        status = cli.main(argv)
    except SystemExit as exc:               # argparse's own errors, in the project's one line
        status = exc.code
    assert message in one_line(capsys, status)


def test_a_scenarios_own_delay_is_refused_where_the_delay_is_what_is_searched(tmp_path, capsys):
    """margins replaced a scenario's own delay_s = 0.2 and reported 0.5 s as if on top of it; tune's
    delay check flew 0.04 s in its place."""
    scen = tmp_path / "d.toml"
    scen.write_text(BARE + "[controllers.acrc]\ndelay_s = 0.2\n")
    status = cli.main(["margins", "--scenario", str(scen), "--controllers", "acrc"])
    assert "d.toml: controllers.acrc.delay_s = 0.2: margins flies the delay" in one_line(capsys, status)
    (tmp_path / "t.toml").write_text('name = "t"\n[[scenarios]]\nscenario = "d.toml"\nvariants = ["calm"]\n'
                                     'part = "tuning"\n')
    status = cli.main(["tune", "--suite", str(tmp_path / "t.toml"), "--controllers", "acrc", "--workers", "0",
                       "--out", str(tmp_path / "tu")])
    assert "tune's delay check flies the delay" in one_line(capsys, status) and not (tmp_path / "tu").exists()


@pytest.mark.parametrize("prop", ["fcs/throttle-cmd-norm", "ic/h-sl-ft", "propulsion/engine/set-running",
                                  "fcs/pitch-trim-cmd-norm"])
def test_an_engine_setting_the_harness_itself_overwrites_is_refused(prop, tmp_path, capsys):
    """Each was accepted, and the flight byte-identical to the airframe without it."""
    ac = _users_uav(tmp_path, lambda t: t.replace("spin_up_throttle = 0.3", f'spin_up_throttle = 0.3\nset = {{ "{prop}" = 0.5 }}'))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert f"engine.set.'{prop}' = 0.5: acrc-jsb sets this property itself" in one_line(capsys, status)


def test_an_element_that_changes_the_working_folder_loses_nothing(tmp_path, monkeypatch, capsys):
    """Its os.chdir sent the run's relative --out elsewhere: exit 3, every flight lost."""
    away = tmp_path / "elsewhere"
    away.mkdir()
    _plugin(tmp_path, monkeypatch, "moves_cwd", "import os\n" + PLAIN + "    def __init__(self, *a):\n"
            f"        super().__init__(*a)\n        os.chdir({str(away)!r})\n"
            "    def evaluate(self, x): return self.u\n")
    (tmp_path / "s.toml").write_text(BARE)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "--scenario", "s.toml", "--controllers", "baseline,moves_cwd:E", "--out", "rel",
                     "--no-plots"]) == 0
    assert json.loads((tmp_path / "rel" / "metrics.json").read_text())["complete"] is True
    assert Path.cwd() == tmp_path and not list(away.iterdir())
    assert f"the element changed the working folder (back to {tmp_path}); put back" in capsys.readouterr().err


def _signals_itself(tmp_path, monkeypatch, name, handler):
    """A plug-in that sends itself SIGTERM in its 50th evaluate() and handles it with ``handler``
    (the body of an ``except`` clause, at its indentation)."""
    _plugin(tmp_path, monkeypatch, name, "import os, signal\n" + PLAIN + "    n = 0\n"
            "    def evaluate(self, x):\n        self.n += 1\n        if self.n == 50:\n"
            "            try:\n                os.kill(os.getpid(), signal.SIGTERM)\n"
            f"                for _ in range(10 ** 6): pass\n            {handler}\n        return self.u\n")


def test_a_signal_an_element_swallows_still_interrupts_the_run(tmp_path, monkeypatch):
    """It caught the KeyboardInterrupt SIGTERM raised in it and went on: the run completed, exit 0."""
    _signals_itself(tmp_path, monkeypatch, "swallows", "except KeyboardInterrupt:\n                pass")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,swallows:E") == 143
    doc = json.loads((tmp_path / "o.partial" / "metrics.json").read_text())
    assert doc["complete"] is False and doc["controllers"]["swallows:E"]["status"] == "interrupted"
    assert not (tmp_path / "o").exists()


def _flown_plugin(tmp_path, monkeypatch, name, body):
    """The plug-in ``name``'s E flown beside the baseline (exit 0); its controller's metrics."""
    _plugin(tmp_path, monkeypatch, name, body)
    assert _run_text(tmp_path, BARE, "--controllers", f"baseline,{name}:E") == 0
    return json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"][f"{name}:E"]


def test_an_element_that_fails_mid_flight_keeps_what_it_flew(tmp_path, monkeypatch, capsys):
    """A NaN at t = 1.5 s left a header-only timeseries and '0 of 2 s simulated'."""
    import pandas as pd

    m = _flown_plugin(tmp_path, monkeypatch, "late_nan", PLAIN + "    n = 0\n    def evaluate(self, x):\n"
                      "        self.n += 1\n        return [math.nan if self.n > 150 else 0.0, 0.0]\n")
    assert m["status"] == "failed" and "returned [nan, 0.0] at t = 1.500 s" in m["reason"]
    assert m["ended_at_s"] == pytest.approx(1.49, abs=0.011)
    assert len(pd.read_csv(next((tmp_path / "o").glob("timeseries_late_nan*.csv")))) == 150
    assert "1.49 of 2 s simulated" in capsys.readouterr().err


def test_a_signal_an_element_wraps_in_its_own_exception_keeps_what_it_flew(tmp_path, monkeypatch):
    """Its partial record said 'interrupted before it flew' and kept nothing."""
    import pandas as pd

    _signals_itself(tmp_path, monkeypatch, "wraps",
                    "except BaseException as e:\n                raise RuntimeError('wrapped') from e")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,wraps:E") == 143
    m = json.loads((tmp_path / "o.partial" / "metrics.json").read_text())["controllers"]["wraps:E"]
    assert m["status"] == "interrupted" and m["reason"] == "interrupted after t = 0.48 s"   # (pass 42, b4: the
    assert m["ended_at_s"] == pytest.approx(0.48)                              # last row kept, not the next)
    assert len(pd.read_csv(next((tmp_path / "o.partial").glob("timeseries_wraps*.csv")))) == 49


def test_a_sweep_warns_of_cells_whose_moved_command_leaves_the_envelope(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text("duration_s = 2.0\n[initial]\naltitude_m = 1000.0\nspeed_kmh = 110.0\n"
                    "[[commands]]\ntime_s = 1.0\naltitude_m = 1500.0\n[controllers]\nrun = [\"baseline\"]\n")
    assert cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "3000:4400:2", "--speed-kmh", "110:110:1",
                     "--workers", "0", "--out", str(tmp_path / "sw")]) == 0
    err = capsys.readouterr().err
    assert ("commands[0]: in the cell at 4400 m and 110 km/h, the altitude 4900 m is outside bwb_uav's envelope "
            "[0, 4500] m") in err


def test_a_description_of_more_than_one_line_is_refused(tmp_path, capsys):
    assert "description = 'a\\nb': one line of printable text: no line breaks, tabs, control characters, direction marks or invisible" in one_line(
        capsys, _run_text(tmp_path, 'description = "a\\nb"\n' + BARE))


def test_an_increment_of_the_wrong_shape_fails_the_element(tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, "col_inc", "import numpy as np\n" + PLAIN +
            "    def evaluate(self, x): return np.zeros((2, 1))\n")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,col_inc:E") == 0
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]["col_inc:E"]
    assert m["status"] == "failed" and "(a vector of shape (2,))" in m["reason"]


# --- the sixteenth pass ------------------------------------------------------------------------

@pytest.mark.parametrize("how", ["close", "replace", "close_fd"])
def test_an_element_that_breaks_stdout_loses_no_result_and_no_status(how, tmp_path, monkeypatch):
    """sys.stdout closed: a traceback and exit 1; replaced by a writer that raises: exit 120;
    os.close(1): exit 3 'Bad file descriptor'. Each in a process of its own (pytest holds stdout)."""
    import subprocess
    import sys

    breaks = {"close": "sys.stdout.close()",
              "replace": "sys.stdout = type('W', (), {'write': lambda s, t: 1 / 0, 'flush': lambda s: 1 / 0})()",
              "close_fd": "os.close(1)"}[how]
    (tmp_path / "breaks_out.py").write_text("import os, sys\n" + PLAIN + "    n = 0\n    def evaluate(self, x):\n"
                                            f"        self.n += 1\n        if self.n == 10: {breaks}\n"
                                            "        return self.u\n")
    (tmp_path / "s.toml").write_text(BARE)
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    r = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", str(tmp_path / "s.toml"),
                        "--controllers", "baseline,breaks_out:E", "--no-plots", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "; put back" in r.stderr
    assert "written to" in r.stdout and (tmp_path / "o" / "metrics.json").is_file()


def test_an_element_that_leaves_a_thread_running_does_not_hang_the_exit(tmp_path):
    """A non-daemon thread kept the process alive for ever after 'written to', deaf to signals."""
    import subprocess
    import sys

    (tmp_path / "threads.py").write_text("import threading, time\n" + PLAIN + "    def __init__(self, *a):\n"
                                         "        super().__init__(*a)\n"
                                         "        threading.Thread(target=time.sleep, args=(3600,), name='forever')"
                                         ".start()\n    def evaluate(self, x): return self.u\n")
    (tmp_path / "s.toml").write_text(BARE)
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    r = subprocess.run([sys.executable, "-c", "import sys; from acrc_jsb.cli import entry; sys.exit(entry())",
                        "run", "--scenario", str(tmp_path / "s.toml"), "--controllers", "baseline,threads:E",
                        "--no-plots", "--out", str(tmp_path / "o")], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "a thread that is not acrc-jsb's (forever) is still running; exiting without waiting" in r.stderr


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("[engine]", '[commands]\nelevator = "fcs/throttle-cmd-norm"\n[engine]'),
     "commands.elevator = 'fcs/throttle-cmd-norm': is also commands.throttle[0]"),
    (lambda t: t.replace("spin_up_throttle = 0.3", 'spin_up_throttle = 0.3\nset = { "fault/pitch-damping-factor" = 0.5 }'),
     "engine.set.'fault/pitch-damping-factor' = 0.5: acrc-jsb sets this property itself"),
])
def test_profile_values_the_harness_would_lose_are_refused(edit, message, tmp_path, capsys):
    """Two commands on one property (the elevator never commanded, the flight 'ok'); a fault
    property set by the profile (a scenario's fault of the same factor then changed nothing)."""
    ac = _users_uav(tmp_path, edit)
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert message in one_line(capsys, status)


def test_result_write_names_out_dir_and_refuses_a_nul(tmp_path):
    from acrc_jsb import api
    from acrc_jsb.errors import OutputError

    r = api.Flight("case2", controllers=["baseline"], duration_s=1.0).fly()
    with pytest.raises(OutputError, match="holds a NUL character"):
        r.write(str(tmp_path / "w\x00x"), plots=False)
    with pytest.raises(OutputError, match=r"out_dir: the name 'x+'\.\.\. is 300 bytes long") as info:
        r.write(str(tmp_path / ("x" * 300)), plots=False)
    assert "--out" not in str(info.value)


def test_a_huge_parameter_count_and_a_description_with_a_line_separator_are_refused(tmp_path, monkeypatch, capsys):
    m = _flown_plugin(tmp_path, monkeypatch, "huge_n", PLUGIN_HEAD + "    n_params = 10 ** 400\n"
                      "    def param_norm(self): return 0.0\n")
    assert m["status"] == "failed" and "it must be a whole number from 0 to 9007199254740992" in m["reason"]
    capsys.readouterr()
    assert "one line of printable text: no line breaks, tabs, control characters, direction marks or invisible" in one_line(capsys, _run_text(tmp_path, 'description = "a\\u2028b"\n' + BARE))


@pytest.mark.parametrize("name", [".x.lock", ".x.acrc-tmp-123-abcdefgh", ".x.acrc-old-77"])
def test_an_out_named_like_what_the_tool_keeps_beside_a_folder_is_refused(name, tmp_path, capsys):
    """A finished run at .NAME.acrc-tmp-<dead pid>-* was later removed as a dead run's leftover."""
    (tmp_path / "s.toml").write_text(BARE)
    status = cli.main(["run", "--scenario", str(tmp_path / "s.toml"), "--no-plots", "--out", str(tmp_path / name)])
    assert "is a name acrc-jsb gives what it keeps beside a folder" in one_line(capsys, status)
    capsys.readouterr()
    assert "is a name acrc-jsb gives" in one_line(capsys, _sweep(tmp_path, tmp_path / name))


@pytest.mark.parametrize("kind", ["text", "hard_link"])
def test_a_lock_file_of_someones_is_never_truncated_or_removed(kind, tmp_path, capsys):
    """Any regular file at .NAME.lock was taken for a stale lock: truncated, written and removed, a
    hard link's other name (a file outside the folder) overwritten with the process id."""
    precious = tmp_path / "precious.txt"
    precious.write_text("my notes\n" if kind == "text" else "12345\n")
    lock = tmp_path / ".o.lock"
    if kind == "text":
        shutil.copy(precious, lock)
    else:
        os.link(precious, lock)
    (tmp_path / "s.toml").write_text(BARE)
    status = cli.main(["run", "--scenario", str(tmp_path / "s.toml"), "--no-plots", "--out", str(tmp_path / "o")])
    assert "is in the way of the folder's lock" in one_line(capsys, status)
    assert precious.read_text() == ("my notes\n" if kind == "text" else "12345\n") and lock.exists()


def test_a_record_that_is_a_hard_link_is_never_written_through(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    outside = tmp_path / "outside.jsonl"
    os.link(out / "cells.jsonl", outside)
    (out / "cells.jsonl").write_text("")            # a cell to fly again, through the link
    before = outside.read_bytes()
    capsys.readouterr()
    assert "is a hard link (2 names for one file)" in one_line(capsys, _sweep(tmp_path, out, "--resume"))
    assert outside.read_bytes() == before


@pytest.mark.parametrize("forged", [{"status": "baseline_did_not_complete"}, {"status": "unstable"},
                                    {"seed": False}])
def test_a_resumed_record_the_study_never_writes_is_flown_again(forged, tmp_path, capsys):
    """A sweep kept a baseline cell 'baseline_did_not_complete' or 'unstable' (statuses of other
    studies), and a seed of false for seed 0 (False == 0), shown as 'False' in sweep.csv."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    rec = json.loads((out / "cells.jsonl").read_text())
    (out / "cells.jsonl").write_text(json.dumps({**rec, **forged}) + "\n")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert "1 line(s) dropped" in capsys.readouterr().err
    again = json.loads((out / "cells.jsonl").read_text())
    assert again["status"] == "ok" and again["seed"] == 0 and again["seed"] is not False


def test_a_spec_that_says_true_for_one_is_another_study(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    spec = json.loads((out / "sweep.json").read_text())
    (out / "sweep.json").write_text(json.dumps({**spec, "seeds": True}))
    capsys.readouterr()
    assert "differs in seeds)" in one_line(capsys, _sweep(tmp_path, out, "--resume"))


def test_a_worker_whose_environment_cannot_make_a_controller_stops_the_study(tmp_path, monkeypatch):
    """A worker without the plug-in's PYTHONPATH (or with ACRC_JSB_KERNEL=bogus) recorded every task
    as failed, exit 0, and --resume kept them."""
    f = tmp_path / "in.toml"
    f.write_text("a = 1\n")
    checked = tasks.Checked(lambda t: {"key": t["key"], "status": "ok"}, [str(f)], ["baseline", "nowhere_mod:E"])
    with pytest.raises(tasks.InputsDiffer, match=r"on the worker at .*cannot import module 'nowhere_mod'"):
        checked({"key": "x"})
    from acrc_jsb.control import jit

    monkeypatch.setattr(jit, "PROBLEM", "environment: ACRC_JSB_KERNEL = 'bogus': allowed 'auto'")
    with pytest.raises(tasks.InputsDiffer, match=r"ACRC_JSB_KERNEL = 'bogus'"):
        tasks.Checked(lambda t: t, [str(f)], ["baseline"])({"key": "x"})


# --- the seventeenth pass ----------------------------------------------------------------------

def test_a_plugin_module_that_changes_process_state_when_imported_has_it_put_back(tmp_path, monkeypatch, capsys):
    """Its import-time os.chdir moved a relative --out to /tmp; its import-time SIG_IGN made a run
    deaf to SIGTERM (flown to the end, exit 0)."""
    away = tmp_path / "away"
    away.mkdir()
    _plugin(tmp_path, monkeypatch, "imp_state", f"import os, signal\nos.chdir({str(away)!r})\n"
            "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n" + PLAIN + "    def evaluate(self, x): return self.u\n")
    (tmp_path / "s.toml").write_text(BARE)
    monkeypatch.chdir(tmp_path)
    before = signal.getsignal(signal.SIGTERM)
    assert cli.main(["run", "--scenario", "s.toml", "--controllers", "baseline,imp_state:E", "--out", "rel",
                     "--no-plots"]) == 0
    assert (tmp_path / "rel" / "metrics.json").is_file() and not list(away.iterdir())
    assert signal.getsignal(signal.SIGTERM) is before
    assert "imp_state:E: its module, imported, changed the handler of SIGTERM, the working folder" in \
        capsys.readouterr().err


def test_an_element_that_changes_the_umask_has_it_put_back(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "umask0", "import os\n" + PLAIN + "    def __init__(self, *a):\n"
            "        super().__init__(*a)\n        os.umask(0o777)\n    def evaluate(self, x): return self.u\n")
    before = os.umask(0o022)
    os.umask(before)
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,umask0:E") == 0
    now = os.umask(before)
    assert now == before and (tmp_path / "o" / "metrics.json").stat().st_mode & 0o400
    assert "changed the umask" in capsys.readouterr().err


def test_a_wind_in_the_profile_is_refused(tmp_path, capsys):
    """engine.set atmosphere/wind-north-fps: the trim's initial condition cleared it; nothing changed."""
    ac = _users_uav(tmp_path, lambda t: t.replace("spin_up_throttle = 0.3",
                                                  'spin_up_throttle = 0.3\nset = { "atmosphere/wind-north-fps" = 10.0 }'))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert "engine.set.'atmosphere/wind-north-fps' = 10.0: acrc-jsb sets this property itself" in one_line(capsys, status)


def test_an_interrupted_result_written_through_the_api_is_partial(tmp_path):
    """e.partial.write() wrote "complete": true for a flight that was interrupted."""
    from acrc_jsb import api
    from acrc_jsb.studies import runner

    r = api.Flight("case2", controllers=["baseline"], duration_s=1.0).fly()
    part = api.Result(r.scenario, (r.runs[0], runner.not_flown("acrc", "interrupted before it flew")))
    doc = part.write(str(tmp_path / "o"), plots=False)
    assert doc["complete"] is False and str(doc["written_to"]).endswith("o.partial")
    assert json.loads((tmp_path / "o.partial" / "metrics.json").read_text())["complete"] is False


def test_a_throttle_position_in_degrees_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path, lambda t: t.replace('throttle = "fcs/throttle-actuator-pos-norm"',
                                                  'throttle = "fcs/elevator-left-pos-deg"'))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert "surfaces.throttle = 'fcs/elevator-left-pos-deg': must be a normalised position" in one_line(capsys, status)


def test_two_flights_at_once_in_one_process_are_refused_not_garbled():
    """Two threads' flights raced on the process-wide quieting of JSBSim: misleading failures, and
    once the caller's sys.stdout left closed."""
    import threading

    from acrc_jsb import api
    from acrc_jsb.errors import ScenarioError

    api._FLYING.acquire()                     # a flight in progress in another thread
    try:
        errors = []
        t = threading.Thread(target=lambda: errors.append(
            pytest.raises(ScenarioError, api.Flight("case2", controllers=["baseline"], duration_s=1.0).fly)))
        t.start()
        t.join()
        assert errors and "another flight is flying in this process" in str(errors[0].value)
    finally:
        api._FLYING.release()
    assert api.Flight("case2", controllers=["baseline"], duration_s=1.0).fly().runs[0].status == "ok"


def test_a_link_at_the_records_temporary_name_is_never_written_through(tmp_path):
    """A symbolic link at .cells.jsonl.tmp: a resume that dropped a line wrote the records into its
    target, outside the folder, and renamed the link over the record."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("mine\n")
    (out / ".cells.jsonl.tmp").symlink_to(victim)
    with open(out / "cells.jsonl", "a") as f:
        f.write("not a record\n")                  # a line to drop: the records are rewritten
    assert _sweep(tmp_path, out, "--resume") == 0
    assert victim.read_text() == "mine\n" and not (out / "cells.jsonl").is_symlink()


@pytest.mark.parametrize("forged", [{"seed": 0.0}, {"altitude_m": 200}])
def test_a_resumed_value_of_another_number_type_is_flown_again(forged, tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    rec = json.loads((out / "cells.jsonl").read_text())
    (out / "cells.jsonl").write_text(json.dumps({**rec, **forged}) + "\n")
    assert _sweep(tmp_path, out, "--resume") == 0
    assert "1 line(s) dropped" in capsys.readouterr().err


def test_an_empty_numba_flag_and_a_scheduler_without_a_port_are_bad_input(capsys, monkeypatch):
    from acrc_jsb.control import jit

    monkeypatch.setenv("NUMBA_DISABLE_JIT", "")
    assert "NUMBA_DISABLE_JIT = ''" in jit._environment_problem()
    monkeypatch.delenv("NUMBA_DISABLE_JIT")
    status = cli.main(["sweep", "--scenario", "case1", *GRID, "--scheduler", "tcp://127.0.0.1"])
    assert "--scheduler = 'tcp://127.0.0.1': give a Dask scheduler's address" in one_line(capsys, status)


def test_margins_json_inside_its_out_is_named_as_such_even_with_force(tmp_path, capsys):
    suite = _suite(tmp_path)
    (tmp_path / "m1").mkdir()
    (tmp_path / "m1" / "margins.json").write_text('{"written_by": "acrc-jsb margins"}')
    status = cli.main(["margins", "--suite", suite, "--controllers", "acrc", "--workers", "0", "--out",
                       str(tmp_path / "m1"), "--force", "--json", str(tmp_path / "m1" / "margins.json")])
    assert "the --json file would be inside the --out folder" in one_line(capsys, status)


# --- the eighteenth sitting: left from pass 17 --------------------------------------------------
class _Bomb:
    """A task result that kills its worker when it is sent (gathered): the worker dies after its
    task finished and before the study has the result, as a worker SIGKILLed at that moment does."""

    def __reduce__(self):
        os._exit(1)


def _bomb_task(t):
    return {"key": t["key"], "status": "ok", "bomb": _Bomb()}


@pytest.mark.slow
def test_a_worker_lost_before_its_result_is_gathered_stops_the_study_within_the_timeout(tmp_path, capsys):
    """Pass 17: a scheduler study hung for ever, 1 try in 5, after its only worker was SIGKILLed
    (the study waited in Future.result() for a result that was being flown again on no worker)."""
    import subprocess
    import sys
    import time

    from dask.distributed import Client, LocalCluster

    from acrc_jsb.errors import RuntimeFault

    cluster = LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", scheduler_port=0,
                           dashboard_address=":0", silence_logs=50)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent.parent), os.environ.get("PYTHONPATH", "")])}
    worker = subprocess.Popen([str(Path(sys.executable).with_name("dask")), "worker", cluster.scheduler_address,
                               "--no-nanny", "--nthreads", "1", "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    client = Client(cluster)
    try:
        client.wait_for_workers(1, timeout=60)
        t0 = time.monotonic()
        with pytest.raises(RuntimeFault, match="has had no worker for 2 s"):
            tasks.run([{"key": "a"}], _bomb_task, tasks.Record(tmp_path / "r.jsonl"), client=client,
                      scheduler=cluster.scheduler_address, scheduler_timeout=2, progress=False)
        assert time.monotonic() - t0 < 30
    finally:
        worker.kill()
        worker.wait()
        client.close()
        cluster.close()
    assert not (tmp_path / "r.jsonl").exists() or not (tmp_path / "r.jsonl").read_text()
    assert "Traceback" not in capsys.readouterr().err


def test_an_input_file_edited_while_a_study_runs_stops_it_before_a_second_version_flies(tmp_path):
    """Pass 17: a scenario edited mid-study was flown, and the spec kept the first version's
    fingerprint, so a later --resume called the mixed study finished."""
    from acrc_jsb.errors import RuntimeFault

    f = tmp_path / "in.toml"
    f.write_text("a = 1\n")

    def fly(t):
        if t["key"] == "b":
            f.write_text("a = 2\n")            # edited while "b" flies
        return {"key": t["key"], "status": "ok"}

    rec = tasks.Record(tmp_path / "r.jsonl")
    with pytest.raises(RuntimeFault, match=r"in\.toml changed while the study ran, so its tasks would fly two "
                                           r"versions of its inputs; what was finished is recorded there"):
        tasks.run([{"key": k} for k in "abc"], fly, rec, workers=0, progress=False, inputs=[str(f)])
    assert [json.loads(x)["key"] for x in rec.path.read_text().splitlines()] == ["a"]   # not "b", flown with both
    before = tasks.file_digests([str(f)])
    f.write_text("a = 3\n")                    # edited between the spec's fingerprint and the first task
    with pytest.raises(RuntimeFault, match="changed while the study ran"):
        tasks.run([{"key": "c"}], fly, rec, workers=0, progress=False, inputs=before)
    assert tasks.digest(before) != tasks.digest([str(f)])


def test_a_sweep_fingerprints_the_bytes_its_tasks_check(tmp_path, monkeypatch):
    """The spec's fingerprint and each task's check are one reading of the files."""
    seen = {}
    original = tasks.run

    def run(*a, **kw):
        seen["inputs"] = kw["inputs"]
        return original(*a, **kw)

    monkeypatch.setattr(tasks, "run", run)
    assert _sweep(tmp_path, tmp_path / "sw") == 0
    spec = json.loads((tmp_path / "sw" / "sweep.json").read_text())
    assert isinstance(seen["inputs"], dict) and spec["inputs_sha256"] == tasks.digest(seen["inputs"])


def test_a_flight_in_another_thread_is_as_quiet_as_in_the_main_thread(tmp_path, capfd):
    """Pass 17: from a thread, JSBSim's warnings ("Property propulsion/power-available-norm is
    already defined", three lines each) reached stderr: its logger is per thread, and only the thread
    that imported the module had the quiet one."""
    import threading

    from acrc_jsb import api

    scen = tmp_path / "b.toml"
    scen.write_text('name = "b"\nduration_s = 1.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n'
                    '[controllers]\nrun = ["baseline"]\n')
    assert api.Flight(str(scen)).fly().metrics["baseline"]["status"] == "ok"   # JSBSim imported here first
    capfd.readouterr()
    got = {}
    t = threading.Thread(target=lambda: got.update(m=api.Flight(str(scen)).fly().metrics["baseline"]))
    t.start()
    t.join()
    out, err = capfd.readouterr()
    assert got["m"]["status"] == "ok"
    assert "already defined" not in err + out and "In file" not in err + out


@pytest.mark.parametrize("prop", ["fcs/throttle-actuator-pos-norm", "fcs/elevator-left-pos-deg"])
def test_an_engine_setting_the_model_recomputes_as_it_flies_is_refused(prop, tmp_path, capsys):
    """Pass 16: an actuator's position in engine.set was taken, overwritten by the model at its next
    step, and the run flew the stock airframe without a word."""
    ac = _users_uav(tmp_path, lambda t: t.replace("spin_up_throttle = 0.3",
                                                  f'spin_up_throttle = 0.3\nset = {{ "{prop}" = 0.25 }}'))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert f"engine.set.'{prop}' = 0.25: the model recomputes '{prop}' as it flies (" in one_line(capsys, status)


def test_the_stock_airframes_engine_settings_are_ones_their_models_keep(capsys):
    """The c172x's own automatic mixture control writes fcs/mixture-cmd-norm every step: its profile
    sets nothing; the J3Cub's mixture is its pilot's, and kept."""
    assert airframe.BUILTIN["c172x"]["engine"]["set"] == {}
    assert cli.main(["trim", "--aircraft", "J3Cub", "--altitude-m", "300", "--speed-kmh", "120"]) == 0


@pytest.mark.slow
@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGHUP, 129)])
def test_ctrl_c_to_the_process_group_of_a_local_cluster_study_is_one_line(sig, code, tmp_path):
    """Pass 18: a terminal's Ctrl-C reaches the whole process group; each local worker raised
    KeyboardInterrupt and printed two tracebacks before the tool's one line (exit 130). Pass 19: a
    hang-up killed multiprocessing's resource tracker, a dozen tracebacks (exit 129)."""
    import subprocess
    import sys
    import time

    scen = _short(tmp_path)
    out = tmp_path / "sw"
    p = subprocess.Popen([sys.executable, "-m", "acrc_jsb.cli", "sweep", "--scenario", str(scen), "--altitude-m",
                          "200:1400:12", "--speed-kmh", "100:120:4", "--workers", "2",
                          "--out", str(out)], stderr=subprocess.PIPE, text=True, start_new_session=True,
                         preexec_fn=lambda: [signal.signal(x, signal.SIG_DFL) for x in (signal.SIGINT, signal.SIGHUP)])
    cells = out / "cells.jsonl"
    deadline = time.time() + 240
    while time.time() < deadline and p.poll() is None and not (cells.exists() and cells.read_text().strip()):
        time.sleep(0.05)
    os.killpg(p.pid, sig)                      # while the workers fly their cells
    _, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err and "leaked" not in err, err
    assert err.strip().splitlines() == [f"acrc-jsb: interrupted; what was finished is recorded in {out}: rerun with "
                                        "--resume"]


# --- the eighteenth pass ------------------------------------------------------------------------
@pytest.mark.parametrize("where", ["evaluate", "update"])
def test_a_sweep_cell_whose_element_raises_is_recorded_as_failed_and_the_others_fly(where, tmp_path, monkeypatch,
                                                                                     capsys):
    """A plug-in's exception stopped the whole sweep: a traceback with --workers 0, "cluster lost"
    (exit 3) on workers, and every --resume the same."""
    body = ELEMENT_HEAD.replace("    def update(self, s, dt, active): pass\n",
                                "    def update(self, s, dt, active):\n        raise RuntimeError('up')\n"
                                if where == "update" else "    def update(self, s, dt, active): pass\n")
    _plugin(tmp_path, monkeypatch, f"raises_{where}", body + "    def evaluate(self, x):\n"
            + ("        raise RuntimeError('ev')\n" if where == "evaluate" else "        return self.u\n"))
    scen = _short(tmp_path)
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "200:300:2", "--speed-kmh", "120:120:1",
                     "--controllers", f"baseline,raises_{where}:E", "--workers", "0", "--out", str(out)]) == 0
    recs = [json.loads(x) for x in (out / "cells.jsonl").read_text().splitlines()]
    assert len(recs) == 4 and sum(r["status"] == "ok" for r in recs) == 2
    failed = [r for r in recs if r["status"] == "failed"]
    assert len(failed) == 2 and all("RuntimeError" in r["reason"] for r in failed)


def test_a_reason_too_long_for_the_record_is_cut_when_written_never_dropped_on_resume(tmp_path):
    rec = tasks.Record(tmp_path / "r.jsonl")
    rec.append({"key": "a", "status": "failed", "reason": "y" * 20000})
    line = json.loads((tmp_path / "r.jsonl").read_text())
    assert len(line["reason"]) == tasks.REASON_MAX_CHARS and line["reason"].endswith("(cut: 20000 characters in all)")
    again = tasks.Record(tmp_path / "r.jsonl")
    assert set(again.done()) == {"a"} and not again.dropped
    from acrc_jsb.errors import MESSAGE_MAX_CHARS, text_of

    assert len(text_of(ValueError("z" * 50000))) < MESSAGE_MAX_CHARS + 60


def test_a_gain_margin_only_bounded_by_the_declared_ranges_is_not_known_not_failed():
    from acrc_jsb.studies import margins

    def rec(value, bounded, scen="s"):
        return {"status": "ok", "controller": "acrc", "scenario": scen, "margin": "gain", "margin_value": value,
                "bounded": bounded, "reason": ""}

    _, verdict = margins.summary([rec(1.0, True)])
    assert verdict["acrc"]["gain_aim_met"] is None
    assert margins.verdict_text(verdict["acrc"], "gain").startswith("smallest gain margin at least 1 (aim 5: not known")
    _, verdict = margins.summary([rec(1.0, False), rec(2.0, True, "t")])
    assert verdict["acrc"]["gain_aim_met"] is False and "NOT met" in margins.verdict_text(verdict["acrc"], "gain")
    _, verdict = margins.summary([rec(6.0, True), rec(7.0, False, "t")])
    assert verdict["acrc"]["gain_aim_met"] is True


@pytest.mark.parametrize("turb,message", [
    ("severity = 4", "no intensity at 200 m, every altitude the flight is flown at (JSBSim's MIL-F-8785C model: "
                     "below 1000 ft (305 m) it comes from windspeed_20ft_mps alone, here 0), so it would change "
                     "nothing: give windspeed_20ft_mps"),
])
def test_turbulence_with_no_intensity_anywhere_in_the_flight_is_bad_input(turb, message, tmp_path, capsys):
    scen = tmp_path / "t.toml"
    scen.write_text(f"duration_s = 2.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n"
                    f"[disturbances.turbulence]\n{turb}\n")
    status = cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(tmp_path / "o")])
    assert message in one_line(capsys, status)
    scen.write_text(scen.read_text().replace("speed_kmh = 120.0\n", "speed_kmh = 120.0\n[[commands]]\ntime_s = 1.0\n"
                                             "altitude_m = 800.0\n"))
    from acrc_jsb.studies import scenario

    assert scenario.load(str(scen)).conditions.turbulence    # a climb into its band: it acts there


def test_the_mass_faults_act_on_the_point_mass_named_payload(tmp_path):
    from acrc_jsb.sim import disturbances as D

    xml = tmp_path / "a.xml"
    xml.write_text('<fdm_config><mass_balance><pointmass name="ballast"/><pointmass name="Payload"/>'
                   '</mass_balance></fdm_config>')
    assert D.payload_of(xml) == (1, ", 'Payload'")
    xml2 = tmp_path / "b.xml"
    xml2.write_text('<fdm_config><mass_balance><pointmass name="PILOT"/></mass_balance></fdm_config>')
    assert D.payload_of(xml2) == (0, ", 'PILOT'")


def test_tune_asks_for_the_elements_its_grid_covers(capsys):
    status = cli.main(["tune", "--controllers", "baseline"])
    msg = one_line(capsys, status)
    assert "give acrc, nn or both (the tuning grid covers these)" in msg and "module:Class" not in msg


@pytest.mark.parametrize("desc", ["a\\u0000b", "\\u001b[31mred", "bell\\u0007", "del\\u007f", "c1\\u009b"])
def test_a_description_with_a_control_character_is_bad_input(desc, tmp_path, capsys):
    assert "one line of printable text" in one_line(capsys, _run_text(tmp_path, f'description = "{desc}"\n' + BARE))


def test_a_table_key_with_a_stray_space_is_quoted(tmp_path, capsys):
    status = _run_text(tmp_path, BARE + '[controllers."acrc "]\ngamma = [1.0, 1.0]\n')
    assert "controllers.'acrc ' = " in one_line(capsys, status)


@pytest.mark.parametrize("env,message", [
    ({"NUMBA_NUM_THREADS": "0"}, "numba cannot start with this environment (ValueError: Number of threads specified "
                                 "must be > 0.); the NUMBA_* variables set: NUMBA_NUM_THREADS = '0'"),
    ({"NUMBA_OPT": "x"}, "NUMBA_OPT = 'x': numba cannot read it (ValueError:"),
])
def test_a_numba_variable_numba_cannot_take_is_one_line(env, message, tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "list"], capture_output=True, text=True,
                       env={**os.environ, **env}, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr


def test_a_task_that_raises_on_its_worker_names_the_workers_environment(tmp_path):
    from acrc_jsb.errors import RuntimeFault

    class Client:
        def submit(self, fn, t, key, pure):
            return key
    import dask.distributed
    original = dask.distributed.as_completed
    dask.distributed.as_completed = lambda futures, **kw: _Completed([_Future(None, ValueError("threads > 0"))])
    try:
        with pytest.raises(RuntimeFault, match=r"a worker could not run a task \(ValueError: threads > 0\): its "
                                               r"environment differs"):
            tasks.run([{"key": "a"}], None, tasks.Record(tmp_path / "r.jsonl"), client=Client(), progress=False)
    finally:
        dask.distributed.as_completed = original


def test_run_force_without_out_is_refused(capsys):
    status = cli.main(["run", "--scenario", "case2", "--force"])
    assert "--force: without --out every run writes a new folder" in one_line(capsys, status)


def test_resume_refuses_a_folder_without_the_marker_as_force_does(tmp_path, capsys):
    out = tmp_path / "s1"
    assert _sweep(tmp_path, out) == 0
    other = tmp_path / "s2"
    other.mkdir()
    shutil.copy(out / "sweep.json", other / "sweep.json")
    (other / "cells.jsonl").write_text("precious\n")
    capsys.readouterr()
    status = _sweep(tmp_path, other, "--resume")
    assert "--resume: this folder was not written by this command (it holds sweep.json but no .acrc-jsb)" in \
        one_line(capsys, status)
    assert (other / "cells.jsonl").read_text() == "precious\n" and not (other / ".acrc-jsb").exists()


def test_an_interrupted_resume_says_the_records_are_kept(capsys):
    import argparse

    args = argparse.Namespace(command="sweep", resume=True, out="s3")
    cli._interrupted(args, KeyboardInterrupt())
    assert "what the study had recorded in s3 is kept: rerun with --resume" in capsys.readouterr().err


# --- the nineteenth pass ------------------------------------------------------------------------
def test_a_file_the_airframe_references_outside_its_folder_is_in_the_fingerprint(tmp_path):
    """A thruster at ../../../shared/prop was read by JSBSim and left out of the fingerprint: a
    --resume after editing it mixed two propellers without a word."""
    ac = Path(_users_uav(tmp_path))
    shared = tmp_path / "shared"
    shared.mkdir()
    (ac / "bwb_uav" / "Engines" / "bwb_uav_prop.xml").rename(shared / "prop.xml")
    xml = ac / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace('<thruster file="bwb_uav_prop">', '<thruster file="../../../shared/prop">'))
    af = airframe.find("bwb_uav", str(ac))
    assert (shared / "prop.xml").resolve() in {p.resolve() for p in airframe.model_files(af)}
    before = tasks.digest(airframe.model_files(af))
    (shared / "prop.xml").write_text((shared / "prop.xml").read_text().replace("<ixx", "<!-- edited --><ixx"))
    assert tasks.digest(airframe.model_files(af)) != before


def test_a_controller_name_too_long_for_its_files_is_refused_before_anything_flies(tmp_path, capsys):
    long = "C" * 300
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--controllers", f"baseline,mod:{long}", "--out",
                       str(tmp_path / "o")])
    assert "is 304 bytes long; a controller's name is at most 200" in one_line(capsys, status)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("gains,message", [
    ("k_r_s = 0.0\nwashout_tau_s = 2.0\n", "washout_tau_s = 2.0: shapes a path whose gain k_r_s is 0"),
    ("k_psi = 0.0\nphi_cmd_limit_rad = 0.3\n", "phi_cmd_limit_rad = 0.3: shapes a path whose gain k_psi is 0"),
    ("k_h_rad_per_m = 0.0\nki_h_rad_per_m_s = 0.0\nk_hdot_rad_per_mps = 0.0\naltitude_cmd_tau_s = 10.0\n",
     "altitude_cmd_tau_s = 10.0: shapes a path whose gains k_h_rad_per_m, ki_h_rad_per_m_s are 0"),
    ("k_h_rad_per_m = 0.0\nki_h_rad_per_m_s = 0.0\nk_hdot_rad_per_mps = 0.0\ntheta_cmd_limit_rad = 0.2\n",
     "theta_cmd_limit_rad = 0.2: shapes a path whose gains k_h_rad_per_m, k_hdot_rad_per_mps, ki_h_rad_per_m_s are 0"),
])
def test_a_baseline_filter_or_limit_on_a_path_with_no_gain_is_refused(gains, message, tmp_path, capsys):
    text = BARE + '[controllers]\nrun = ["baseline"]\n[controllers.baseline.gains]\n' + gains
    assert message in one_line(capsys, _run_text(tmp_path, text))


def test_an_extreme_finite_value_leaves_the_figures_drawn(tmp_path, capsys):
    import pandas as pd

    from acrc_jsb.outputs import plotting

    t = np.arange(0.0, 2.0, 0.01)
    df = pd.DataFrame({"time_s": t, "altitude_m": 200.0 + 0 * t, "adaptive_param_norm": 1.7e308 + 0 * t})
    runs, dropped = plotting.plottable({"x": df})
    assert dropped == [("x", "adaptive_param_norm")] and runs["x"]["adaptive_param_norm"].isna().all()
    assert df["adaptive_param_norm"].iloc[0] == 1.7e308                   # the caller's frame is untouched


def test_an_api_setting_that_is_an_array_is_named_on_one_line_and_settings_are_copied(tmp_path):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError) as info:
        api.Flight(str(_short(tmp_path)), controllers=["acrc"],
                   settings={"acrc": {"intervals": np.array([[20.0, 45.0], [-0.6, 0.6]])}})
    assert "\n" not in str(info.value) and "array([[20. , 45. ], [-0.6, 0.6]])" in str(info.value)
    st = {"acrc": {"gamma": [3.0, 3.0]}}
    f = api.Flight(str(_short(tmp_path)), settings=st, controllers=["acrc"])
    st["acrc"]["gamma"][0] = float("nan")                # after the check: not what flies
    assert f.scenario.settings["acrc"]["gamma"] == [3.0, 3.0]


def test_an_integer_learning_rate_is_refused_where_the_element_is_named(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "int_rate", ELEMENT_HEAD + "    SETTINGS = {'n': Number(2, lo=1, hi=10, integer=True)}\n"
            "    LEARNING_RATES = ('n',)\n    def evaluate(self, x): return self.u\n")
    status = cli.main(["margins", "--scenario", str(_short(tmp_path)), "--controllers", "int_rate:E"])
    assert "each a Number that is not integer=True" in one_line(capsys, status)


def test_every_module_path_the_repository_cites_exists():
    """A message and the shipped profile cited acrc_jsb/disturbances.py and acrc_jsb/airframe.py
    after they moved under sim/."""
    import re

    root = Path(__file__).resolve().parents[1]
    texts = [*root.glob("acrc_jsb/**/*.py"), *root.glob("aircraft/**/*.toml"), *root.glob("aircraft/**/*.xml"),
             *root.glob("systems/*.xml"), *root.glob("docs/**/*.md"), root / "README.md"]
    cited = {m for f in texts for m in re.findall(r"acrc_jsb/[A-Za-z_/]+\.py", f.read_text(encoding="utf-8"))}
    assert cited and [c for c in sorted(cited) if not (root / c).is_file()] == []


def test_an_open_range_is_described_as_finite():
    from acrc_jsb import schema as S

    assert S.Number(lo=0.0).describe_range() == "0 or more" and S.Number(hi=1.0).describe_range() == "1 or less"


@pytest.mark.parametrize("what", ["folder", "pipe", "symbolic link to no file"])
def test_a_refused_study_force_removes_nothing_of_the_old_study(what, tmp_path, capsys):
    """A folder or a pipe at cells.jsonl: --force deleted sweep.csv, the heat maps and worst.md,
    then exited 2 with a message about --resume."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    (out / "cells.jsonl").unlink()
    if what == "folder":
        (out / "cells.jsonl").mkdir()
    elif what == "pipe":
        os.mkfifo(out / "cells.jsonl")
    else:
        (out / "cells.jsonl").symlink_to(tmp_path)
    before = sorted(p.name for p in out.iterdir())
    capsys.readouterr()
    status = _sweep(tmp_path, out, "--force")
    assert f"cells.jsonl: --force: is a {what}, not a file this study writes" in one_line(capsys, status)
    assert sorted(p.name for p in out.iterdir()) == before


def test_a_worker_running_other_acrc_jsb_code_stops_the_study(tmp_path, monkeypatch):
    f = tmp_path / "in.toml"
    f.write_text("a = 1\n")
    checked = tasks.Checked(lambda t: {"key": t["key"], "status": "ok"}, [str(f)])
    monkeypatch.setattr(tasks, "code_digest", lambda: "another checkout")
    with pytest.raises(tasks.InputsDiffer, match="acrc-jsb's own code .* is not this process's"):
        checked({"key": "x"})


def test_a_json_destination_that_changes_during_the_work_is_a_runtime_fault(tmp_path):
    import argparse

    from acrc_jsb.errors import RuntimeFault

    args = argparse.Namespace(command="design", force=False)
    with pytest.raises(RuntimeFault, match=r"its folder does not exist; it changed while the work ran, which was "
                                           r"done but is not written: rerun"):
        cli._write_json_output(str(tmp_path / "gone" / "d.json"), {}, args)
    (tmp_path / "d.json").write_text("mine\n")             # a user's file appeared where the result goes
    with pytest.raises(RuntimeFault, match="already exists"):
        cli._write_json_output(str(tmp_path / "d.json"), {}, args)
    assert (tmp_path / "d.json").read_text() == "mine\n"


# --- the twentieth pass -------------------------------------------------------------------------
@pytest.mark.parametrize("gains,message", [
    ("k_phi = 0.0\nk_psi = 1.0\n", "k_psi = 1.0: shapes a path whose gain k_phi is 0"),
    ("k_theta = 0.0\nk_h_rad_per_m = 0.01\n", "k_h_rad_per_m = 0.01: shapes a path whose gain k_theta is 0"),
    ("k_theta = 0.0\ntheta_cmd_limit_rad = 0.2\n", "theta_cmd_limit_rad = 0.2: shapes a path whose gain k_theta is 0"),
])
def test_an_outer_loop_behind_a_zero_inner_gain_is_refused(gains, message, tmp_path, capsys):
    text = BARE + '[controllers]\nrun = ["baseline"]\n[controllers.baseline.gains]\n' + gains
    assert message in one_line(capsys, _run_text(tmp_path, text))


def test_a_pipe_named_xml_in_an_aircraft_folder_never_blocks_a_study(tmp_path):
    ac = Path(_users_uav(tmp_path))
    os.mkfifo(ac / "bwb_uav" / "Engines" / "extra.xml")
    files = airframe.model_files(airframe.find("bwb_uav", str(ac)))     # returned: nothing opened the pipe
    assert not any(p.name == "extra.xml" for p in files)


def test_an_alpha_band_where_the_protection_never_engages_is_refused(tmp_path, capsys):
    text = BARE + ('[controllers]\nrun = ["acrc"]\n[controllers.acrc]\nalpha_protection_deg = [-80.0, 80.0]\n'
                   'alpha_protection_band_deg = 5.0\n')
    assert "alpha_protection_band_deg = 5: the alpha protection [-80, 80] deg holds the whole envelope's alpha" in \
        one_line(capsys, _run_text(tmp_path, text))


@pytest.mark.parametrize("setting,message", [("baseline.gains={}", "--set: baseline.gains = {}: sets nothing"),
                                             ("acrc={}", "--set = 'acrc={}': give CONTROLLER.KEY=VALUE")])
def test_an_empty_set_table_is_refused(setting, message, capsys):
    status = cli.main(["evaluate", "--suite", "quick", "--workers", "0", "--set", setting])
    assert message in one_line(capsys, status)


def test_an_empty_api_settings_table_is_refused(tmp_path):
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    for settings, message in (({"acrc": {}}, "acrc = {}: sets nothing"),
                              ({"baseline": {"gains": {}}}, "baseline.gains = {}: sets nothing")):
        with pytest.raises(AcrcError, match=message):
            api.Flight(str(_short(tmp_path)), settings=settings, controllers=["baseline", "acrc"])


def test_a_worker_that_finds_aircraft_in_other_folders_stops_the_study(tmp_path, monkeypatch):
    # another checkout with the same code: an aircraft named without a folder would be its own files
    f = tmp_path / "in.toml"
    f.write_text("a = 1\n")
    checked = tasks.Checked(lambda t: {"key": t["key"], "status": "ok"}, [str(f)])
    monkeypatch.setattr(airframe, "REPO_AIRCRAFT", tmp_path / "other-checkout" / "aircraft")
    with pytest.raises(tasks.InputsDiffer, match=r"the repository's aircraft are at .*other-checkout/aircraft, not at "
                                                  r".*aircraft as for this process"):
        checked({"key": "x"})
    monkeypatch.undo()
    assert checked({"key": "x"}) == {"key": "x", "status": "ok"}


# --- the twenty-first sitting: left from pass 20 ------------------------------------------------
def _earlier_reproduce(out):
    from acrc_jsb.outputs import results

    out.mkdir()
    results.mark(out, "reproduce")
    (out / "claims.md").write_text("# the earlier claims\n")
    results.mark(out, "reproduce", digests=("claims.md",))


def test_an_interrupted_reproduce_force_never_leaves_old_claims_beside_new_cases(tmp_path, monkeypatch, capsys):
    from acrc_jsb.studies import reproduce, runner, scenario

    out = tmp_path / "rp"
    _earlier_reproduce(out)
    monkeypatch.setattr(reproduce, "CASES", (("defaults", "case1"), ("defaults", "case2")))
    real_load, real_fly_all = scenario.load, runner.fly_all
    monkeypatch.setattr(reproduce.scenario, "load",
                        lambda name, **kw: scenario.with_duration(real_load(name, **kw), 1.0))
    calls = []

    def fly_all(sc, flown, **kw):
        calls.append(sc.name)
        real_fly_all(sc, flown, **kw)
        return KeyboardInterrupt() if len(calls) == 2 else None     # Ctrl-C in the second case
    monkeypatch.setattr(reproduce.runner, "fly_all", fly_all)
    said = []
    with pytest.raises(KeyboardInterrupt):
        reproduce.run(out, quick=True, plots=False, force=True, echo=said.append)
    assert (out / "case1" / "metrics.json").is_file() and (out / "case2.partial" / "metrics.json").is_file()
    assert not (out / "claims.md").exists()         # the earlier claims judged the case1 just replaced
    assert "the previous claims.md was removed when its first case was replaced" in said[-1]


def test_a_reproduce_force_interrupted_before_any_case_is_replaced_keeps_the_old_claims(tmp_path, monkeypatch):
    from acrc_jsb.studies import reproduce, runner, scenario

    out = tmp_path / "rp"
    _earlier_reproduce(out)
    real_load, real_fly_all = scenario.load, runner.fly_all
    monkeypatch.setattr(reproduce.scenario, "load",
                        lambda name, **kw: scenario.with_duration(real_load(name, **kw), 1.0))

    def fly_all(sc, flown, **kw):
        real_fly_all(sc, flown, **kw)
        return KeyboardInterrupt()               # Ctrl-C in the first case: it is kept as case1.partial
    monkeypatch.setattr(reproduce.runner, "fly_all", fly_all)
    with pytest.raises(KeyboardInterrupt):
        reproduce.run(out, quick=True, plots=False, force=True, echo=lambda s: None)
    assert (out / "claims.md").read_text() == "# the earlier claims\n"
    assert (out / "case1.partial" / "metrics.json").is_file() and not (out / "case1").exists()


def test_an_interrupted_regression_update_replaces_no_reference(tmp_path, monkeypatch, capsys):
    import argparse

    from acrc_jsb.studies import regression

    for case in regression.CASES:
        (tmp_path / f"metrics_{case}.json").write_text(f"old {case}\n")
    monkeypatch.setattr(regression, "REFERENCE_DIR", tmp_path)
    flown = []

    def current_metrics(case):
        flown.append(case)
        if case == "case2":
            raise KeyboardInterrupt              # Ctrl-C while case 2 flies
        return {"scenario": case, "controllers": {"baseline": dict.fromkeys(regression.KEYS, 1.0)}}
    monkeypatch.setattr(regression, "current_metrics", current_metrics)
    with pytest.raises(KeyboardInterrupt):
        cli.cmd_regression(argparse.Namespace(update=True))
    assert flown == ["case1", "case2"]
    assert [(tmp_path / f"metrics_{c}.json").read_text() for c in regression.CASES] == ["old case1\n", "old case2\n"]


def test_a_set_value_written_another_way_resumes_the_same_study(tmp_path, capsys):
    argv = ["evaluate", "--suite", str(_tiny_suite(tmp_path)), "--workers", "0", "--out", str(tmp_path / "e"),
            "--controllers", "baseline,acrc"]
    assert cli.main([*argv, "--set", "acrc.gamma=[1,2]"]) == 0
    spec = json.loads((tmp_path / "e" / "suite.json").read_text())
    assert spec["settings"] == {"acrc": {"gamma": [1.0, 2.0]}}      # as validated, not as typed
    capsys.readouterr()
    assert cli.main([*argv, "--set", "acrc.gamma=[1.0, 2.0]", "--resume"]) == 0
    assert "inputs_sha256" not in capsys.readouterr().err
    assert cli.main([*argv, "--set", "acrc.gamma=[1.0, 3.0]", "--resume"]) == 2     # another study: refused


@pytest.mark.parametrize("edit", [
    lambda r: {**r, "zz": 1},                                      # a key the tool never writes
    lambda r: {**r, "status": "diverged", "reason": ""},           # a failure that says nothing of why
    lambda r: {**r, "status": "failed", "reason": None},
])
def test_a_record_the_tool_would_never_write_is_dropped_on_resume(edit, tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    cells = out / "cells.jsonl"
    rec = json.loads(cells.read_text())
    cells.write_text(json.dumps(edit(rec)) + "\n")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert "1 line(s) dropped" in capsys.readouterr().err
    assert json.loads(cells.read_text()) .keys() == rec.keys()
    assert json.loads(cells.read_text())["status"] == "ok"


def test_every_record_a_study_writes_is_one_its_resume_keeps(tmp_path, capsys):
    out = tmp_path / "ev"
    argv = ["evaluate", "--suite", str(_tiny_suite(tmp_path)), "--workers", "0", "--out", str(out),
            "--controllers", "baseline,acrc"]
    assert cli.main(argv) == 0
    capsys.readouterr()
    assert cli.main([*argv, "--resume"]) == 0
    assert "dropped" not in capsys.readouterr().err


# --- the twenty-first pass ----------------------------------------------------------------------
@pytest.mark.parametrize("turbulence,message", [
    ("severity = 1\nwindspeed_20ft_mps = 0.0\n", "for x, it has no intensity at 200 m"),
])
def test_a_suites_turbulence_without_intensity_is_refused_beside_a_calm_variant(turbulence, message, tmp_path,
                                                                                capsys):
    suite = _tiny_suite(tmp_path, BARE.replace("duration_s", 'name = "x"\nduration_s'))
    suite.write_text(suite.read_text().replace('variants = ["calm"]\n', "") + "[turbulence]\n" + turbulence)
    status = cli.main(["evaluate", "--suite", str(suite), "--controllers", "baseline", "--workers", "0",
                       "--out", str(tmp_path / "e")])
    assert message in one_line(capsys, status)
    assert not (tmp_path / "e").exists()


def test_margins_says_that_a_suites_turbulent_variant_is_not_flown(tmp_path, monkeypatch, capsys):
    from acrc_jsb.studies import margins

    (tmp_path / "s.toml").write_text(BARE)
    suite = tmp_path / "su.toml"
    suite.write_text(f'seeds = [7]\n[turbulence]\nseverity = 1\nwindspeed_20ft_mps = 0.0\n'
                     f'[[scenarios]]\nscenario = "{tmp_path / "s.toml"}"\n')

    def stop(*a, **k):                        # stopped after the checks: what is said before anything flies
        raise SystemExit
    monkeypatch.setattr(margins, "check_no_delay", stop)
    with pytest.raises(SystemExit):           # its turbulence, which evaluate refuses here, is not refused
        margins.run(str(suite), tmp_path / "m", controllers=("acrc",), workers=0, progress=False)
    assert "margins searches each scenario calm: the turbulent variant of s (its seeds and the suite's " \
           "turbulence) is not flown" in capsys.readouterr().err


@pytest.mark.parametrize("step,gains,message", [
    ("heading_change_deg = 20.0", "k_psi = 0.0", "steps the heading, but the baseline's heading loop is open "
                                                "(k_psi is 0 in the gains flown)"),
    ("heading_change_deg = 20.0", "k_phi = 0.0", "heading loop is open (k_phi is 0"),
    ("speed_kmh = 125.0", "k_v_per_mps = 0.0\nki_v_per_m = 0.0", "speed loop is open (k_v_per_mps and ki_v_per_m are 0"),
    ("altitude_change_m = 5.0", "k_h_rad_per_m = 0.0\nki_h_rad_per_m_s = 0.0\nk_hdot_rad_per_mps = 0.0",
     "altitude loop is open (k_h_rad_per_m and ki_h_rad_per_m_s are 0"),
])
def test_a_step_into_an_open_baseline_loop_is_refused(step, gains, message, tmp_path, capsys):
    text = BARE + f"[[commands]]\ntime_s = 1.0\n{step}\n[controllers.baseline.gains]\n{gains}\n"
    assert message in one_line(capsys, _run_text(tmp_path, text))


def test_the_open_loops_follow_the_law():
    from acrc_jsb.control.baseline import BaselineGains

    g = BaselineGains()
    assert g.open_loops() == {}
    assert g.with_overrides({"k_v_per_mps": 0.0}).open_loops() == {}             # the integrator still acts
    assert "speed" in g.with_overrides({"k_v_per_mps": 0.0, "speed_integrator": False}).open_loops()
    assert g.with_overrides({"k_h_rad_per_m": 0.0}).open_loops() == {}           # its integral still acts
    assert g.with_overrides({"k_theta": 0.0}).open_loops() == {"altitude": "k_theta"}


def test_a_profile_full_scale_that_the_model_contradicts_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path, edit=lambda t: t.replace("full_scale_deg = 30.0", "full_scale_deg = 15.0")
                    .replace("limit_deg = 30.0", "limit_deg = 15.0"))
    status = _run_text(tmp_path, BARE, "--aircraft-dir", str(ac))
    assert "surfaces.full_scale_deg = 15: a unit elevator command moves fcs/elevator-left-pos-deg by 30 deg in " \
           "bwb_uav.xml" in one_line(capsys, status)
    status = cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"])
    assert "surfaces.full_scale_deg = 15" in one_line(capsys, status)


@pytest.mark.parametrize("aircraft,point", [("bwb_uav", (200.0, 120.0)), ("c172x", (1000.0, 180.0)),
                                            ("J3Cub", (300.0, 120.0))])
def test_the_shipped_and_built_in_profiles_match_their_models_elevator(aircraft, point):
    from acrc_jsb.sim.jsbsim_adapter import Simulator

    sim = Simulator(aircraft, None, 0.01)
    sim.trim(*point, 0.0)
    measured = sim.elevator_scale_deg()
    assert sim.full_scale_deg / 1.5 <= measured <= sim.full_scale_deg * 1.5, measured
    if aircraft == "bwb_uav":
        assert measured == pytest.approx(30.0, rel=1e-6)          # its actuators are linear


@pytest.mark.parametrize("table", ["[controllers.baseline.gains]", "[controllers.acrc]", "[disturbances]",
                                   "[controllers.baseline]", "[rates]"])
def test_an_empty_table_in_a_scenario_is_refused_as_from_set(table, tmp_path, capsys):
    text = BARE + '[controllers]\nrun = ["baseline", "acrc"]\n' + table + "\n"
    assert f"{table.strip('[]')} = {{}}: sets nothing, so it changes nothing" in one_line(capsys, _run_text(tmp_path, text))


def test_a_suites_severity_is_called_inert_only_where_it_acts_in_no_turbulent_flight(tmp_path, capsys):
    from acrc_jsb.studies import suite as SU

    low = tmp_path / "low.toml"
    low.write_text(BARE)                                  # the design point, 200 m: below 1000 ft
    high = tmp_path / "high.toml"
    high.write_text(BARE.replace("altitude_above_design_m = 0.0", "altitude_above_design_m = 800.0"))
    for files, given, warned in (([low], "severity = 5\n", True), ([low, high], "severity = 5\n", False),
                                 ([low], "", False)):     # acts at 1000 m; a default is no value given
        suite = tmp_path / "su.toml"
        suite.write_text("[turbulence]\nwindspeed_20ft_mps = 15.0\n" + given +
                         "".join(f'[[scenarios]]\nscenario = "{f}"\n' for f in files))
        SU.check(SU.load(str(suite)), ["baseline"])
        err = capsys.readouterr().err
        assert ("turbulence.severity changes nothing where low fly" in err) == warned, (files, given, err)


@pytest.mark.parametrize("command", ["run", "evaluate"])
def test_force_onto_a_case_of_a_reproduce_beside_its_claims_is_refused(command, tmp_path, capsys):
    from acrc_jsb.outputs import results

    rp = tmp_path / "rp"
    _earlier_reproduce(rp)
    name = "case1" if command == "run" else "suite_su"
    (rp / name).mkdir()
    (rp / name / "metrics.json").write_text("{}\n")
    results.mark(rp / name, "run" if command == "run" else "acrc-jsb evaluate")
    results.mark(rp, "reproduce", digests=("claims.md",))          # the reproduce lists its case
    before = sorted(p.name for p in (rp / name).iterdir())
    argv = {"run": ["run", "--scenario", str(_short(tmp_path)), "--no-plots"],
            "evaluate": ["evaluate", "--suite", str(_tiny_suite(tmp_path)), "--workers", "0",
                         "--controllers", "baseline"]}[command]
    line = one_line(capsys, cli.main([*argv, "--out", str(rp / name), "--force"]))
    assert f"--force: is the {name} of the acrc-jsb reproduce in {rp}, whose claims.md judges it" in line
    assert sorted(p.name for p in (rp / name).iterdir()) == before
    assert (rp / "claims.md").read_text() == "# the earlier claims\n"


# --- the twenty-second pass ---------------------------------------------------------------------
def _versioned_element(tmp_path, k):
    return (ELEMENT_HEAD.replace("from acrc_jsb.schema import Number\n", "from acrc_jsb.schema import Number\n"
                                 "import numpy as np\n")
            + "    SETTINGS = {'gain': Number(1.0, lo=0.0, hi=10.0)}\n"
            + f"    def evaluate(self, x): return np.array([{k} * self.own['gain'], 0.0])\n")


def test_a_plug_in_edited_between_a_study_and_its_resume_is_another_study(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "versioned_el", _versioned_element(tmp_path, 1e-4))
    scen = _short(tmp_path)
    argv = ["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline,versioned_el:E", "--workers", "0",
            "--out", str(tmp_path / "sw")]
    assert cli.main(argv) == 0
    spec = json.loads((tmp_path / "sw" / "sweep.json").read_text())
    (tmp_path / "versioned_el.py").write_text(_versioned_element(tmp_path, 2e-4))     # its code, edited
    capsys.readouterr()
    assert "inputs_sha256" in one_line(capsys, cli.main([*argv, "--resume"]))
    assert json.loads((tmp_path / "sw" / "sweep.json").read_text()) == spec


def test_a_worker_that_imported_a_plug_in_before_it_was_edited_stops_the_study(tmp_path, monkeypatch):
    from acrc_jsb.control.element import element_class

    _plugin(tmp_path, monkeypatch, "stale_el", _versioned_element(tmp_path, 1e-4))
    element_class("stale_el:E")                          # imported by this process (a worker) now
    f = tmp_path / "stale_el.py"
    f.write_text(_versioned_element(tmp_path, 2e-4))     # then edited, before a study that reads the new file
    checked = tasks.Checked(lambda t: {"key": t["key"], "status": "ok"}, [str(f)], ["stale_el:E"])
    with pytest.raises(tasks.InputsDiffer, match=r"the element stale_el:E flies .*stale_el\.py as it was when that "
                                                  r"process imported it, not as the study read it"):
        checked({"key": "x"})


def test_a_study_begun_by_other_acrc_jsb_code_is_not_finished_by_this_one(tmp_path, capsys):
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    spec = json.loads((out / "sweep.json").read_text())
    assert spec["code_sha256"] == tasks.code_digest()
    (out / "sweep.json").write_text(json.dumps({**spec, "code_sha256": "another version"}))
    capsys.readouterr()
    assert "code_sha256" in one_line(capsys, _sweep(tmp_path, out, "--resume"))


def test_a_signal_after_the_last_flight_writes_the_whole_run(tmp_path, monkeypatch, capsys):
    from acrc_jsb.studies import runner

    real = runner.fly_all

    def fly_all(sc, flown, **kw):
        real(sc, flown, **kw)
        return KeyboardInterrupt()                # Ctrl-C once every flight has ended, before the folder
    monkeypatch.setattr(runner, "fly_all", fly_all)
    out = tmp_path / "o"
    status = cli.main(["run", "--scenario", str(_short(tmp_path)), "--out", str(out), "--no-plots"])
    assert status == 130
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["complete"] is True and not (tmp_path / "o.partial").exists()
    assert "every flight had ended: the whole run is in" in capsys.readouterr().err


# --- the twenty-third pass ----------------------------------------------------------------------
TAU = "[controllers.baseline.gains]\naltitude_cmd_tau_s = 5.0\n"


def test_an_altitude_prefilter_where_no_altitude_step_is_flown_is_refused(tmp_path, capsys):
    text = BARE + "[[commands]]\ntime_s = 1.0\nspeed_kmh = 125.0\n" + TAU      # a speed step: no altitude step
    assert "controllers.baseline.gains.altitude_cmd_tau_s = 5.0: shapes the altitude command, which no step of " \
           "the flight changes (no command gives altitude_m)" in one_line(capsys, _run_text(tmp_path, text))
    (tmp_path / "short.toml").write_text(text)
    status = cli.main(["sweep", "--scenario", str(tmp_path / "short.toml"), *GRID,
                       "--workers", "0", "--out", str(tmp_path / "sw")])
    assert "altitude_cmd_tau_s = 5.0: shapes the altitude command" in one_line(capsys, status)
    assert not (tmp_path / "sw").exists()


def test_an_altitude_prefilter_with_an_altitude_step_is_flown(tmp_path, capsys):
    text = BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n" + TAU
    assert _run_text(tmp_path, text) == 0
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["controllers"]["baseline"]["status"] == "ok"


def test_a_suite_wide_altitude_prefilter_is_judged_over_the_whole_suite(tmp_path):
    from acrc_jsb.errors import ScenarioError
    from acrc_jsb.studies import suite as SU

    (tmp_path / "flat.toml").write_text(BARE)
    (tmp_path / "step.toml").write_text(BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n")
    tau = {"baseline": {"gains": {"altitude_cmd_tau_s": 5.0}}}
    for names, refused in ((["flat"], True), (["flat", "step"], False)):
        f = tmp_path / f"su_{len(names)}.toml"
        f.write_text("".join(f'[[scenarios]]\nscenario = "{tmp_path / n}.toml"\nvariants = ["calm"]\n' for n in names))
        s = SU.load(str(f))
        if refused:
            with pytest.raises(ScenarioError, match=r"--set baseline.gains.altitude_cmd_tau_s = 5.0: shapes the "
                                                    r"altitude command, which no step of any flight of .*su_1.toml"):
                SU.check(s, ["baseline", "acrc"], tau)
        else:                                 # it acts in one of them: the flat one flies it too
            assert SU.check(s, ["baseline", "acrc"], tau) == tau


def _signalled_once_after_writing(monkeypatch, name):
    from acrc_jsb.outputs import results

    real, sent = results.replace_file, []

    def replace_file(path, *a, **k):
        out = real(path, *a, **k)
        if Path(path).name == name and not sent:
            sent.append(1)
            os.kill(os.getpid(), signal.SIGTERM)         # between the study's first output and the others
        return out
    monkeypatch.setattr(results, "replace_file", replace_file)


@pytest.mark.parametrize("study", ["evaluate", "sweep"])
def test_a_signal_while_a_study_writes_its_outputs_leaves_them_all_written(study, tmp_path, monkeypatch, capsys):
    out = tmp_path / "st"
    if study == "evaluate":
        argv = ["evaluate", "--suite", _suite(tmp_path), "--controllers", "baseline", "--workers", "0"]
        outputs = ["summary.csv", "summary.md", "suite.png"]
    else:
        argv = ["sweep", "--scenario", str(_short(tmp_path)), *GRID, "--controllers", "baseline", "--workers", "0"]
        outputs = ["sweep.csv", "worst.md", "heatmap_rms_baseline.png"]
    _signalled_once_after_writing(monkeypatch, outputs[0])
    status = cli.main([*argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 143, err
    assert [f for f in outputs if not (out / f).is_file()] == []
    assert "every flight had ended, and the study's outputs are all written in" in err


def test_write_whole_raises_the_held_signal_after_the_last_file():
    from acrc_jsb import interrupts

    written = []

    def write():
        written.append("first")
        os.kill(os.getpid(), signal.SIGINT)
        written.append("last")
        return "result"
    old = interrupts.install()
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            tasks.write_whole(write)
        assert tasks.write_whole(lambda: "quiet") == "quiet"
    finally:
        interrupts.restore(old)
    assert written == ["first", "last"] and caught.value.outputs_written is True


# --- the twenty-fourth pass ---------------------------------------------------------------------
@pytest.mark.parametrize("element,inputs,intervals,message", [
    ("acrc", None, "[[72.0, 162.0], [-0.6, 0.6]]", "intervals[0] = [72, 162] for Vt lies wholly outside the 20.83 to "
                                                   "44.44 m/s that Vt can reach (the profile's envelope.speed_kmh)"),
    ("nn", None, "[[300.0, 9000.0], [-0.6, 0.6]]", "intervals[0] = [300, 9000] for Vt lies wholly outside"),
    ("acrc", '["theta", "q"]', "[[20.0, 45.0], [-0.6, 0.6]]", "intervals[0] = [20, 45] for theta lies wholly outside "
                                                            "the -1.571 to 1.571 rad"),
    ("acrc", '["q", "alpha"]', "[[-0.6, 0.6], [0.5, 1.0]]", "intervals[1] = [0.5, 1] for alpha lies wholly outside"),
])
def test_an_input_interval_the_input_never_enters_is_refused(element, inputs, intervals, message, tmp_path, capsys):
    table = (f"inputs = {inputs}\n" if inputs else "") + f"intervals = {intervals}\n"
    text = BARE + f'[controllers]\nrun = ["baseline", "{element}"]\n[controllers.{element}]\n{table}'
    assert message in one_line(capsys, _run_text(tmp_path, text))


def test_an_input_interval_that_overlaps_what_the_input_reaches_is_taken():
    from acrc_jsb.control import element as EL
    from acrc_jsb.errors import ScenarioError

    uav = {"chebyshev": {"vt_mps": [20.0, 45.0], "q_radps": [-0.6, 0.6]},
           "envelope": {"alpha_deg": [-15.0, 20.0], "speed_kmh": [75.0, 160.0]}}
    EL.make("acrc", {"intervals": [[40.0, 200.0], [-0.6, 0.6]]}, uav)         # 40-44.4 m/s of it is reachable
    EL.make("acrc", {"inputs": ["q"], "intervals": [[5.0, 10.0]], "gamma": [3.0]}, uav)   # nothing bounds q
    with pytest.raises(ScenarioError, match="for Vt lies wholly outside"):
        EL.make("acrc", {"intervals": [[44.5, 200.0], [-0.6, 0.6]]}, uav)
    EL.make("acrc", {"intervals": [[-1.0, 1.0], [-1.0, 1.0]]})     # made alone, on a plant of the caller's


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("intervals = [[20.0, 45.0], [-0.6, 0.6]]\ngamma", "intervals = [[72.0, 162.0], [-0.6, 0.6]]"
                         "\ngamma"), "profile.toml: retrofit.acrc.intervals = [[72.0, 162.0], [-0.6, 0.6]]: "
                                     "intervals[0] = [72, 162] for Vt lies wholly outside"),
    (lambda t: t.replace("vt_mps = [20.0, 45.0]", "vt_mps = [72.0, 162.0]"),
     "profile.toml: chebyshev.vt_mps = [72.0, 162.0]: lies wholly outside the airspeeds of envelope.speed_kmh"),
    (lambda t: t.replace('rudder = "fcs/rudder-pos-deg"', 'rudder = "fcs/aileron-left-pos-deg"'),
     "profile.toml: surfaces.rudder = 'fcs/aileron-left-pos-deg': is also surfaces.aileron_left"),
    (lambda t: t.replace('aileron_right = "fcs/aileron-right-pos-deg"', 'aileron_right = "fcs/elevator-left-pos-deg"'),
     "surfaces.aileron_right = 'fcs/elevator-left-pos-deg': is also surfaces.elevator_left"),
])
def test_a_profile_whose_positions_or_intervals_contradict_it_is_refused(edit, message, tmp_path, capsys):
    status = _run_text(tmp_path, BARE, "--aircraft-dir", _users_uav(tmp_path, edit=edit))
    assert message in one_line(capsys, status)


def test_a_profile_may_log_both_sides_of_one_surface_from_one_position(tmp_path):
    from acrc_jsb.sim import airframe as AF

    ac = _users_uav(tmp_path, edit=lambda t: t.replace('elevator_right = "fcs/elevator-right-pos-deg"',
                                                       'elevator_right = "fcs/elevator-left-pos-deg"'))
    af = AF.find("bwb_uav", ac)
    assert af.profile["surfaces"]["elevator_right"] == af.profile["surfaces"]["elevator_left"]


def test_an_aircraft_folder_without_a_profile_names_the_defaults_and_the_undriven_elevator(tmp_path, capsys):
    ac = _users_uav(tmp_path)
    (Path(ac) / "bwb_uav" / "profile.toml").unlink()
    status = _run_text(tmp_path, BARE, "--aircraft-dir", ac)
    line = one_line(capsys, status)
    assert f"the defaults (no {Path(ac) / 'bwb_uav' / 'profile.toml'}): surfaces.elevator_left = " \
           "'fcs/elevator-pos-deg': does not move with the elevator command in bwb_uav.xml" in line


def test_sensor_noise_without_a_deviation_quotes_the_table_as_written(tmp_path, capsys):
    line = one_line(capsys, _run_text(tmp_path, BARE + "[disturbances.sensor_noise]\nseed = 5\n"))
    assert "disturbances.sensor_noise = {'seed': 5}: sets no standard deviation" in line
    assert "r_radps, phi_rad, theta_rad, psi_rad above 0" in line


@pytest.mark.parametrize("argv", [["list"], ["trim", "--altitude-m", "200", "--speed-kmh", "120"]])
def test_a_command_that_only_prints_refuses_a_closed_stdout(argv):
    import subprocess
    import sys

    p = subprocess.run(["sh", "-c", f'"{sys.executable}" -m acrc_jsb.cli {" ".join(argv)} >&-'], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [f"acrc-jsb: error: stdout is closed (acrc-jsb {argv[0]} >&-), and what "
                                             f"{argv[0]} gives is what it prints; give it a file, a pipe or /dev/null"]


# --- the twenty-fifth pass ----------------------------------------------------------------------
@pytest.mark.parametrize("forge", [{"status": "untrimmable", "reason": "forged"}, {"reason": "forged"}])
def test_a_resumed_flight_record_that_contradicts_itself_is_dropped_and_flown_once(forge, tmp_path, capsys):
    """An "untrimmable" cell that holds the metrics of a flight, an "ok" one with a failure's reason."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    rec = out / "cells.jsonl"
    good = json.loads(rec.read_text().splitlines()[0])
    rec.write_text(json.dumps({**good, **forge}) + "\n")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert "1 line(s) dropped" in capsys.readouterr().err
    lines = [json.loads(x) for x in rec.read_text().splitlines()]
    assert len(lines) == 1 and lines[0]["status"] == "ok" and not lines[0]["reason"]


def test_the_records_a_flight_writes_agree_with_themselves():
    keys = ("altitude_error_rms_m", "wall_s")
    assert tasks.finite_or_none({"status": "untrimmable", "reason": "no trim", "wall_s": 0.1}, keys)
    assert tasks.finite_or_none({"status": "failed", "reason": "x", "altitude_error_rms_m": 1.0}, keys)  # part flown
    assert tasks.finite_or_none({"status": "ok", "reason": "", "altitude_error_rms_m": 1.0}, keys)
    assert not tasks.finite_or_none({"status": "untrimmable", "reason": "x", "altitude_error_rms_m": 1.0}, keys)
    assert not tasks.finite_or_none({"status": "ok", "reason": "x", "altitude_error_rms_m": 1.0}, keys)
    # a margin search's "ok" says what bounded it: another study's records, not a flight's
    assert tasks.finite_or_none({"status": "ok", "reason": "stable up to 2"}, (), statuses=tasks.MARGIN_STATUSES)


@pytest.mark.parametrize("where", ["Engines/bwb_uav_prop.xml", "Systems/split_surface_actuators.xml", "aero.xml"])
def test_a_named_pipe_where_the_model_refers_to_a_file_is_refused_not_waited_on(where, tmp_path, capsys):
    ac = Path(_users_uav(tmp_path))
    fifo = ac / "bwb_uav" / where
    fifo.parent.mkdir(exist_ok=True)
    if fifo.exists():
        fifo.unlink()
    if where == "aero.xml":                           # a section moved out with file=
        xml = ac / "bwb_uav" / "bwb_uav.xml"
        xml.write_text(xml.read_text().replace("</fdm_config>", '  <system file="aero.xml"/>\n</fdm_config>'))
    os.mkfifo(fifo)
    status = cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"])
    assert f"{fifo}: is a named pipe, which " in one_line(capsys, status)


# --- the twenty-sixth pass ----------------------------------------------------------------------
@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_the_command_line_module_is_read_is_one_line(sig, status):
    """The console script installs its handlers before it reads acrc_jsb.cli and everything that
    imports (0.1-0.3 s): a signal then was a KeyboardInterrupt traceback and exit -2."""
    import subprocess
    import sys

    code = ("import builtins, os, signal\nimport acrc_jsb.launch as L\nreal = builtins.__import__\n"
            "def imp(name, globals=None, locals=None, fromlist=(), level=0):\n"
            f"    if fromlist and 'cli' in fromlist:\n        os.kill(os.getpid(), {int(sig)})\n"
            "    return real(name, globals, locals, fromlist, level)\n"
            "builtins.__import__ = imp\nL.entry()\n")
    p = subprocess.run([sys.executable, "-c", code, "list"], capture_output=True, text=True, timeout=120)
    assert p.returncode == status, p.stderr
    assert p.stderr.strip().splitlines() == ["acrc-jsb: interrupted; nothing was flown yet"]


def test_a_signal_python_could_only_ignore_is_honoured_at_the_next_task(tmp_path, capsys):
    """A SIGTERM that landed in a __del__ (llvmlite's ObjectRef) went to sys.unraisablehook, was
    printed as a warning, and the sweep flew on to exit 0."""
    from acrc_jsb import interrupts

    def fly(t):
        if t["key"] == "a":                      # what the unraisable hook is handed for such a signal
            exc = interrupts.interrupt_for(signal.SIGTERM)
            cli._unraisable(type("U", (), {"exc_value": exc, "object": None})())
        return {"key": t["key"], "status": "ok"}

    rec = tasks.Record(tmp_path / "r.jsonl")
    with pytest.raises(KeyboardInterrupt):
        tasks.run([{"key": k} for k in "abc"], fly, rec, workers=0, progress=False)
    assert [json.loads(x)["key"] for x in rec.path.read_text().splitlines()] == ["a"]   # kept; b, c not flown
    assert "was ignored" not in capsys.readouterr().err
    assert interrupts.take_swallowed() is None


def test_sensor_noise_that_nothing_flown_reads_is_warned_about(tmp_path, capsys):
    text = BARE + ('[controllers]\nrun = ["baseline", "acrc"]\n[controllers.baseline.gains]\nk_r_s = 0.0\n'
                   "k_hdot_rad_per_mps = 0.0\n[disturbances.sensor_noise]\nr_radps = 0.01\nclimb_rate_mps = 0.1\n"
                   "airspeed_mps = 0.1\n")
    assert _run_text(tmp_path, text) == 0
    err = capsys.readouterr().err
    for k, gain in (("r_radps", "k_r_s"), ("climb_rate_mps", "k_hdot_rad_per_mps")):
        assert f"disturbances.sensor_noise.{k}: nothing flown here reads it (the baseline through {gain}, 0 in the " \
               "gains flown; the elements do not read it), so it changes nothing" in err
    assert "sensor_noise.airspeed_mps" not in err          # the baseline's speed loop and the element read it


# --- the twenty-seventh pass --------------------------------------------------------------------
def test_a_trim_outside_the_envelopes_alpha_is_refused_not_flown_as_diverged(tmp_path, capsys):
    ac = _users_uav(tmp_path, edit=lambda t: t.replace("alpha_deg = [-15.0, 20.0]", "alpha_deg = [-15.0, 2.0]"))
    status = _run_text(tmp_path, BARE.replace("[initial]", '[controllers]\nrun = ["baseline"]\n[initial]'),
                       "--aircraft-dir", ac)
    assert "design_point: trims at alpha 3." in (line := one_line(capsys, status))
    assert "outside bwb_uav's envelope alpha_deg [-15, 2]" in line


def test_a_fault_the_aircraft_has_no_property_for_names_the_scenario_and_the_field(tmp_path, capsys):
    text = ('aircraft = "c172x"\nduration_s = 3.0\n[initial]\naltitude_m = 1000\nspeed_kmh = 180\n[[faults]]\n'
            'kind = "elevator_effectiveness"\ntime_s = 1.0\nfactor = 0.5\n')
    line = one_line(capsys, _run_text(tmp_path, text))
    assert "s.toml (aircraft c172x): faults[0].kind = 'elevator_effectiveness': needs the property " \
           "'fault/elevator-left-effectiveness', which c172x.xml does not have" in line


def test_an_acrc_jsb_variable_nothing_reads_is_warned_about(monkeypatch, capsys):
    monkeypatch.setenv("ACRC_JSB_KERNAL", "python")
    assert cli.main(["list"]) == 0
    assert "acrc-jsb: warning: environment: ACRC_JSB_KERNAL is not a variable acrc-jsb reads, so it changes " \
           "nothing; did you mean 'ACRC_JSB_KERNEL'?" in capsys.readouterr().err


def test_seeds_that_only_an_elements_start_takes_are_said_to_leave_the_others_alone(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + '[controllers]\nrun = ["baseline", "nn"]\n')
    assert cli.main(["sweep", "--scenario", str(scen), *GRID, "--seeds", "2", "--workers", "0",
                     "--out", str(tmp_path / "sw")]) == 0
    assert "--seeds = 2: only the random start of nn is seeded (no turbulence, no sensor noise), so baseline " \
           "flies the same in every seed" in capsys.readouterr().err


# --- the twenty-eighth pass ---------------------------------------------------------------------
def test_an_element_that_blocks_the_signals_has_the_mask_put_back_and_its_signal_honoured(tmp_path, monkeypatch,
                                                                                           capsys):
    """Its evaluate blocked SIGINT with pthread_sigmask: a Ctrl-C then (to the main thread; one to the process goes
    to a thread that does not block it) was lost, the run flown whole, exit 0."""
    _plugin(tmp_path, monkeypatch, "masks", "import signal, threading\n" + PLAIN + "    sent = []\n"
            "    def evaluate(self, x):\n        signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGINT])\n"
            "        if not E.sent:\n"
            "            E.sent.append(signal.pthread_kill(threading.main_thread().ident, signal.SIGINT))\n"
            "        return self.u\n")
    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    status = _run_text(tmp_path, BARE, "--controllers", "masks:E,baseline")
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
    assert status == 130
    err = capsys.readouterr().err
    assert "masks:E: the element changed the signal mask; put back" in err
    kept = json.loads((tmp_path / "o.partial" / "metrics.json").read_text())
    assert kept["complete"] is False and kept["controllers"]["masks:E"]["status"] == "ok"     # its flight kept whole
    assert kept["controllers"]["baseline"]["reason"] == "interrupted before it flew"              # none flown after


@pytest.mark.parametrize("exit_call", ["os._exit, 0", "sys.exit, 0"])
def test_an_exit_function_a_plugin_registers_does_not_change_the_status(exit_call, tmp_path):
    """Its module's atexit.register(os._exit, 0) turned the exit 2 of a bad input into 0."""
    import subprocess
    import sys

    (tmp_path / "at_exit.py").write_text("import atexit, os, sys\natexit.register(" + exit_call + ")\n" + PLAIN +
                                         "    def evaluate(self, x): return self.u\n")
    (tmp_path / "s.toml").write_text(BARE + "[retrofit]\nk_obs = -1.0\n")
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "run", "--scenario", "s.toml", "--controllers",
                        "at_exit:E", "--no-plots"], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert p.returncode == 2, p.stderr
    assert "k_obs" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_an_acrc_input_whose_rate_is_0_is_warned_about(tmp_path, capsys):
    """gamma = [0.0, 3.0]: the Vt polynomials never adapted, and any Vt interval flew byte-identically."""
    assert _run_text(tmp_path, BARE + "[controllers.acrc]\ngamma = [0.0, 3.0]\n", "--controllers", "acrc") == 0
    err = capsys.readouterr().err
    assert "s.toml: controllers.acrc.gamma = [0.0, 3.0]: the rate of Vt (intervals[0] = [20.0, 45.0]) is 0, so its " \
           "polynomials never adapt and its interval changes nothing flown" in err
    assert err.count("warning") == 1


@pytest.mark.parametrize("value,warned", [("0", False), ("off", False), ("maybe", True)])
def test_an_acrc_jsb_debug_that_is_neither_on_nor_off_is_warned_about(value, warned, monkeypatch, capsys):
    """ACRC_JSB_DEBUG=0 switched JSBSim's output on (any value did), and 'maybe' was taken without a word."""
    from acrc_jsb.control.jit import debug_on

    monkeypatch.setenv("ACRC_JSB_DEBUG", value)
    assert not debug_on()
    assert cli.main(["list"]) == 0
    assert ("ACRC_JSB_DEBUG = 'maybe': allowed 1, true, yes, on" in capsys.readouterr().err) is warned


def test_a_sweeps_turbulence_is_judged_in_its_cells_not_at_the_scenarios_start(tmp_path, capsys):
    """Judged at the scenario's own 3000 m, severity 1 was refused as absent in a grid at 100-200 m
    (where its 15 m/s wind speed acts), and a 200 m start warned of the severity in a grid at 400 m."""
    scen = tmp_path / "s.toml"
    scen.write_text('duration_s = 2.0\n[initial]\naltitude_m = 3000.0\nspeed_kmh = 120.0\n[controllers]\n'
                    'run = ["baseline"]\n[disturbances]\nturbulence = { severity = 1, windspeed_20ft_mps = 15.0 }\n')
    grid = ["--speed-kmh", "120:120:1", "--workers", "0"]
    assert cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "400:500:2", *grid,
                     "--out", str(tmp_path / "a")]) == 0
    assert "turbulence" not in capsys.readouterr().err            # severity and wind speed both act at 400-500 m
    status = cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "2900:3000:2", *grid,
                       "--out", str(tmp_path / "b")])
    assert "it has no intensity at 2900, 3000 m, every altitude the grid's cells are flown at" in \
        one_line(capsys, status)
    assert cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "100:200:2", *grid,
                     "--out", str(tmp_path / "c")]) == 0
    assert "at the grid's edges: at 100 m, below 1000 ft (305 m)" in capsys.readouterr().err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_stdout_that_cannot_be_written_is_named(tmp_path):
    """>/dev/full: exit 3 with 'acrc-jsb: error: acrc-jsb: No space left on device' for list, trim and
    run alike, naming no stream; a closed stdout was a warning for run."""
    import subprocess
    import sys

    (tmp_path / "s.toml").write_text(BARE + '[controllers]\nrun = ["baseline"]\n')

    def launched(*args):
        with open("/dev/full", "w") as full:
            return subprocess.run([sys.executable, "-m", "acrc_jsb.launch", *args], cwd=tmp_path, stdout=full,
                                  stderr=subprocess.PIPE, text=True, timeout=120)
    p = launched("list")
    assert p.returncode == 3 and p.stderr.strip().splitlines() == [
        "acrc-jsb: error: stdout: cannot be written (No space left on device), and what this command gives is what "
        "it prints; give it a file on a device with room, a pipe or /dev/null"]
    p = launched("run", "--scenario", "s.toml", "--no-plots", "--out", "o")
    assert p.returncode == 0, p.stderr
    assert "acrc-jsb: warning: stdout: cannot be written (No space left on device): what this command prints is " \
           "lost; its outputs are still written" in p.stderr
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["complete"] is True


def test_an_empty_file_at_the_locks_name_is_in_the_way_and_kept(tmp_path, capsys):
    """An empty .o.lock of the user's was taken without a word and removed at the end; the lock
    file this tool makes holds its process id from the moment it exists."""
    from acrc_jsb.outputs import results

    lock = tmp_path / ".o.lock"
    lock.write_text("")
    with pytest.raises(results.OutputError, match=r"is in the way of the folder's lock"):
        results.take_lock(lock, tmp_path / "o")
    assert lock.is_file() and lock.read_text() == ""
    lock.unlink()
    results.take_lock(lock, tmp_path / "o")
    assert lock.read_text() == f"{os.getpid()}\n" and "took over" not in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [".o.lock"]      # no temporary file left beside it
    results.release_lock(lock)
    dead = tmp_path / f".o.{results.TMP_TAG}-4000000-lock"                # one a process died making
    dead.write_text("4000000\n")
    assert results.clean_dead(tmp_path / "o") == [dead] and not dead.exists()


@pytest.mark.skipif(__import__("importlib").util.find_spec("numba") is None, reason="numba not installed")
def test_a_numba_variable_numba_does_not_read_is_warned_about(monkeypatch, capsys):
    """NUMBA_DISABLE_JITT=1 compiled as usual, without a word."""
    monkeypatch.setenv("NUMBA_DISABLE_JITT", "1")
    monkeypatch.setenv("NUMBA_CACHE_DIR", os.environ.get("NUMBA_CACHE_DIR", "/tmp"))    # one numba reads
    assert cli.main(["list"]) == 0
    err = capsys.readouterr().err
    assert "environment: NUMBA_DISABLE_JITT is not a variable numba reads, so it changes nothing; did you mean " \
           "'NUMBA_DISABLE_JIT'?" in err and "NUMBA_CACHE_DIR" not in err


def test_a_model_file_jsbsim_crashes_on_is_one_line_not_a_segmentation_fault(tmp_path):
    """A propeller's <diameter unit="XX">: exit 139 with nothing said (JSBSim 1.3 crashes inside its
    load); an engine's unit="KW": its one line, then a crash as the failed model was torn down."""
    import subprocess
    import sys

    ac = tmp_path / "ac"
    shutil.copytree(airframe.REPO_AIRCRAFT, ac)
    engines = ac / "bwb_uav" / "Engines"
    prop = engines / "bwb_uav_prop.xml"
    prop.write_text(prop.read_text().replace('<diameter unit="IN">', '<diameter unit="XX">'))
    trim = [sys.executable, "-m", "acrc_jsb.launch", "trim", "--altitude-m", "200", "--speed-kmh", "120",
            "--aircraft-dir", str(ac)]
    p = subprocess.run(trim, capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and p.stderr.strip().splitlines() == [
        f"acrc-jsb: error: {ac / 'bwb_uav' / 'bwb_uav.xml'}: JSBSim crashes loading it (SIGSEGV): one of its files "
        "(this XML, an engine, a propeller, a system) holds something JSBSim cannot read, such as a unit it does not know "
        '(unit="XX") or a value that is no number; correct it']
    shutil.copy(airframe.REPO_AIRCRAFT / "bwb_uav" / "Engines" / "bwb_uav_prop.xml", prop)
    engine = engines / "bwb_uav_engine.xml"
    engine.write_text(engine.read_text().replace('unit="WATTS"> 13970.0', 'unit="KW"> 13.97'))
    p = subprocess.run(trim, capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and 'unit: "KW" does not exist' in p.stderr


def test_a_network_whose_hidden_layer_never_sees_the_inputs_is_refused(tmp_path, capsys):
    """gamma_v = 0 and v_init_std = 0: V stays 0, and inputs, intervals, activations and the input
    filter flew byte-identically."""
    text = BARE + '[controllers]\nrun = ["nn"]\n[controllers.nn]\ngamma_v = 0.0\nv_init_std = 0.0\n'
    assert "controllers.nn.gamma_v = 0.0: with v_init_std = 0 too, V starts at zero and stays there" in \
        one_line(capsys, _run_text(tmp_path, text))


def test_a_default_alpha_protection_that_excludes_the_trim_names_the_profiles_envelope(tmp_path, capsys):
    """It named the scenario's controllers.acrc.alpha_protection_deg, which the scenario never wrote."""
    ac = _users_uav(tmp_path, lambda t: t.replace("alpha_deg = [-15.0, 20.0]", "alpha_deg = [3.1266, 20.0]"))
    line = one_line(capsys, _run_text(tmp_path, BARE, "--aircraft-dir", ac, "--controllers", "baseline,acrc"))
    assert "profile.toml: envelope.alpha_deg = [3.1266, 20]: the default alpha protection of acrc" in line
    assert "controllers.acrc" not in line


def test_a_sweep_cell_that_trims_outside_the_envelopes_alpha_is_untrimmable_and_trim_says_so(tmp_path, capsys):
    """Every such cell was 'diverged at t = 0.00 s', exit 0 without a word; trim printed the alpha alone."""
    ac = _users_uav(tmp_path, lambda t: t.replace("alpha_deg = [-15.0, 20.0]", "alpha_deg = [-15.0, 5.0]"))
    (tmp_path / "s.toml").write_text('duration_s = 2.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n'
                                     '[controllers]\nrun = ["baseline"]\n')
    assert cli.main(["sweep", "--scenario", str(tmp_path / "s.toml"), "--altitude-m", "1000:1000:1", "--speed-kmh",
                     "95:120:2", "--aircraft-dir", ac, "--workers", "0", "--out", str(tmp_path / "sw")]) == 0
    recs = {r["speed_kmh"]: r for r in map(json.loads, (tmp_path / "sw" / "cells.jsonl").read_text().splitlines())}
    assert recs[95.0]["status"] == "untrimmable" and "trims at alpha 7.0" in recs[95.0]["reason"]
    assert recs[120.0]["status"] == "ok"
    capsys.readouterr()
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "1000", "--speed-kmh", "95"]) == 0
    assert "note: alpha 7.0" in capsys.readouterr().out


def test_a_suite_that_shifts_a_noise_seed_past_its_range_is_refused(tmp_path, capsys):
    (tmp_path / "n.toml").write_text(BARE.replace("duration_s = 2.0", "duration_s = 3.0") +
                                     "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n"
                                     "[disturbances.sensor_noise]\nseed = 2147483647\naltitude_m = 0.3\n")
    (tmp_path / "g.toml").write_text('seeds = [5]\n[[scenarios]]\nscenario = "n.toml"\n')
    status = cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "acrc", "--workers", "0",
                       "--out", str(tmp_path / "ev")])
    assert "disturbances.sensor_noise.seed = 2147483647 is shifted to 2147483652 in the turbulent variant" in \
        one_line(capsys, status)


def test_an_empty_table_in_a_profile_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path, lambda t: t.replace("[engine]", "[engine]\nset = {}"))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    assert "profile.toml: engine.set = {}: sets nothing, so it changes nothing" in one_line(capsys, status)


# --- pass 29 -------------------------------------------------------------------------------------


@pytest.mark.parametrize("element,text,message", [
    ("acrc", "sigma = 70.0", "controllers.acrc.sigma = 70.0: with the learning rate gamma = 3 and the control step "
                             "1/control_hz = 0.01 s, the leakage's step dt*gamma*sigma is 2.1, 1 or more"),
    ("nn", "sigma = 40.0", "controllers.nn.sigma = 40.0: with the learning rate gamma_w = 3 and the control step "
                           "1/control_hz = 0.01 s, the leakage's step dt*gamma_w*sigma is 1.2"),
])
def test_a_leakage_that_the_step_would_turn_into_growth_is_refused(element, text, message, tmp_path, capsys):
    """sigma = 70 (in its range, 0-100) with gamma 3 at 100 Hz: each explicit step multiplied the
    parameters by 1 - 2.1, their norm reached 3e30 in 10 s, the increment chattered at its bound,
    and the flight was "ok"; at sigma = 100 the norm was inf and numpy's overflow warning leaked."""
    body = BARE + f'[controllers]\nrun = ["{element}"]\n[controllers.{element}]\n{text}\n'
    assert message in one_line(capsys, _run_text(tmp_path, body))


def test_a_leakage_below_one_step_is_flown(tmp_path, capsys):
    text = BARE + '[controllers]\nrun = ["acrc"]\n[controllers.acrc]\nsigma = 30.0\n'
    assert _run_text(tmp_path, text) == 0
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]["acrc"]["status"] == "ok"


def test_a_built_in_element_whose_parameters_overflow_ends_diverged_not_ok(tmp_path, monkeypatch, capsys):
    """The increment is held at its authority bound whatever the parameters do, so a flight whose
    adapted parameters are inf flew on "ok" (its norm null in metrics.json)."""
    from acrc_jsb.studies import runner

    made = runner.make_retrofit

    def huge_start(controller, *a, **k):
        retrofit = made(controller, *a, **k)
        if retrofit is not None:
            retrofit.element.record[0].theta[:] = 1e200       # the first update overflows
        return retrofit

    monkeypatch.setattr(runner, "make_retrofit", huge_start)
    text = BARE + '[controllers]\nrun = ["acrc"]\n'
    assert _run_text(tmp_path, text) == 0
    out = capsys.readouterr()
    assert "RuntimeWarning" not in out.err
    acrc = json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]["acrc"]
    assert acrc["status"] == "diverged"
    assert acrc["reason"].startswith("the element's adapted parameters are no longer finite at t = 0.00 s")


@pytest.mark.parametrize("table", ["[controllers.acrc]\norder = 4\n", "[controllers.nn]\nhidden = 4\n"])
def test_a_built_in_elements_table_that_is_not_flown_is_warned_about(table, tmp_path, capsys):
    """Checked as if flown (it acts with --controllers acrc), but it changed nothing, without a word."""
    assert _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n' + table) == 0
    name = table[len("[controllers."):table.index("]")]
    assert f"s.toml: controllers.{name}: {name} is not flown here (controllers.run = ['baseline']), so its " \
           "settings change nothing in this run" in capsys.readouterr().err


def test_a_profiles_chebyshev_interval_no_flown_controller_uses_is_warned_about(tmp_path, capsys):
    """[retrofit.acrc] and [retrofit.nn] give their own intervals: an edited chebyshev.q_radps flew
    byte-identically, without a word."""
    ac = _users_uav(tmp_path, lambda t: t.replace("q_radps = [-0.6, 0.6]", "q_radps = [-0.3, 0.3]"))
    assert _run_text(tmp_path, BARE, "--aircraft-dir", ac, "--controllers", "acrc,nn") == 0
    err = capsys.readouterr().err
    assert "profile.toml: chebyshev.q_radps = [-0.3, 0.3]: no controller flown here uses it (acrc flies [-0.6, 0.6] " \
           "from its own intervals; nn flies [-0.6, 0.6] from its own intervals)" in err
    assert "chebyshev.vt_mps" not in err          # the same as the elements' own: nothing to say
    assert _run_text(tmp_path, BARE, "--controllers", "acrc,nn", "--force") == 0
    assert "chebyshev" not in capsys.readouterr().err     # the shipped profile: its intervals are the elements'


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("spin_up_throttle = 0.3", "spin_up_throttle = 0.0"),
     "profile.toml: engine.spin_up_throttle = 0.0: allowed above 0 up to 1"),
    (lambda t: t.replace("[engine]", '[engine]\nset = {"fcs/mixture-cmd-norm" = nan}'),
     "profile.toml: engine.set.'fcs/mixture-cmd-norm' = nan: must be finite"),
])
def test_a_profiles_error_names_the_profile_not_a_command_line_that_never_named_the_aircraft(edit, message, tmp_path,
                                                                                              capsys):
    """It read "the command line: aircraft = 'bwb_uav': ...profile.toml: ..." with no --aircraft
    given; and nan, a TOML number, was "must be a number"."""
    line = one_line(capsys, _run_text(tmp_path, BARE, "--aircraft-dir", _users_uav(tmp_path, edit)))
    assert message in line and "the command line" not in line and "aircraft = " not in line


def test_a_design_point_that_does_not_trim_is_named_as_the_design_point(tmp_path, capsys):
    """A stock model flown from 200 m, 120 km/h failed on 'trim at altitude_m = 1000, airspeed_kmh =
    180', the default profile's design point, which nothing said."""
    line = one_line(capsys, _run_text(tmp_path, 'duration_s = 2.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n',
                                      "--aircraft", "737"))
    assert ": design_point (where the baseline and the linear model are designed): " in line
    assert "trim at altitude_m = 1000, airspeed_kmh = 180" in line


@pytest.mark.parametrize("variable", ["NUMBA_CACHE_DIR", "ACRC_JSB_CACHE_DIR"])
def test_a_cache_folder_that_cannot_be_written_names_the_variable_that_chose_it(variable, tmp_path, monkeypatch,
                                                                                 capsys):
    """With ACRC_JSB_CACHE_DIR writable and NUMBA_CACHE_DIR not, the advice was to set
    ACRC_JSB_CACHE_DIR, which NUMBA_CACHE_DIR overrides: following it changed nothing."""
    from acrc_jsb.control import jit

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("ACRC_JSB_CACHE_DIR", str(tmp_path / "fine"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv(variable, str(blocker / "x"))
    assert jit._writable_cache() is None
    err = capsys.readouterr().err
    assert f"(from {variable}): the compile cache cannot be written" in err
    assert f"(set {variable} to a folder you can write" in err
    assert ("or unset it" in err) == (variable == "NUMBA_CACHE_DIR")


@pytest.mark.parametrize("flag", ["--resume", "--force"])
def test_a_studys_marker_that_is_a_link_is_named_as_a_link(flag, tmp_path, capsys):
    """The reason given was "it cannot be read", of a marker that could be read."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    target = tmp_path / "elsewhere"
    marker = (out / ".acrc-jsb").read_bytes()
    target.write_bytes(marker)
    (out / ".acrc-jsb").unlink()
    (out / ".acrc-jsb").symlink_to(target)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and not p.is_symlink()}
    capsys.readouterr()
    line = one_line(capsys, _sweep(tmp_path, out, flag))
    assert f".acrc-jsb: {flag}: is a symbolic link, not the marker file this tool writes" in line
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and not p.is_symlink()} == before
    assert (out / ".acrc-jsb").is_symlink() and target.read_bytes() == marker


def test_a_runs_marker_that_is_a_link_is_not_replaced_by_force(tmp_path, capsys):
    """run --force took a folder whose marker was a link to an intact copy for its own."""
    text = BARE + '[controllers]\nrun = ["baseline"]\n'
    assert _run_text(tmp_path, text) == 0
    out = tmp_path / "o"
    target = tmp_path / "elsewhere"
    target.write_bytes((out / ".acrc-jsb").read_bytes())
    (out / ".acrc-jsb").unlink()
    (out / ".acrc-jsb").symlink_to(target)
    before = sorted(p.name for p in out.iterdir())
    capsys.readouterr()
    line = one_line(capsys, _run_text(tmp_path, text, "--force"))
    assert "its .acrc-jsb is a symbolic link, not the marker file this tool writes, so the folder is not replaced" in line
    assert sorted(p.name for p in out.iterdir()) == before and (out / ".acrc-jsb").is_symlink()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["--help"], ["run", "--help"]])
def test_help_to_a_stdout_that_fails_or_is_closed_is_named(args, tmp_path):
    """--help >/dev/full and >&- exited 0 and said nothing: argparse swallows the failed write."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "acrc_jsb.launch", *args]
    with open("/dev/full", "w") as full:
        p = subprocess.run(cmd, cwd=tmp_path, stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert p.returncode == 3 and p.stderr.strip().splitlines() == [
        "acrc-jsb: error: stdout: cannot be written (No space left on device), and what --help gives is what it "
        "prints; give it a file on a device with room, a pipe or /dev/null"]
    p = subprocess.run(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=120,
                       pass_fds=(), preexec_fn=lambda: os.close(1))
    assert p.returncode == 2 and p.stderr.strip().splitlines() == [
        "acrc-jsb: error: stdout is closed (acrc-jsb --help >&-), and what --help gives is what it prints; give it a "
        "file, a pipe or /dev/null"]
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.startswith("usage: acrc-jsb") and not p.stderr


@pytest.mark.parametrize("value", [1e308, 1e10])
def test_a_sweeps_record_with_an_absurd_metric_is_flown_again_on_resume(value, tmp_path, capsys):
    """1e308 m was kept: worst.md listed a 309-digit RMS and the heat maps' overflow warnings filled stderr."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    rec = out / "cells.jsonl"
    lines = rec.read_text().splitlines()
    first = json.loads(lines[0])
    first["altitude_error_rms_m"] = value
    rec.write_text("\n".join([json.dumps(first), *lines[1:]]) + "\n")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    err = capsys.readouterr().err
    assert "1 line(s) dropped" in err and "RuntimeWarning" not in err
    again = [json.loads(x) for x in rec.read_text().splitlines()]
    assert len(again) == len(lines) and all(r["altitude_error_rms_m"] < 1e3 for r in again)


def test_an_element_that_calls_os_exit_fails_alone_and_the_run_keeps_the_others(tmp_path, monkeypatch):
    """os._exit(0) in mid-flight ended the run with status 0, no folder and the baseline's flight lost."""
    import os as os_module

    real = os_module._exit
    _plugin(tmp_path, monkeypatch, "exits", "import os\n" + PLAIN +
            "    calls = 0\n    def evaluate(self, x):\n        self.calls += 1\n"
            "        if self.calls == 50: os._exit(0)\n        return self.u\n")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,exits:E") == 0
    assert os_module._exit is real                       # put back after the flight
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["complete"] is True and doc["controllers"]["baseline"]["status"] == "ok"
    got = doc["controllers"]["exits:E"]
    assert got["status"] == "failed" and "the element called os._exit(0), which would end the process" in got["reason"]


def test_a_module_that_calls_os_exit_as_it_is_imported_is_bad_input(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "exits_at_import", "import os\nos._exit(0)\n")
    line = one_line(capsys, _run_text(tmp_path, BARE, "--controllers", "exits_at_import:E"))
    assert "cannot import module 'exits_at_import'" in line and "called os._exit(0)" in line


def test_a_task_that_kills_its_workers_is_not_called_a_lost_cluster(tmp_path):
    """KilledWorker (one task ended every worker that ran it) was 'the Dask cluster was lost'."""
    from distributed.scheduler import KilledWorker

    err = tasks._lost(tmp_path / "tasks.jsonl", KilledWorker("fly-case2-evil", None, 3))
    assert "one task (fly-case2-evil) ended every worker process that ran it (Dask's KilledWorker)" in str(err)
    assert "the cluster itself was not lost" in str(err)


# --- pass 30 -------------------------------------------------------------------------------------


def test_a_stock_model_the_automatic_design_cannot_close_is_one_line():
    """Camel (offered by list --all) ended in a ValueError traceback, exit 1, in run, design and margins."""
    from acrc_jsb.studies import runner, scenario

    sc = scenario.from_document({"aircraft": "Camel", "duration_s": 2.0, "initial": {
        "altitude_above_design_m": 0.0, "speed_factor_of_design": 1.0}, "controllers": {"run": ["baseline"]}}, "c.toml")
    dp = runner.design_point(sc)
    with pytest.raises(airframe.AircraftError, match=r"baseline.design = 'auto': no stable baseline found by the "
                                                     r"automatic design .*, for Camel at its design point"):
        runner.baseline_gains(sc, dp)


def test_a_dead_zone_the_matched_error_never_leaves_is_warned_about(tmp_path, capsys):
    """deadzone = 10 (300 deg of elevator) was flown "ok", byte-identical to the baseline, without a word."""
    text = BARE + '[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n[controllers]\nrun = ["baseline", "acrc"]\n' \
                  '[controllers.acrc]\ndeadzone = 10.0\n'
    assert _run_text(tmp_path, text) == 0
    err = capsys.readouterr().err
    assert "s.toml: controllers.acrc.deadzone = 10: the matched error's norm stayed below it for the whole flight" in err
    assert _run_text(tmp_path, text.replace("deadzone = 10.0", "deadzone = 1e-7"), "--force") == 0
    assert "deadzone" not in capsys.readouterr().err


def test_a_profiles_intervals_follow_their_inputs_when_a_scenario_reorders_them(tmp_path):
    """inputs = ["q", "Vt"] dropped the profile's [retrofit.acrc] intervals unseen: the edited
    profile flew byte-identically to the stock one."""
    from acrc_jsb.studies import scenario

    ac = _users_uav(tmp_path, lambda t: t.replace("intervals = [[20.0, 45.0], [-0.6, 0.6]]",
                                                  "intervals = [[25.0, 40.0], [-0.3, 0.3]]", 1))
    sc = scenario.from_document({"duration_s": 2.0, "initial": {"altitude_above_design_m": 0.0,
                                                                "speed_factor_of_design": 1.0},
                                 "controllers": {"run": ["acrc"], "acrc": {"inputs": ["q", "Vt"]}}},
                                "s.toml", aircraft_dir=ac)
    assert sc.settings["acrc"]["intervals"] == [[-0.3, 0.3], [25.0, 40.0]]
    sc = scenario.from_document({"duration_s": 2.0, "initial": {"altitude_above_design_m": 0.0,
                                                                "speed_factor_of_design": 1.0},
                                 "controllers": {"run": ["acrc"], "acrc": {"inputs": ["q", "alpha"],
                                                                           "gamma": [3.0, 3.0]}}},
                                "s.toml", aircraft_dir=ac)
    assert sc.settings["acrc"]["intervals"][0] == [-0.3, 0.3]          # q keeps the profile's; alpha its default
    assert sc.settings["acrc"]["intervals"][1] == pytest.approx([math.radians(-15.0), math.radians(20.0)])


def test_a_profiles_baseline_gains_error_names_the_profile_alone(tmp_path, capsys):
    line = one_line(capsys, _run_text(tmp_path, BARE, "--aircraft-dir", _users_uav(
        tmp_path, lambda t: t + "\n[baseline.gains]\nk_thetaa = 3.0\n")))
    assert "profile.toml: baseline.gains.k_thetaa = 3.0: unknown key" in line
    assert "the command line" not in line and "aircraft = " not in line


def test_a_profile_default_that_a_scenarios_channels_set_aside_is_not_the_scenarios_error(tmp_path, capsys):
    """The profile's authority_throttle, with the scenario adapting the elevator alone, was refused
    as 's.toml: controllers.acrc.authority_throttle', which the scenario never wrote."""
    ac = _users_uav(tmp_path, lambda t: t.replace("gamma = [3.0, 3.0]", 'gamma = [3.0, 3.0]\nchannels = ["elevator", '
                                                  '"throttle"]\nauthority_throttle = 0.5', 1))
    text = BARE + '[controllers]\nrun = ["acrc"]\n[controllers.acrc]\nchannels = ["elevator"]\n'
    assert _run_text(tmp_path, text, "--aircraft-dir", ac) == 0
    capsys.readouterr()
    line = one_line(capsys, _run_text(tmp_path, text + "authority_throttle = 0.5\n", "--aircraft-dir", ac, "--force"))
    assert "s.toml: controllers.acrc.authority_throttle = 0.5: sets the throttle channel" in line   # its own: refused


def test_an_event_between_steps_near_the_end_suggests_only_allowed_times(tmp_path, capsys):
    """9.995 s of a 10 s flight suggested '9.99 or 10', both then refused as too late."""
    text = BARE.replace("duration_s = 2.0", "duration_s = 10.0") + \
        '[[faults]]\ntime_s = 9.995\nkind = "engine_power"\nfactor = 0.5\n'
    line = one_line(capsys, _run_text(tmp_path, text))
    assert line.endswith("where the controllers see it: 9.98, the latest an event may have (two control steps before "
                         "duration_s)")
    line = one_line(capsys, _run_text(tmp_path, text.replace("9.995", "5.005")))
    assert line.endswith("where the controllers see it: 5 or 5.01")


def test_a_set_value_the_leakage_check_refuses_is_named_once(tmp_path, capsys):
    (tmp_path / "n.toml").write_text(BARE)
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    line = one_line(capsys, cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "acrc",
                                      "--set", "acrc.sigma=40", "--workers", "0", "--out", str(tmp_path / "ev")]))
    assert line.count("--set (over ") == 1 and "controllers.acrc.sigma = 40.0: with the learning rate" in line


def test_a_resumed_margin_record_the_search_could_never_write_is_dropped():
    """5e5 for a gain searched up to 100, 500 for a delay searched up to 0.5 s, a gain margin of 0, and
    a margin beside "baseline_did_not_complete" were kept and printed as results."""
    from acrc_jsb.studies import margins

    gain = {"key": "k", "scenario": "s", "variant": "calm", "seed": 0, "controller": "acrc", "status": "ok",
            "margin": "gain", "margin_value": 2.5, "bounded": False, "flights": 7, "wall_s": 1.0,
            "reason": "q RMS 3x the baseline's"}
    delay = {**gain, "margin": "delay", "margin_value": 0.12}
    assert margins.valid_record(gain) and margins.valid_record(delay)
    assert margins.valid_record({**gain, "margin_value": margins.GAIN_MAX, "bounded": True, "flights": 2,
                                 "reason": "stable up to 100"})
    for broken in ({**gain, "margin_value": 5e5}, {**gain, "margin_value": 0.0, "bounded": True},
                   {**delay, "margin_value": 500.0}, {**gain, "margin": "speed"}, {**gain, "flights": 0},
                   {**gain, "status": "baseline_did_not_complete", "reason": "stable up to 100"},
                   {**gain, "status": "failed", "reason": "x", "bounded": True, "margin_value": None, "flights": None}):
        assert not margins.valid_record(broken), broken


def test_a_record_whose_null_task_value_was_edited_is_not_its_tasks():
    """A tuning flight (check null) edited into a margin check ("gain", "unstable") was kept on
    --resume and made its candidate infeasible."""
    task = {"key": "k", "scenario": "s", "variant": "calm", "seed": 0, "candidate": "c", "check": None}
    assert tasks._matches({**task, "status": "ok"}, task)
    assert not tasks._matches({**task, "check": "gain", "status": "unstable"}, task)
    assert not tasks._matches({**task, "check": "foo"}, task)


def test_a_run_leaves_no_matplotlib_folder_when_its_cache_cannot_be_written(tmp_path):
    """With XDG_CACHE_HOME a file, every run left a /tmp/matplotlib-* (its exit function, which
    removes it, is skipped by os._exit), and matplotlib added two lines of its own to stderr."""
    import subprocess
    import sys

    (tmp_path / "s.toml").write_text(BARE + '[controllers]\nrun = ["baseline"]\n')
    (tmp_path / "cachefile").write_text("")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cachefile"), "TMPDIR": str(scratch),
           "ACRC_JSB_CACHE_DIR": str(tmp_path / "cachefile")}
    env.pop("MPLCONFIGDIR", None)
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "run", "--scenario", "s.toml", "--out", "o"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr
    assert list((tmp_path / "o").glob("*.png"))                     # the figures were drawn
    assert list(scratch.iterdir()) == [] and "Matplotlib" not in p.stderr and "mkdir -p" not in p.stderr


def test_an_evaluation_without_plots_draws_no_suite_figure_and_keeps_none_of_an_earlier(tmp_path):
    """reproduce --no-plots drew the suite's suite.png all the same, without a word."""
    from acrc_jsb.studies import evaluation

    (tmp_path / "n.toml").write_text(BARE)
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    out = tmp_path / "ev"
    evaluation.run(str(tmp_path / "g.toml"), out, controllers=("baseline", "acrc"), workers=0, progress=False)
    assert (out / "suite.png").is_file()
    evaluation.run(str(tmp_path / "g.toml"), out, controllers=("baseline", "acrc"), workers=0, progress=False,
                   force=True, plots=False)
    assert (out / "summary.md").is_file() and not (out / "suite.png").exists()


# --- pass 31 -------------------------------------------------------------------------------------


@pytest.mark.parametrize("body", [
    PLAIN + "    def evaluate(self, x): return self.u\n    @classmethod\n    def check_settings(cls, source, prefix, settings, retrofit):\n"
            "        import os\n        os._exit(0)\n",
    PLAIN.replace("class E(AdaptiveElement):\n", "class E(AdaptiveElement):\n    ACTS_ONLY_IF = {'gain': "
                  "(lambda s: __import__('os')._exit(0), 'never')}\n") + "    def evaluate(self, x): return self.u\n",
])
def test_an_os_exit_in_an_elements_own_checks_is_bad_input(body, tmp_path, monkeypatch, capsys):
    """os._exit(0) in check_settings or an ACTS_ONLY_IF function ended the program, status 0, silent."""
    _plugin(tmp_path, monkeypatch, "checks_exit", body)
    text = BARE + '[controllers]\nrun = ["baseline", "checks_exit:E"]\n[controllers."checks_exit:E"]\ngain = 2.0\n'
    line = one_line(capsys, _run_text(tmp_path, text))
    assert "called os._exit(0), which would end the process there" in line


@pytest.mark.parametrize("field,text", [
    ("commands[0].time_s", "[[commands]]\ntime_s = 9.6\naltitude_change_m = 5.0\n"),
    ("duration_s", ""),
])
def test_the_step_times_an_error_suggests_are_taken_when_given_back(field, text, tmp_path, capsys):
    """At 7 Hz it suggested 9.57143, itself refused with the same line."""
    import re

    doc = ("duration_s = 10.05\n" if field == "duration_s" else "duration_s = 10.0\n") + \
        "[rates]\nsim_hz = 105\ncontrol_hz = 7\n[initial]\naltitude_above_design_m = 0.0\n" \
        "speed_factor_of_design = 1.0\n" + text
    line = one_line(capsys, _run_text(tmp_path, doc))
    suggested = re.search(r": ([0-9.]+) or ([0-9.]+)$", line).groups()
    value = "9.6" if field != "duration_s" else "10.05"
    for s in suggested:
        again = doc.replace(f"= {value}\n", f"= {s}\n", 1) if field != "duration_s" else \
            doc.replace("duration_s = 10.05", f"duration_s = {s}")
        assert _run_text(tmp_path, again, "--force") == 0, (s, capsys.readouterr().err)


def test_a_warning_after_a_flight_names_a_set_value_as_the_sets(tmp_path, capsys):
    (tmp_path / "n.toml").write_text(BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n")
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    assert cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline,acrc", "--set",
                     "acrc.deadzone=10", "--workers", "0", "--out", str(tmp_path / "ev")]) in (0, 1)
    err = capsys.readouterr().err
    assert "--set (over " in err and "controllers.acrc.deadzone = 10: the matched error's norm stayed below it" in err


def test_a_tanks_contents_in_engine_set_is_taken_though_the_spin_up_burns_some(tmp_path, capsys):
    """'the model recomputes it as it flies (0.997504 after the trim)': it had burnt 2.5 mg of 1 lb."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"propulsion/tank/contents-lbs" = 1.0\n')
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


def test_an_engine_setting_the_model_already_holds_is_refused(tmp_path, capsys):
    """The XML's own payload weight in engine.set flew byte-identically, without a word."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"inertia/pointmass-weight-lbs[0]" = 6.614\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'inertia/pointmass-weight-lbs[0]' = 6.614: bwb_uav.xml holds 6.614 there as it loads" in line


def test_a_study_warns_of_a_scenarios_table_for_an_element_it_does_not_fly(tmp_path, capsys):
    (tmp_path / "n.toml").write_text(BARE + "[controllers.nn]\nk_obs = 2.0\n")
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    assert cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline,acrc",
                     "--workers", "0", "--out", str(tmp_path / "ev")]) in (0, 1)
    assert "controllers.nn (k_obs): nn is not flown in this study (controllers baseline, acrc), so its settings " \
           "change nothing here" in capsys.readouterr().err


def test_an_element_that_changes_the_signal_handlers_is_named(tmp_path, monkeypatch, capsys):
    """They were put back, without the warning the umask and the working folder get."""
    _plugin(tmp_path, monkeypatch, "sig_ign", "import signal\n" + PLAIN +
            "    def __init__(self, settings, retrofit):\n        super().__init__(settings, retrofit)\n"
            "        signal.signal(signal.SIGTERM, signal.SIG_IGN)\n    def evaluate(self, x): return self.u\n")
    before = signal.getsignal(signal.SIGTERM)
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,sig_ign:E") == 0
    assert "changed the handler of SIGTERM; put back" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) == before


@pytest.mark.parametrize("description", ["a\tb", "caf\u00e9 \u202e rtl", "left\u200eright"])
def test_a_description_with_a_tab_or_a_direction_mark_is_refused(description, tmp_path, capsys):
    """Its rule said 'no control characters'; a tab and an override reached report.html."""
    text = f"description = {json.dumps(description)}\n" + BARE
    assert "description = " in one_line(capsys, _run_text(tmp_path, text))


def test_a_flight_record_that_contradicts_its_own_metrics_is_dropped():
    """An RMS above the largest error of the same signal was kept and changed the summaries."""
    rec = {"status": "ok", "altitude_error_rms_m": 1.0, "altitude_error_max_abs_m": 2.0,
           "altitude_error_final_abs_m": 0.1, "airspeed_error_rms_kmh": 0.5, "airspeed_max_dev_kmh": 1.0}
    keys = tuple(k for k in rec if k != "status")
    assert tasks.finite_or_none(rec, keys)
    assert tasks.finite_or_none({**rec, "altitude_error_rms_m": 2.0}, keys)          # a constant error: equal
    for broken in ({**rec, "altitude_error_rms_m": 7.0}, {**rec, "altitude_error_final_abs_m": 2.5},
                   {**rec, "airspeed_error_rms_kmh": 3.0}):
        assert not tasks.finite_or_none(broken, keys), broken


def test_a_margin_record_whose_value_its_reason_or_flight_count_contradicts_is_dropped():
    from acrc_jsb.studies import margins

    top = {"key": "k", "scenario": "s", "variant": "calm", "seed": 0, "controller": "acrc", "status": "ok",
           "margin": "gain", "margin_value": 100.0, "bounded": True, "flights": 2, "reason": "stable up to 100",
           "wall_s": 0.2}
    nominal = {**top, "margin_value": 1.0, "bounded": False, "flights": 1, "reason": "unstable at the nominal "
               "setting: q grew"}
    found = {**top, "margin_value": 7.5, "bounded": False, "flights": 8, "reason": "q RMS 3x the baseline's"}
    assert all(margins.valid_record(r) for r in (top, nominal, found))
    for broken in ({**top, "margin_value": 50.0}, {**top, "reason": "stable up to 7"}, {**top, "flights": 3},
                   {**found, "flights": 100000000}, {**nominal, "flights": 4}, {**found, "reason": "stable up to 7.5"}):
        assert not margins.valid_record(broken), broken


def test_the_study_csvs_keep_one_column_order_whatever_the_records_order(tmp_path):
    """A re-flown record appended first-seen keys in another order: margins.csv's header came alphabetical."""
    a = {"key": "k1", "scenario": "s", "status": "ok", "wall_s": 1.0}
    b = dict(sorted({"key": "k2", "scenario": "s", "status": "ok", "wall_s": 2.0}.items()))
    order = ("key", "scenario", "status", "wall_s")
    assert list(tasks.frame([b, a], ("key", "scenario", "status", "wall_s")).columns) == list(order)
    assert list(tasks.frame([a, {**b, "extra": 1}], order).columns) == [*order, "extra"]


def test_a_tuning_check_record_holding_a_flights_metric_is_not_kept(tmp_path, capsys):
    """A margin check record given "altitude_error_rms_m" (a check writes none) was kept silently."""
    (tmp_path / "s.toml").write_text(BARE)
    (tmp_path / "t.toml").write_text('[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\npart = "tuning"\n')
    out = tmp_path / "tu"
    argv = ["tune", "--suite", str(tmp_path / "t.toml"), "--controllers", "acrc", "--workers", "0", "--out", str(out)]
    assert cli.main(argv) == 0
    lines = (out / "tasks.jsonl").read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if json.loads(ln).get("check"))
    edited = {**json.loads(lines[k]), "altitude_error_rms_m": 1.0}
    (out / "tasks.jsonl").write_text("\n".join([*lines[:k], json.dumps(edited), *lines[k + 1:]]) + "\n")
    capsys.readouterr()
    assert cli.main([*argv, "--resume"]) == 0
    assert "1 line(s) dropped" in capsys.readouterr().err


def test_an_unwritable_mplconfigdir_is_said_and_leaves_no_folder(tmp_path):
    import subprocess
    import sys

    (tmp_path / "s.toml").write_text(BARE + '[controllers]\nrun = ["baseline"]\n')
    (tmp_path / "afile").write_text("")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = {**os.environ, "MPLCONFIGDIR": str(tmp_path / "afile"), "TMPDIR": str(scratch)}
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "run", "--scenario", "s.toml", "--out", "o"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr
    assert "(from MPLCONFIGDIR): matplotlib's cache cannot be written there" in p.stderr
    assert "Matplotlib created" not in p.stderr and list(scratch.iterdir()) == []
    assert list((tmp_path / "o").glob("*.png"))


# --- pass 32 -------------------------------------------------------------------------------------


def test_an_element_that_forks_a_child_keeps_its_flight(tmp_path, monkeypatch, capsys):
    """multiprocessing's child ends with os._exit(0); the guard took it for the element's own, the
    child went on as a second run, and the parent's flight was lost (exit 3)."""
    _plugin(tmp_path, monkeypatch, "forks", PLAIN + "    def evaluate(self, x): return self.u\n"
            "    def __init__(self, settings, retrofit):\n        super().__init__(settings, retrofit)\n"
            "        import multiprocessing as mp\n"
            "        p = mp.get_context('fork').Process(target=len, args=([],))\n        p.start()\n        p.join()\n")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,forks:E") == 0
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["complete"] is True and doc["controllers"]["forks:E"]["status"] == "ok"


def test_an_element_that_changes_any_handler_or_starts_a_timer_has_them_put_back(tmp_path, monkeypatch, capsys):
    """SIGPIPE reset to its default (a run then killed by a reader that went away, nothing kept),
    SIGUSR1 and an interval timer were left as the plug-in set them, unsaid."""
    _plugin(tmp_path, monkeypatch, "handlers", "import signal\n" + PLAIN + "    def evaluate(self, x): return self.u\n"
            "    def __init__(self, settings, retrofit):\n        super().__init__(settings, retrofit)\n"
            "        signal.signal(signal.SIGPIPE, signal.SIG_DFL)\n        signal.signal(signal.SIGUSR1, signal.SIG_IGN)\n"
            "        signal.signal(signal.SIGALRM, lambda *a: None)\n        signal.setitimer(signal.ITIMER_REAL, 5.0, 5.0)\n")
    before = {s: signal.getsignal(s) for s in (signal.SIGPIPE, signal.SIGUSR1, signal.SIGALRM)}
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,handlers:E") == 0
    assert "changed the handlers of SIGUSR1, SIGPIPE, SIGALRM and the interval timer ITIMER_REAL (stopped); put back" in \
        capsys.readouterr().err
    assert {s: signal.getsignal(s) for s in before} == before and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_the_arabic_letter_mark_is_refused_in_a_description(tmp_path, capsys):
    assert "description = " in one_line(capsys, _run_text(tmp_path, 'description = "x\\u061cy"\n' + BARE))


def test_a_negative_quantity_of_matter_in_engine_set_is_refused(tmp_path, capsys):
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"propulsion/tank/contents-lbs" = -5.0\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'propulsion/tank/contents-lbs' = -5.0: is a quantity of matter" in line


def test_a_duration_that_is_the_scenarios_own_is_warned_about(tmp_path, capsys):
    assert _run_text(tmp_path, BARE, "--duration-s", "2") == 0
    assert "duration 2 s: is the scenario's own (its duration_s), so giving it changes nothing" in \
        capsys.readouterr().err


def test_an_empty_numba_cache_dir_is_taken_as_unset(tmp_path):
    """Numba read it as unset and cached beside the package's sources; the tool wrote its .ready in '.'."""
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": "", "ACRC_JSB_CACHE_DIR": str(tmp_path / "cache")}
    p = subprocess.run([sys.executable, "-c", "from acrc_jsb.control import jit; import os; "
                        "print(jit.CACHE, os.environ.get('NUMBA_CACHE_DIR'))"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stderr
    if p.stdout.split()[0] == "True":
        assert p.stdout.split()[1].startswith(str(tmp_path / "cache"))
    assert not list(tmp_path.glob("*.ready"))


def test_an_evaluation_record_with_a_second_pass_its_task_has_none_of_is_dropped():
    task = {"key": "k", "scenario": "s", "part": "held_out", "variant": "calm", "seed": 0, "controller": "acrc"}
    assert tasks._matches({**task, "status": "ok"}, task)
    assert not tasks._matches({**task, "status": "ok", "second_pass_over_first_pass": 1.0}, task)
    assert tasks._matches({**task, "second_pass_over_first_pass": 0.8}, {**task, "passes": [[0, 10], [20, 30]]})


def test_a_tuning_check_record_that_contradicts_itself_is_dropped():
    from acrc_jsb.studies import tuning

    ok = {"status": "ok", "reason": "", "check": "delay"}
    assert tuning.valid_check(ok) and tuning.valid_check({**ok, "status": "unstable", "reason": "limit cycle"})
    for broken in ({**ok, "reason": "x"}, {**ok, "wall_s": 0.1}, {**ok, "status": "unstable"}):
        assert not tuning.valid_check(broken), broken


def test_force_refuses_a_file_an_edited_marker_lists_under_a_name_no_run_writes(tmp_path, capsys):
    """A marker edited to list notes.txt: run --force removed the user's file."""
    text = BARE + '[controllers]\nrun = ["baseline"]\n'
    assert _run_text(tmp_path, text) == 0
    out = tmp_path / "o"
    marker = json.loads((out / ".acrc-jsb").read_text())
    marker["files"].append("notes.txt")
    (out / ".acrc-jsb").write_text(json.dumps(marker))
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    line = one_line(capsys, _run_text(tmp_path, text, "--force"))
    assert "the folder also holds 'notes.txt', which a run does not write" in line
    assert (out / "notes.txt").read_text() == "mine"


def test_a_study_warns_of_a_plugins_table_it_does_not_fly_naming_the_scenario(tmp_path, monkeypatch, capsys):
    _plugin(tmp_path, monkeypatch, "unflown", PLAIN + "    def evaluate(self, x): return self.u\n")
    (tmp_path / "n.toml").write_text(BARE + '[controllers]\nrun = ["baseline", "unflown:E"]\n'
                                            '[controllers."unflown:E"]\ngain = 2.0\n')
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    assert cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline,acrc",
                     "--workers", "0", "--out", str(tmp_path / "ev")]) in (0, 1)
    assert f'{tmp_path / "n.toml"}: controllers."unflown:E" (gain): unflown:E is not flown in this study' in \
        capsys.readouterr().err


# --- pass 33 -------------------------------------------------------------------------------------


@pytest.mark.parametrize("edit,where", [
    (lambda t: t.replace("[engine]", '[engine]\nset = { "propulsion/tank[-1]/contents-lbs" = 1.0 }'),
     "engine.set.'propulsion/tank[-1]/contents-lbs' = 1.0: JSBSim cannot read"),
    (lambda t: t + '\n[commands]\nelevator = "fcs/elev["\n',
     "commands.elevator = 'fcs/elev[': JSBSim cannot read"),
])
def test_a_property_name_jsbsim_cannot_parse_is_one_line(edit, where, tmp_path, capsys):
    """A RuntimeError traceback from JSBSim's hasNode, exit 1, in run, trim and design."""
    ac = _users_uav(tmp_path, edit)
    assert edit(airframe.REPO_AIRCRAFT.joinpath("bwb_uav", "profile.toml").read_text()) != \
        airframe.REPO_AIRCRAFT.joinpath("bwb_uav", "profile.toml").read_text()
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert where in line


def test_an_element_that_starts_a_cpu_timer_has_it_stopped(tmp_path, monkeypatch, capsys):
    """ITIMER_VIRTUAL and ITIMER_PROF went on after the flight; their signals' defaults then killed
    the run (exit 154, 155) with nothing kept."""
    _plugin(tmp_path, monkeypatch, "cpu_timer", "import signal\n" + PLAIN + "    def evaluate(self, x): return self.u\n"
            "    def __init__(self, settings, retrofit):\n        super().__init__(settings, retrofit)\n"
            "        signal.setitimer(signal.ITIMER_VIRTUAL, 30.0)\n        signal.setitimer(signal.ITIMER_PROF, 30.0)\n")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,cpu_timer:E") == 0
    assert "the interval timers ITIMER_VIRTUAL, ITIMER_PROF (stopped)" in capsys.readouterr().err
    assert signal.getitimer(signal.ITIMER_VIRTUAL) == (0.0, 0.0) and signal.getitimer(signal.ITIMER_PROF) == (0.0, 0.0)


def test_a_tank_filled_beyond_its_capacity_is_not_called_read_only(tmp_path, capsys):
    ac = _users_uav(tmp_path, lambda t: t.replace("[engine]", '[engine]\nset = { "propulsion/tank[0]/contents-lbs" = 5.0 }'))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "JSBSim keeps 'propulsion/tank[0]/contents-lbs' at 4.409" in line and "a tank's capacity" in line


def test_a_default_airspeed_protection_above_every_speed_names_the_profiles_envelope(tmp_path, capsys):
    # (9 km/h wide: narrower, the profile's Vt interval is refused first, as more than ten times the reach)
    ac = _users_uav(tmp_path, lambda t: t.replace("speed_kmh = [75.0, 160.0]", "speed_kmh = [116.0, 125.0]"))
    line = one_line(capsys, _run_text(tmp_path, BARE, "--aircraft-dir", ac, "--controllers", "baseline,acrc"))
    assert "profile.toml: envelope.speed_kmh = [116, 125]: the default airspeed protection of acrc" in line
    assert "s.toml" not in line


@pytest.mark.parametrize("ch", ["\\U000E0001", "\\uFFFF", "\\u200B", "\\uFEFF"])
def test_a_description_with_an_invisible_character_is_refused(ch, tmp_path, capsys):
    text = f'description = "a{ch}b"\n' + BARE
    assert "description = " in one_line(capsys, _run_text(tmp_path, text))


def test_sweep_force_removes_its_own_heat_maps_and_no_user_file(tmp_path, capsys):
    """heatmap_*.png removed a user's heatmap_holiday.png (and heat maps no sweep there wrote)."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    assert (out / "heatmap_rms_baseline.png").is_file()
    (out / "heatmap_holiday.png").write_text("mine")
    (out / "heatmap_rms_mine.png").write_text("mine too")
    assert _sweep(tmp_path, out, "--force") == 0
    assert (out / "heatmap_holiday.png").read_text() == "mine"
    assert (out / "heatmap_rms_mine.png").read_text() == "mine too"
    assert (out / "heatmap_rms_baseline.png").is_file()


def test_a_set_value_already_in_force_in_every_flight_is_warned_about(tmp_path, capsys):
    (tmp_path / "n.toml").write_text(BARE)
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    base = ["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline,nn", "--workers", "0"]
    assert cli.main([*base, "--set", "nn.seed=1", "--out", str(tmp_path / "a")]) in (0, 1)
    assert "--set nn.seed = 1: is the value in force in every flight of" in capsys.readouterr().err
    assert cli.main([*base, "--set", "nn.seed=7", "--out", str(tmp_path / "b")]) in (0, 1)
    assert "in force" not in capsys.readouterr().err


# --- pass 34 -------------------------------------------------------------------------------------


def test_sweep_force_refuses_a_user_file_where_the_new_sweep_draws_a_heat_map_the_old_did_not(tmp_path, capsys):
    """heatmap_rms_nn.png of the user's was replaced by the new sweep's (the old one flew baseline only)."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    (out / "heatmap_rms_acrc.png").write_text("USER")
    capsys.readouterr()
    scen = _short(tmp_path)
    status = cli.main(["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline,acrc", "--workers", "0",
                       "--out", str(out), "--force"])
    assert "heatmap_rms_acrc.png: --force: the sweep in this folder did not draw it" in one_line(capsys, status)
    assert (out / "heatmap_rms_acrc.png").read_text() == "USER"


def test_controllers_given_as_the_scenarios_own_list_are_warned_about(tmp_path, capsys):
    assert _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n', "--controllers", "baseline") == 0
    assert "--controllers baseline: is the scenario's own controllers.run, so giving it changes nothing" in \
        capsys.readouterr().err


def test_a_study_into_a_folder_of_another_kind_does_not_advise_resume_or_force(tmp_path, capsys):
    assert _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n') == 0
    capsys.readouterr()
    line = one_line(capsys, _sweep(tmp_path, tmp_path / "o"))
    assert "already exists and holds an acrc-jsb run, which this command neither finishes nor replaces" in line
    assert "--resume" not in line


def test_force_names_a_figure_the_earlier_run_did_not_draw_truly(tmp_path, capsys):
    """'altitude.png, which a run does not write': a run does, where it draws figures."""
    assert _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n') == 0
    (tmp_path / "o" / "altitude.png").write_text("USERPNG")
    capsys.readouterr()
    line = one_line(capsys, _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n', "--force"))
    assert "'altitude.png', which the run that wrote this folder did not write (its .acrc-jsb does not list it)" in line


def test_an_element_that_lowers_the_recursion_limit_has_it_put_back(tmp_path, monkeypatch, capsys):
    """sys.setrecursionlimit(30) in a plug-in failed the built-in acrc flown after it, and report.html."""
    import sys

    _plugin(tmp_path, monkeypatch, "rec_limit", "import sys\n" + PLAIN + "    def evaluate(self, x): return self.u\n"
            "    def __init__(self, settings, retrofit):\n        super().__init__(settings, retrofit)\n"
            "        sys.setrecursionlimit(200)\n")
    before = sys.getrecursionlimit()
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,rec_limit:E,acrc") == 0
    assert "changed the recursion limit; put back" in capsys.readouterr().err and sys.getrecursionlimit() == before
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["controllers"]["acrc"]["status"] == "ok"


def test_a_step_dropped_by_a_duration_is_said_to_fall_too_near_the_end(tmp_path, capsys):
    """'not flown, being later: commands at 5 s' for --duration-s 5.01: 5 is not later than 5.01."""
    text = BARE.replace("duration_s = 2.0", "duration_s = 8.0") + "[[commands]]\ntime_s = 5.0\naltitude_change_m = 5.0\n"
    assert _run_text(tmp_path, text, "--duration-s", "5.01") == 0
    assert "commands at 5 s not flown, being later than two control steps before its end (4.99 s)" in \
        capsys.readouterr().err


# --- the thirty-fifth pass -----------------------------------------------------------------------
@pytest.mark.parametrize("prop,value", [("fcs/flap-cmd-norm", 1.0), ("gear/gear-cmd-norm", 0.0)])
def test_an_engine_setting_nothing_in_the_model_reads_is_refused(prop, value, tmp_path, capsys):
    """Pass 34 (a1): JSBSim ties the flap and gear commands for every model; the UAV has neither,
    and a run with them set flew byte-identically, without a word."""
    ac = _users_uav(tmp_path, lambda t: t + f'\n[engine.set]\n"{prop}" = {value}\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"engine.set.'{prop}' = {value}: nothing in bwb_uav.xml or its files reads '{prop}' (no XML names it" in line


@pytest.mark.parametrize("prop,value", [("inertia/pointmass-weight-lbs[0]", 8.0),
                                        ("propulsion/tank/contents-lbs", 1.0)])
def test_an_engine_setting_the_cpp_model_reads_is_taken(prop, value, tmp_path, capsys):
    """Read by JSBSim's own code (the masses), named in no XML: the trim with it differs, so it is taken."""
    ac = _users_uav(tmp_path, lambda t: t + f'\n[engine.set]\n"{prop}" = {value}\n')
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


def test_an_engine_setting_an_xml_names_is_not_judged_by_the_trim(tmp_path, monkeypatch):
    """A property a model's XML names may act only in a manoeuvre: no second trim is flown for it."""
    from acrc_jsb.sim import jsbsim_adapter as JA

    ac2 = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/flap-cmd-norm" = 1.0\n')
    xml2 = Path(ac2) / "bwb_uav" / "bwb_uav.xml"          # a system of the model's own reads it (a flap channel)
    xml2.write_text(xml2.read_text().replace(
        '<system file="split_surface_actuators"/>', '<system file="split_surface_actuators"/>\n<system name="flaps">'
        '<channel name="Flaps"><pure_gain name="fcs/flap-user-norm"><input>fcs/flap-cmd-norm</input><gain>1.0</gain>'
        '</pure_gain></channel></system>', 1))
    flown = []
    original = JA.Simulator.trim
    monkeypatch.setattr(JA.Simulator, "trim", lambda self, *a, **kw: flown.append(self) or original(self, *a, **kw))
    assert cli.main(["trim", "--aircraft-dir", ac2, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    assert len(flown) == 1                        # the trim asked for, no comparison


@pytest.mark.parametrize("prop", ["forces/hold-down", "simulation/pause", "simulation/terminate",
                                  "simulation/models/FGPropagate/enabled", "simulation/do_simple_trim",
                                  "simulation/write-state-file", "simulation/dt"])
def test_jsbsims_own_controls_of_the_run_are_refused_in_engine_set(prop, tmp_path, capsys):
    """Pass 34 (a2): forces/hold-down = 1 froze the aircraft, and both controllers were "ok"."""
    ac = _users_uav(tmp_path, lambda t: t + f'\n[engine.set]\n"{prop}" = 1.0\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"engine.set.'{prop}' = 1.0: is one of JSBSim's settings of the run" in line


@pytest.mark.parametrize("prop,value", [("simulation/integrator/position/translational", -1),
                                        ("simulation/integrator/rate/rotational", 0),
                                        ("simulation/gravity-model", 7)])
def test_jsbsims_integrators_and_gravity_model_are_refused_in_engine_set(prop, value, tmp_path, capsys):
    """Pass 35 (a1): an integrator of -1 or 0 froze the aircraft (altitude 200 m in every row, a
    5 m step commanded), 99 flew as 0, a gravity model 7 is none of JSBSim's: all "ok"."""
    ac = _users_uav(tmp_path, lambda t: t + f'\n[engine.set]\n"{prop}" = {value}\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"engine.set.'{prop}' = {value}: is one of JSBSim's settings of the run" in line


def _with_doctype(ac):
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    first, rest = xml.read_text().split("\n", 1)
    xml.write_text(first + '\n<!DOCTYPE fdm_config [<!ENTITY xx SYSTEM "file:///etc/hostname">]>\n' +
                   rest.replace("<author>acrc-jsb</author>", "<author>&xx;</author>", 1))


def test_a_doctype_in_the_aircraft_xml_keeps_the_named_pipe_check(tmp_path, capsys):
    """Pass 35 (a2): ElementTree refuses an entity JSBSim leaves unexpanded: the files the XML
    refers to were read as none, and a propeller file that is a named pipe hung the trim."""
    ac = _users_uav(tmp_path)
    _with_doctype(ac)
    prop = Path(ac) / "bwb_uav" / "Engines" / "bwb_uav_prop.xml"
    assert prop.is_file()
    prop.unlink()
    os.mkfifo(prop)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"{prop}: is a named pipe, which bwb_uav.xml refers to" in line


def test_a_doctype_in_the_aircraft_xml_keeps_what_is_read_from_it(tmp_path, capsys):
    """Its engine's power at full throttle was said not to be computed; its files fell out of a
    study's fingerprint."""
    ac = _users_uav(tmp_path)
    plain = airframe.model_files(airframe.find("bwb_uav", ac))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    before = [ln for ln in capsys.readouterr().out.splitlines() if "power_available_kw" in ln]
    _with_doctype(ac)
    assert airframe.model_files(airframe.find("bwb_uav", ac)) == plain
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    after = [ln for ln in capsys.readouterr().out.splitlines() if "power_available_kw" in ln]
    assert after == before and "do not compute it" not in after[0]


@pytest.mark.parametrize("mention", ["<!-- <property>fcs/flap-cmd-norm</property> -->",
                                     "<!-- fcs/flap-cmd-norm -->"])
def test_a_comment_naming_an_engine_setting_is_no_reading_of_it(mention, tmp_path, capsys):
    """Pass 35 (a3): any mention of the name in the model's text (a comment, the author) was taken
    for a reading, and the setting flew byte-identically."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/flap-cmd-norm" = 0.5\n')
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace("</fileheader>", "</fileheader>\n" + mention, 1)
                   .replace("<author>acrc-jsb</author>", "<author>acrc-jsb fcs/flap-cmd-norm</author>", 1))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'fcs/flap-cmd-norm' = 0.5: nothing in bwb_uav.xml or its files reads" in line


CLOSES = PLAIN + ("    def evaluate(self, x):\n        if not getattr(self, 'done', False):\n            self.done = True\n"
                  "            for fd in range(3, 200):\n                try:\n                    os.close(fd)\n"
                  "                except OSError:\n                    pass\n        return self.u\n")


def test_an_element_that_closes_the_harness_descriptors_costs_nothing(tmp_path, monkeypatch, capsys):
    """Pass 35 (a4): closing every descriptor from 3 closed the run's lock: the folder was written,
    then exit 3, "nothing was left half-written"."""
    import subprocess
    import sys

    (tmp_path / "closes_fds.py").write_text("import os\n" + CLOSES)     # in a process of its own: it closes the
    (tmp_path / "s.toml").write_text(BARE)                               # test runner's descriptors too
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", str(tmp_path / "s.toml"),
                        "--controllers", "baseline,closes_fds:E", "--no-plots", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(tmp_path)}, timeout=300)
    assert p.returncode == 0, p.stderr
    err = p.stderr
    assert "closes_fds:E: the element changed file descriptor" in err and "put back" in err
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["complete"] is True and doc["controllers"]["closes_fds:E"]["status"] == "ok"
    assert not list(tmp_path.glob(".o.lock*"))


@pytest.mark.parametrize("name,change,said", [
    ("no_open", "import builtins\n_SET = lambda: setattr(builtins, 'open', None)\n", "builtins.open"),
    ("fsize", "import resource\n_SET = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, "
              "(1000, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))\n", "the resource limit RLIMIT_FSIZE"),
])
def test_an_element_that_changes_builtins_or_limits_has_them_put_back(name, change, said, tmp_path, monkeypatch,
                                                                      capsys):
    """Pass 35 (a5, a7): builtins.open = None ended the run in a traceback (exit 1); a file size
    limit of 1000 bytes let nothing be written (exit 3): both lost every flight."""
    import builtins
    import resource

    before = (builtins.open, resource.getrlimit(resource.RLIMIT_FSIZE))
    _plugin(tmp_path, monkeypatch, name, change + PLAIN +
            "    def evaluate(self, x):\n        _SET()\n        return self.u\n")
    assert _run_text(tmp_path, BARE, "--controllers", f"baseline,{name}:E") == 0
    assert f"{name}:E: the element changed {said}" in capsys.readouterr().err
    assert (builtins.open, resource.getrlimit(resource.RLIMIT_FSIZE)) == before
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["complete"] is True and doc["controllers"][f"{name}:E"]["status"] == "ok"


def test_a_set_baseline_gain_already_in_force_is_warned_about(tmp_path, capsys):
    """Pass 35 (a8a): --set baseline.gains={k_theta=2.5}, the hand design's own, changed nothing but
    wall_s, without a word; element settings were warned about."""
    (tmp_path / "n.toml").write_text(BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n")
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    assert cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline", "--set",
                     "baseline.gains={k_theta=2.5}", "--workers", "0", "--out", str(tmp_path / "ev")]) in (0, 1)
    assert "--set baseline.gains.k_theta = 2.5: is the value in force in every flight of" in capsys.readouterr().err
    assert cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline", "--set",
                     "baseline.gains={k_theta=2.6}", "--workers", "0", "--out", str(tmp_path / "ev2")]) in (0, 1)
    assert "k_theta" not in capsys.readouterr().err


def test_the_apis_warnings_name_its_own_controllers_argument(tmp_path):
    """Pass 35 (a8b): api.Flight(..., controllers=[...]) was warned about "--controllers"."""
    from acrc_jsb import api

    scen = tmp_path / "w.toml"
    scen.write_text(BARE + '[controllers]\nrun = ["baseline", "acrc"]\n[controllers.nn]\nk_obs = 2.0\n')
    with pytest.warns(UserWarning) as got:
        api.Flight(str(scen), controllers=["baseline", "acrc"])
    texts = [str(w.message) for w in got]
    assert any(": controllers = ['baseline', 'acrc']: is the scenario's own controllers.run" in t for t in texts)
    assert any("nn is not flown here (controllers = ['baseline', 'acrc'])" in t and
               "(controllers = [..., 'nn'])" in t for t in texts)
    assert not any("--controllers" in t for t in texts)


@pytest.mark.parametrize("torn", ["{\n", ""])
def test_sweep_force_over_a_torn_sweep_json_starts_again(torn, tmp_path, capsys):
    """Pass 35 (b1): --resume advised --force, and --force refused the old sweep's own heat map as
    one "the sweep in this folder did not draw" (it could not read which it drew)."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    (out / "sweep.json").write_text(torn)
    capsys.readouterr()
    assert "or --force to start again" in one_line(capsys, _sweep(tmp_path, out, "--resume"))
    assert _sweep(tmp_path, out, "--force") == 0
    assert json.loads((out / "sweep.json").read_text())["kind"] == "acrc-jsb sweep"


def test_a_study_resumed_removes_a_file_half_written_by_a_study_that_died(tmp_path, capsys):
    """Pass 35 (b2): a sweep killed while it drew a heat map left .heatmap_rms_baseline.png.XXXXXXXX.acrc-part;
    --resume left it, and the marker then listed it among the study's files."""
    from acrc_jsb.outputs import results

    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    part = out / ".heatmap_rms_baseline.png.s7rswvab.acrc-part"
    part.write_bytes(b"")
    mine = out / ".notes.acrc-part"             # not a name the tool's writer makes: the user's
    mine.write_text("mine")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert f"removed {part}, left half-written by a study that died" in capsys.readouterr().err
    assert not part.exists() and mine.read_text() == "mine"
    assert part.name not in results.marker_files(out)


# --- the thirty-sixth pass -----------------------------------------------------------------------
@pytest.mark.parametrize("which", ["stdout", "stderr"])
def test_an_element_that_detaches_a_stream_costs_no_flight(which, tmp_path):
    """Pass 36 (a1): sys.stdout.detach() in mid-flight failed the element and the baseline after it
    ("underlying buffer has been detached", header-only timeseries); stderr's lost every later line."""
    import subprocess
    import sys

    (tmp_path / f"detaches_{which}.py").write_text(      # in a process of its own: it detaches the test runner's
        "import sys\n" + PLAIN + "    k = 0\n    def evaluate(self, x):\n        self.k += 1\n"   # streams too
        f"        if self.k == 100:\n            sys.{which}.detach()\n        return self.u\n")
    (tmp_path / "s.toml").write_text(BARE)
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", str(tmp_path / "s.toml"),
                        "--controllers", f"detaches_{which}:E,baseline", "--no-plots", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(tmp_path)}, timeout=300)
    assert p.returncode == 0, p.stderr
    assert f"detaches_{which}:E: the element changed sys.{which} (closed); put back" in p.stderr
    assert "baseline: ok" in p.stderr and ("written to" in p.stdout) is True
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert {c["status"] for c in doc["controllers"].values()} == {"ok"}
    assert len((tmp_path / "o" / "timeseries_baseline.csv").read_text().splitlines()) == 202


def test_an_xml_the_model_does_not_load_is_no_reading_of_an_engine_setting(tmp_path, capsys):
    """Pass 36 (a2): a stray Engines/unused2.xml naming fcs/flap-cmd-norm, or a note="..." attribute,
    let the setting fly byte-identically."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/flap-cmd-norm" = 1.0\n')
    (Path(ac) / "bwb_uav" / "Engines" / "unused2.xml").write_text("<x>fcs/flap-cmd-norm</x>\n")
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace("<fdm_config ", '<fdm_config note="fcs/flap-cmd-norm" ', 1))
    assert 'note="fcs/flap-cmd-norm"' in xml.read_text()
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'fcs/flap-cmd-norm' = 1.0: nothing in bwb_uav.xml or its files reads" in line


@pytest.mark.parametrize("a,b", [("propulsion/tank/contents-lbs", "propulsion/tank[0]/contents-lbs"),
                                 ("fcs/mixture-cmd-norm", "fcs/mixture-cmd-norm[0]")])
def test_two_engine_set_names_of_one_property_are_refused(a, b, tmp_path, capsys):
    """Pass 36 (a3): the second overwrote the first, and the first was then said to be a value
    "JSBSim keeps at 1": false, 0 is within the tank's capacity."""
    ac = _users_uav(tmp_path, lambda t: t + f'\n[engine.set]\n"{a}" = 0.5\n"{b}" = 1\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"engine.set.'{b}' = 1: names the property engine.set.'{a}' names too" in line


def test_the_set_hint_for_a_baseline_gain_is_toml(tmp_path, capsys):
    """Pass 36 (a4): "write --set 'baseline.gains={altitude_integrator = True}'", which is no TOML."""
    (tmp_path / "n.toml").write_text(BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n")
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "n.toml"\nvariants = ["calm"]\n')
    args = ["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline", "--workers", "0",
            "--out", str(tmp_path / "ev"), "--set"]
    line = one_line(capsys, cli.main(args + ["baseline.gains.altitude_integrator=true"]))
    hint = line.split("write --set ")[1].strip("'")
    assert hint == "baseline.gains={altitude_integrator = true}"
    assert cli.main(args + [hint]) in (0, 1)


def test_a_resource_limit_that_cannot_be_put_back_is_said_so_once(monkeypatch, capsys):
    """Pass 36 (a5): "changed the resource limit RLIMIT_NOFILE, which cannot be put back, the resource
    limit RLIMIT_OFILE, which cannot be put back; put back": one limit, two names, and a contradiction."""
    import resource

    from acrc_jsb import process_state

    state = process_state.ProcessState()
    names = [n for n in state.limits if state.limits[n][0] == resource.RLIMIT_NOFILE]
    assert names == ["RLIMIT_NOFILE"]
    real = resource.setrlimit
    was = resource.getrlimit(resource.RLIMIT_NOFILE)
    lowered = (min(was[0], 4096), min(was[0], 4096))
    monkeypatch.setattr(resource, "getrlimit", lambda r, g=resource.getrlimit: lowered if r == resource.RLIMIT_NOFILE
                        else g(r))

    def refuse(r, v):
        if r == resource.RLIMIT_NOFILE:
            raise ValueError("not allowed to raise maximum limit")
        return real(r, v)
    monkeypatch.setattr(resource, "setrlimit", refuse)
    if lowered == was:
        pytest.skip("the limit is no higher than the lowered one")
    state.restore("E")
    err = capsys.readouterr().err
    assert err.strip() == ("acrc-jsb: warning: E lowered the hard resource limit RLIMIT_NOFILE, which this process may "
                           "not raise again: what follows runs under it")


@pytest.mark.parametrize("option", [["--aircraft", "bwb_uav"], ["--aircraft-dir", str(airframe.REPO_AIRCRAFT)]])
def test_an_aircraft_option_that_finds_the_scenarios_own_airframe_is_warned_about(option, tmp_path, capsys):
    """Pass 36 (b1): flown byte-identically without a word, where --duration-s and --controllers warn."""
    assert _run_text(tmp_path, BARE, *option) == 0
    said = "is the scenario's own aircraft" if option[0] == "--aircraft" else \
        "finds the airframe the scenario flies without it ("
    assert f"{' '.join(option)}: {said}" in capsys.readouterr().err
    other = _users_uav(tmp_path)
    assert _run_text(tmp_path, BARE, "--aircraft-dir", other, "--force") == 0
    assert "changes nothing" not in capsys.readouterr().err
    assert _run_text(tmp_path, BARE, "--aircraft", "bwb_uav", "--aircraft-dir", other, "--force") == 0
    err = capsys.readouterr().err                  # pass 39 (a5): the name alone is the scenario's own
    assert "--aircraft bwb_uav: is the scenario's own aircraft" in err and "--aircraft-dir" not in err


def test_a_users_file_named_like_a_half_written_one_is_kept_on_resume(tmp_path, capsys):
    """Pass 36 (b2): .notes.txt.abcdefgh.acrc-part was removed as "left half-written by a study that
    died", though no study writes notes.txt and none had died."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    mine = [out / ".notes.txt.abcdefgh.acrc-part", out / ".sweep.csv.ABCDEFGH.acrc-part"]   # mkstemp: lower case
    for p in mine:
        p.write_text("precious")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert all(p.read_text() == "precious" for p in mine) and "removed" not in capsys.readouterr().err


def test_a_full_disk_while_a_study_writes_its_summaries_leaves_them_as_they_were(tmp_path, monkeypatch, capsys):
    """Pass 36 (b3): no space for a heat map: exit 3, right, but sweep.csv was new beside the old heat
    maps and worst.md (a fresh sweep: a sweep.csv and no heat map)."""
    import errno

    from acrc_jsb.outputs import results

    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    names = ("sweep.csv", "worst.md", "heatmap_rms_baseline.png")
    before = {n: (out / n).read_bytes() for n in names}
    (out / "cells.jsonl").write_text("")                 # every cell flown again, so every summary rewritten

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(out / "heatmap_rms_baseline.png"))
    monkeypatch.setattr(results, "replace_figure", full)
    capsys.readouterr()
    status = _sweep(tmp_path, out, "--resume")
    err = capsys.readouterr().err.splitlines()      # (the resume's count of what it flies, then the one error)
    assert status == 3 and err[0].endswith("no flights recorded; all 1 to fly"), err
    assert len(err) == 2 and err[1].startswith("acrc-jsb: error: ") and "No space left on device" in err[1], err
    assert {n: (out / n).read_bytes() for n in names} == before
    assert not [p.name for p in out.iterdir() if p.name.endswith(".acrc-part")]


# --- the thirty-seventh pass ---------------------------------------------------------------------
@pytest.mark.parametrize("prop", ["fcs/roll-trim-cmd-norm[0]", "fcs/yaw-trim-cmd-norm[00]",
                                  "simulation/pause[0]", "fcs/elevator-cmd-norm[0]"])
def test_a_property_the_harness_sets_is_refused_with_its_index_too(prop, tmp_path, capsys):
    """Pass 37 (a1): fcs/roll-trim-cmd-norm[0] = 0.05, JSBSim's fcs/roll-trim-cmd-norm, passed the
    check of what the harness sets itself, and the trim zeroed it: 1.5 deg of aileron trim changed nothing."""
    ac = _users_uav(tmp_path, lambda t: t + f'\n[engine.set]\n"{prop}" = 0.05\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"engine.set.'{prop}' = 0.05: " in line and ("sets this property itself" in line or
                                                        "JSBSim's settings of the run" in line)


@pytest.mark.parametrize("command", [["trim", "--altitude-m", "200", "--speed-kmh", "120"], ["design", "--no-check"]])
@pytest.mark.parametrize("option", [["--aircraft", "bwb_uav"], ["--aircraft-dir", str(airframe.REPO_AIRCRAFT)]])
def test_trim_and_design_warn_of_an_aircraft_option_that_changes_nothing(command, option, capsys):
    """Pass 37 (a2): run warned of them; trim and design said nothing."""
    assert cli.main([*command, *option]) == 0
    said = "finds the airframe" if option[0] == "--aircraft-dir" else "aircraft"
    assert f"{' '.join(option)}: is the {'default' if command[0] == 'trim' else 'scenario' + chr(39) + 's own'} " \
        f"{said}" in capsys.readouterr().err if option[0] == "--aircraft" else \
        f"{' '.join(option)}: finds the airframe" in capsys.readouterr().err
    assert cli.main(command) == 0
    assert "changes nothing" not in capsys.readouterr().err


def test_a_property_the_model_only_declares_is_no_reading_of_it(tmp_path, capsys):
    """Pass 37 (a3): <property value="0.0">fcs/unused-thing</property> in a system of the model's,
    and nothing reading it: the setting flew byte-identically."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/unused-thing" = 1.0\n')
    folder = Path(ac) / "bwb_uav"
    (folder / "extra.xml").write_text('<?xml version="1.0"?>\n<system name="extra">\n'
                                      '  <property value="0.0">fcs/unused-thing</property>\n</system>\n')
    xml = folder / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace('<system file="split_surface_actuators"/>',
                                           '<system file="split_surface_actuators"/>\n  <system file="extra"/>', 1))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'fcs/unused-thing' = 1.0: nothing in bwb_uav.xml or its files reads" in line


# --- the thirty-eighth pass ----------------------------------------------------------------------
def _gated_uav(tmp_path, at_s):
    """The UAV with a channel that JSBSim's clock switches on at ``at_s`` (the trim's spin-up runs
    on it too), reading a property nothing defines: the model fails once it is on."""
    ac = _probe_uav(tmp_path, system_extra=(
        '\n  <channel name="gatectl"><switch name="fcs/gate"><default value="0"/><test value="1">'
        f'simulation/sim-time-sec GE {at_s}</test></switch></channel>\n  <channel name="late" execute="fcs/gate">'
        '<fcs_function name="fcs/gated-out"><function><product><property>fcs/undefined-late</property><value>2'
        '</value></product></function></fcs_function></channel>'))
    prof = Path(ac) / "bwb_uav" / "profile.toml"
    prof.write_text(prof.read_text().replace('[engine.set]\n"fcs/probe-norm" = 1.0\n', ""))
    return ac


def _probe_uav(tmp_path, system_extra="", xml_extra="", systems_copy=None):
    """The UAV with fcs/probe-norm declared in its actuators' system (a copy beside its XML, which
    JSBSim loads first) and set in engine.set."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/probe-norm" = 1.0\n')
    folder = Path(ac) / "bwb_uav"
    text = (airframe.REPO_SYSTEMS / "split_surface_actuators.xml").read_text()
    head = '<system name="split_surface_actuators">'
    assert head in text
    (folder / "split_surface_actuators.xml").write_text(
        text.replace(head, head + '\n  <property value="0">fcs/probe-norm</property>' + system_extra, 1))
    if systems_copy is not None:
        (folder / "Systems").mkdir()
        (folder / "Systems" / "split_surface_actuators.xml").write_text(
            text.replace(head, head + '\n  <property value="0">fcs/probe-norm</property>' + systems_copy, 1))
    xml = folder / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace("</fdm_config>", xml_extra + "</fdm_config>", 1))
    return ac


READS_PROBE = ('\n  <channel name="probe"><pure_gain name="fcs/probe-out"><input>{}</input><gain>1.0</gain>'
               '</pure_gain></channel>')


@pytest.mark.parametrize("case", ["output", "longer_name", "copy_not_loaded"])
def test_what_is_no_reading_of_an_engine_setting(case, tmp_path, capsys):
    """Pass 38 (a1-a3): an <output> file listing the property, a read of fcs/probe-norm-x, and a
    copy of a system in Systems/ that JSBSim does not load (the one beside the XML comes first)
    each let a setting nothing reads fly byte-identically."""
    ac = _probe_uav(tmp_path, **{
        "output": dict(xml_extra='<output name="probe.csv" type="CSV" rate="1"><property>fcs/probe-norm</property>'
                                 '</output>\n'),
        "longer_name": dict(system_extra='\n  <property value="0">fcs/probe-norm-x</property>' +
                            READS_PROBE.format("fcs/probe-norm-x")),
        "copy_not_loaded": dict(systems_copy=READS_PROBE.format("fcs/probe-norm")),
    }[case])
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'fcs/probe-norm' = 1.0: nothing in bwb_uav.xml or its files reads" in line


def test_a_setting_a_loaded_system_reads_is_taken(tmp_path):
    """The control: the same property read by a channel of the system JSBSim loads is not judged."""
    ac = _probe_uav(tmp_path, system_extra=READS_PROBE.format("-fcs/probe-norm"))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


def test_an_actuators_failure_switch_in_engine_set_is_refused(tmp_path, capsys):
    """Pass 38 (a4): fail_stuck on the left elevator in engine.set failed it in every flight; the
    elevator's scale was then measured as 15 deg (the mean of a stuck and a moving side) and
    full_scale_deg blamed, and an elevator_stuck fault on that side flew byte-identically."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/elevator-left-actuator/malfunction/fail_stuck" = 1.0\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'fcs/elevator-left-actuator/malfunction/fail_stuck' = 1.0: is an actuator's failure switch" \
        in line


def test_margins_resume_replaces_its_own_json_and_refuses_force(tmp_path, capsys):
    """Pass 38 (b1): --resume --force --json was taken (exit 0), --force then meaning "replace the
    JSON" where it means "start again" everywhere else; --resume --json advised --force."""
    suite = _suite(tmp_path)
    args = ["margins", "--suite", suite, "--controllers", "acrc", "--workers", "0", "--out", str(tmp_path / "mg"),
            "--json", str(tmp_path / "mg.json")]
    assert cli.main(args) == 0
    assert "--resume, --force: give one of them" in one_line(capsys, cli.main(args + ["--resume", "--force"]))
    before = (tmp_path / "mg" / "tasks.jsonl").read_bytes()
    assert cli.main(args + ["--resume"]) == 0                   # its own JSON, written again
    assert (tmp_path / "mg" / "tasks.jsonl").read_bytes() == before
    for other in ('{"mine": 1}\n', '{"written_by": "acrc-jsb design", "gains": {}}\n',     # pass 39 (b1): another
                  json.dumps({**json.loads((tmp_path / "mg.json").read_text()), "out": "/elsewhere"})):  # result
        (tmp_path / "mg.json").write_text(other)
        capsys.readouterr()
        line = one_line(capsys, cli.main(args + ["--resume"]))
        assert f"already exists and is not the result of the study in {tmp_path / 'mg'}" in line
        assert (tmp_path / "mg.json").read_text() == other


def test_a_bare_ipv6_scheduler_address_is_taken_as_dask_reads_it(tmp_path, capsys):
    """Pass 38 (b2): '[::1]:1' was refused as no scheduler's address; tcp://[::1]:1 was taken."""
    status = cli.main(["sweep", "--scenario", "case1", *GRID, "--scheduler", "[::1]:1", "--scheduler-timeout", "1",
                       "--out", str(tmp_path / "sw")])
    assert "no Dask scheduler answered within 1 s" in one_line(capsys, status, 3)



# --- the thirty-ninth pass -----------------------------------------------------------------------
@pytest.mark.parametrize("section", ["aerodynamics", "propulsion", "mass_balance"])
def test_a_property_declared_in_a_models_section_is_no_reading_of_it(section, tmp_path, capsys):
    """Pass 39 (a1): a <property value="0"> at the top of <aerodynamics> (or <propulsion>, ...) was
    taken for a reading, and the setting flew byte-identically."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/probe-norm" = 0.5\n')
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    text = xml.read_text()
    assert f"<{section}>" in text
    xml.write_text(text.replace(f"<{section}>", f'<{section}>\n    <property value="0">fcs/probe-norm</property>', 1))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'fcs/probe-norm' = 0.5: nothing in bwb_uav.xml or its files reads" in line


def test_a_channel_switched_by_a_setting_reads_it(tmp_path):
    """Pass 39 (a2): a channel's execute="fcs/damper-on-norm" reads it; the setting was refused as
    one nothing reads (the trim is the same: the channel acts in the flight)."""
    ac = _probe_uav(tmp_path, system_extra='\n  <channel name="probe" execute="fcs/probe-norm"><pure_gain '
                    'name="fcs/probe-out"><input>velocities/q-rad_sec</input><gain>1.0</gain></pure_gain></channel>')
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


def test_a_model_part_that_reads_an_undefined_property_once_switched_on_is_one_line(tmp_path, capsys):
    """Found with pass 39 (a2): a channel the profile's engine.set switches on, whose input nothing
    defines, raised JSBSim's LogExceptionError from the trim's spin-up: a traceback."""
    ac = _probe_uav(tmp_path, system_extra='\n  <channel name="probe" execute="fcs/probe-norm"><pure_gain '
                    'name="fcs/probe-out"><input>fcs/probe-in</input><gain>1.0</gain></pure_gain></channel>')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "JSBSim cannot evaluate this model as it runs (t = " in line and "fcs/probe-in does not exist" in line


def test_a_file_an_element_jsbsim_ignores_names_is_not_loaded(tmp_path, capsys):
    """Pass 39 (a3): <note file="notes"/> in <aerodynamics> pulled notes.xml into what the model reads."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fcs/flap-cmd-norm" = 1.0\n')
    folder = Path(ac) / "bwb_uav"
    (folder / "notes.xml").write_text("<notes><item>fcs/flap-cmd-norm</item></notes>\n")
    xml = folder / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace("<aerodynamics>", '<aerodynamics>\n    <note file="notes"/>', 1))
    assert folder / "notes.xml" not in airframe.loaded_files(airframe.find("bwb_uav", ac))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    # (and the element itself is refused: JSBSim reads no <note> there, and one with an attribute is no words)
    assert "<aerodynamics><note>: JSBSim reads no such element there, so it changes nothing" in line


def test_a_command_outside_the_envelope_is_warned_about_without_promising_a_divergence(tmp_path, capsys):
    """Pass 39 (a6): "it will end as diverged", for a flight that ended "ok" (500 km/h commanded at
    12 s of 15: the autopilot never got there)."""
    assert _run_text(tmp_path, BARE + "[[commands]]\ntime_s = 1.0\nspeed_kmh = 500.0\n") == 0
    err = capsys.readouterr().err
    assert "airspeed 500 km/h is outside bwb_uav's envelope [75.0, 160.0] km/h: a flight that reaches it leaves " \
           "the envelope and ends as diverged" in err and "it will end" not in err


# --- the fortieth pass ---------------------------------------------------------------------------
def test_a_model_part_that_reads_an_undefined_property_later_is_one_line_in_the_scale_probe(tmp_path, capsys):
    """Pass 40 (a1): a channel switched on at 3 s reading a property nothing defines: trim, run and
    design ended in a traceback from the elevator's scale probe (exit 1)."""
    ac = _gated_uav(tmp_path, 3)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "JSBSim cannot evaluate this model as it runs (t = " in line and "fcs/undefined-late does not exist" in line


def test_a_distributor_case_value_reads_its_property(tmp_path):
    """Pass 40 (a2): <property value="fcs/probe-norm">...</property> in a distributor's case reads
    fcs/probe-norm; the setting was refused as one nothing reads."""
    ac = _probe_uav(tmp_path, system_extra=(
        '\n  <channel name="probe"><distributor name="probe-dist" type="inclusive"><case><test>'
        'simulation/sim-time-sec GE 3</test><property value="fcs/probe-norm">fcs/probe-out</property></case>'
        '</distributor></channel>\n  <property value="0">fcs/probe-out</property>'))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


def test_design_says_a_scenarios_disturbances_change_nothing_there(tmp_path, capsys):
    """Pass 40 (a4): design --scenario with faults, noise or turbulence gave the same JSON without a
    word, and its one warning (the turbulence's severity at 200 m) implied the turbulence acted."""
    scen = tmp_path / "f.toml"
    scen.write_text(BARE + "[[faults]]\ntime_s = 1.0\nkind = \"engine_power\"\nfactor = 0.5\n"
                    "[disturbances.turbulence]\nseverity = 4\nwindspeed_20ft_mps = 15.0\n")
    assert cli.main(["design", "--scenario", str(scen), "--no-check"]) == 0
    err = capsys.readouterr().err
    assert "design reads the scenario's aircraft, design point and baseline alone: its faults, turbulence change " \
        "nothing" in err and "severity" not in err


@pytest.mark.parametrize("command", ["evaluate", "sweep", "margins"])
def test_a_studys_controllers_equal_to_its_default_are_warned_about(command, tmp_path, capsys):
    """Pass 40 (b1): run warned of --controllers equal to what is in force; evaluate (acrc,nn: the
    baseline flies anyway), sweep (the scenario's own list) and margins (acrc,nn) flew the same
    studies byte for byte without a word."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + '[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n[controllers]\nrun = ["baseline", "acrc"]\n')
    (tmp_path / "g.toml").write_text('[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\npart = "tuning"\n')
    argv = {"evaluate": ["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "acrc,nn", "--workers", "0"],
            "sweep": ["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline,acrc", "--workers", "0"],
            "margins": ["margins", "--scenario", str(scen), "--controllers", "acrc,nn"]}[command]
    if command != "margins":
        argv += ["--out", str(tmp_path / "o")]
    assert cli.main(argv) in (0, 1)
    err = capsys.readouterr().err
    assert ("is the scenario's own controllers.run" if command == "sweep" else f"is {command}'s default") in err


def test_jsbsims_own_aircraft_folder_as_aircraft_dir_finds_its_stock_model(capsys):
    """Pass 40 (a5): --aircraft-dir set to JSBSim's own aircraft folder was refused ("Could not open
    file: eng_io320"): its engines were looked for in the layout of a user's folder."""
    folder = str(airframe._jsbsim_root() / "aircraft")
    assert cli.main(["trim", "--aircraft", "c172x", "--aircraft-dir", folder, "--altitude-m", "1000",
                     "--speed-kmh", "180"]) == 0
    assert f"--aircraft-dir {folder}: finds the airframe trimmed without it" in capsys.readouterr().err


# --- the forty-first pass ------------------------------------------------------------------------
@pytest.mark.parametrize("edit,clash", [
    ('\n[commands]\naileron = "fcs/elevator-cmd-norm[0]"\n', "commands.aileron = 'fcs/elevator-cmd-norm[0]': is also "
                                                            "commands.elevator"),
    ('\n[commands]\nthrottle = ["fcs/throttle-cmd-norm", "fcs/throttle-cmd-norm[0]"]\n',
     "commands.throttle[1] = 'fcs/throttle-cmd-norm[0]': is also commands.throttle[0]")])
def test_two_commands_on_one_property_are_refused_with_an_index_too(edit, clash, tmp_path, capsys):
    """Pass 41 (a1): aileron = "fcs/elevator-cmd-norm[0]", the elevator's own command, was flown
    (the altitude-error RMS 12.7 m against 6.9), a second throttle [0] changed nothing."""
    ac = _users_uav(tmp_path, lambda t: t + edit)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert clash in line


def test_a_stock_models_envelope_is_named_as_the_defaults(capsys):
    """Pass 41 (a3): "(its profile's [envelope])" for f16, which has no profile.toml."""
    line = one_line(capsys, cli.main(["trim", "--aircraft", "f16", "--altitude-m", "3000", "--speed-kmh", "600"]))
    assert "outside f16's envelope" in line and "(the [envelope] of the defaults (no " in line


def test_json_force_over_another_commands_output_says_what_it_is(tmp_path, capsys):
    """Pass 41 (b1): --json at a sweep's sweep.json with --force was refused as "not written by
    acrc-jsb": false, a sweep wrote it; it is no --json result."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    before = (out / "sweep.json").read_bytes()
    line = one_line(capsys, cli.main(["design", "--no-check", "--json", str(out / "sweep.json"), "--force"]))
    assert "is no --json result of acrc-jsb (it has no \"written_by\": another command's own output" in line
    assert "was not written by acrc-jsb" not in line and (out / "sweep.json").read_bytes() == before


# --- left from the fortieth pass -----------------------------------------------------------------
def test_a_model_part_failing_in_mid_flight_is_a_runtime_fault_with_the_flights_written(tmp_path, capsys):
    """Left from pass 40 (a1): a channel switched on at 6 s that reads a property nothing defines
    failed every controller with JSBSim's reason, and run exited 0 as if the controllers had
    failed. It is the aircraft model's fault: one line that says so, exit 3, the folder written."""
    ac = _gated_uav(tmp_path, 6)
    out = tmp_path / "o"
    status = cli.main(["run", "--scenario", "case2", "--aircraft-dir", ac, "--duration-s", "8", "--controllers",
                       "baseline,acrc", "--no-plots", "--out", str(out)])
    both = capsys.readouterr()
    said = both.err
    err = [line for line in said.splitlines() if line.startswith("acrc-jsb: error: ")]
    assert status == 3 and len(err) == 1, said
    # the flight's own time (JSBSim's clock runs on from the trim) and the part's file and line; JSBSim's
    # own record of it ("In file ...: line N") is not printed among the results on stdout
    assert "JSBSim cannot evaluate this model as it runs (at t = 5.01 s of the flight; " in err[0], err[0]
    assert "split_surface_actuators.xml, line " in err[0] and "fcs/undefined-late" in err[0]
    assert "In file" not in both.out, both.out
    assert "a fault of the aircraft model, not of the controllers: baseline, acrc failed so" in err[0]
    metrics = json.loads((out / "metrics.json").read_text())
    assert [metrics["controllers"][c]["status"] for c in ("baseline", "acrc")] == ["failed", "failed"]
    assert metrics["complete"] is True


def test_the_console_script_holds_warnings_back_until_the_inputs_are_judged():
    """Left from pass 40: a warning (an option equal to what is in force) printed before a refusal
    that came later made bad input two lines. The console script's stderr holds warnings while the
    command checks its inputs: dropped before a refusal, written in order before the first line that
    is no warning, and as the command ends."""
    import io

    s = io.StringIO()
    d = cli._Diagnostics(s)
    d.hold()
    print("acrc-jsb: warning: one", file=d)
    d.write("acrc-jsb: war")               # a warning's first piece: still held
    assert s.getvalue() == ""
    d.write("ning: two\n")
    d.drop_held()
    print("acrc-jsb: error: bad", file=d)
    assert s.getvalue() == "acrc-jsb: error: bad\n"
    s = io.StringIO()
    d = cli._Diagnostics(s)
    d.hold()
    print("acrc-jsb: warning: one", file=d)
    assert s.getvalue() == ""
    print("  baseline: ok", file=d)          # the work began: everything, in order, from here on
    print("acrc-jsb: warning: two", file=d)
    assert s.getvalue() == "acrc-jsb: warning: one\n  baseline: ok\nacrc-jsb: warning: two\n"
    s = io.StringIO()
    d = cli._Diagnostics(s)
    d.hold()
    d.write("x")                              # a plug-in's own text, no warning: not held
    assert s.getvalue() == "x"
    s = io.StringIO()
    d = cli._Diagnostics(s)
    d.hold()
    print("acrc-jsb: warning: kept", file=d)
    d.release()
    assert s.getvalue() == "acrc-jsb: warning: kept\n"


def test_a_warning_before_a_refusal_is_left_unsaid_and_one_before_the_work_is_said(tmp_path):
    import subprocess
    import sys

    (tmp_path / "own.toml").write_text("duration_s = 2.0\n[initial]\naltitude_above_design_m = 0.0\n"
                                       "speed_factor_of_design = 1.0\n[controllers.nn]\nhidden = 7\n")
    (tmp_path / "t.toml").write_text('name = "t"\n[[scenarios]]\nscenario = "own.toml"\npart = "tuning"\n')
    env = dict(os.environ, HOME=str(tmp_path))
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "tune", "--suite", "t.toml", "--controllers",
                        "acrc,nn", "--workers", "0", "--out", "tu"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300, env=env)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "own.toml: controllers.nn.hidden = 7" in lines[0], p.stderr
    assert not (tmp_path / "tu").exists()
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "trim", "--aircraft", "bwb_uav", "--altitude-m",
                        "200", "--speed-kmh", "120"], cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0 and p.stderr.strip().splitlines() == [
        "acrc-jsb: warning: --aircraft bwb_uav: is the default aircraft, so giving it changes nothing"], p.stderr
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "trim", "--aircraft", "bwb_uav", "--altitude-m",
                        "200", "--speed-kmh", "120"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=300, env=env)
    lines = p.stdout.splitlines()        # held, and written before the result, as it came
    assert p.returncode == 0 and lines[0].startswith("acrc-jsb: warning: --aircraft bwb_uav") and \
        lines[1].startswith("trim of bwb_uav"), p.stdout



def test_force_where_there_is_nothing_to_replace_is_said_to_change_nothing(tmp_path, capsys):
    """Left from pass 41: --force onto a folder or --json file that does not exist was taken
    without a word, and changes nothing."""
    said = "so there is nothing to replace and giving it changes nothing"
    assert _run_text(tmp_path, BARE, "--force") == 0
    assert f"acrc-jsb: warning: --force: {tmp_path / 'o'} does not exist, {said}" in capsys.readouterr().err
    assert _run_text(tmp_path, BARE, "--force") == 0            # the run's own folder: replaced, no word
    assert said not in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert _sweep(tmp_path, tmp_path / "empty", "--force") == 0
    assert f"--force: {tmp_path / 'empty'} is empty, {said}" in capsys.readouterr().err
    assert cli.main(["design", "--no-check", "--json", str(tmp_path / "d.json"), "--force"]) == 0
    assert f"--force: {tmp_path / 'd.json'} does not exist, {said}" in capsys.readouterr().err
    assert cli.main(["design", "--no-check", "--json", str(tmp_path / "d.json"), "--force"]) == 0
    assert said not in capsys.readouterr().err


def test_the_api_says_force_changes_nothing_where_nothing_is_there(tmp_path):
    from acrc_jsb import api

    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    res = api.Flight(str(scen)).fly()                  # (BARE flies the baseline alone)
    with pytest.warns(UserWarning, match="force=True: .* does not exist, so there is nothing to replace"):
        res.write(tmp_path / "w", plots=False, force=True)
    assert (tmp_path / "w" / "metrics.json").is_file()


# --- the forty-second pass -----------------------------------------------------------------------
def test_a_folder_that_links_only_the_xml_to_the_repositorys_is_no_option_that_changes_nothing(tmp_path, capsys):
    """Pass 42 (a1): an --aircraft-dir whose bwb_uav.xml is a link to the repository's, with a
    profile.toml (design = "auto") or an engine of its own, flew other numbers and was said to
    change nothing: only the XML's resolved path was compared. A link to the whole folder is."""
    ac = Path(_users_uav(tmp_path, lambda t: t.replace('design = "fixed"', 'design = "auto"')))
    assert 'design = "auto"' in (ac / "bwb_uav" / "profile.toml").read_text()
    xml = ac / "bwb_uav" / "bwb_uav.xml"
    xml.unlink()
    xml.symlink_to(airframe.REPO_AIRCRAFT / "bwb_uav" / "bwb_uav.xml")
    assert cli.main(["design", "--no-check", "--aircraft-dir", str(ac)]) == 0
    said = capsys.readouterr()
    assert "changes nothing" not in said.err and "baseline design: auto" in said.out
    whole = tmp_path / "whole"
    whole.mkdir()
    (whole / "bwb_uav").symlink_to(airframe.REPO_AIRCRAFT / "bwb_uav")
    assert cli.main(["design", "--no-check", "--aircraft-dir", str(whole)]) == 0
    assert f"--aircraft-dir {whole}: finds the airframe" in capsys.readouterr().err


def _console_with_an_import_that(behaviour, module, args, cwd):
    """The console script, run where importing ``module`` meets a SIGINT (sent to the process itself)
    that the importing library then either turns into an ImportError with no chain, as numpy's C code
    does ("PyCapsule_Import could not import module 'datetime'"), or takes for a missing module and
    goes on from (an ``except ImportError:`` fallback)."""
    import subprocess
    import sys

    code = ("import builtins, os, signal\nimport acrc_jsb.launch as L\nreal = builtins.__import__\nmet = []\n"
            "def imp(name, globals=None, locals=None, fromlist=(), level=0):\n"
            f"    if name == {module!r} and not met:\n        met.append(1)\n        try:\n"
            "            os.kill(os.getpid(), signal.SIGINT)\n        except KeyboardInterrupt:\n"
            + ("            raise ImportError('PyCapsule_Import could not import module \"datetime\"') from None\n"
               if behaviour == "wraps" else "            pass\n") +
            "    return real(name, globals, locals, fromlist, level)\n"
            "builtins.__import__ = imp\nL.entry()\n")
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd, env=dict(os.environ, HOME=str(cwd)))


@pytest.mark.parametrize("module,said", [("argparse", "acrc-jsb: interrupted; nothing was flown yet"),   # (launch's)
                                         ("numpy", "acrc-jsb: interrupted")])                   # (the command's)
@pytest.mark.parametrize("behaviour", ["wraps", "swallows"])
def test_a_signal_a_library_turns_into_an_import_error_is_not_lost_as_the_modules_are_read(behaviour, module, said,
                                                                                          tmp_path):
    """Pass 42 (b1, b2): a SIGINT 0.05-0.2 s into a run gave numpy's ImportError traceback and exit 1
    once, and twice was lost: the whole run flew and exited 0."""
    p = _console_with_an_import_that(behaviour, module, ["list"], tmp_path)
    if behaviour == "swallows" and module == "numpy":      # list goes on, and ends: said as it ends
        said = "acrc-jsb: interrupted as the work ended; everything was flown and written"
    assert p.returncode == 130 and p.stderr.strip().splitlines()[-1:] == [said], p.stderr
    assert "Traceback" not in p.stderr


def test_a_signal_a_library_swallowed_in_the_work_is_honoured_as_it_ends(tmp_path):
    """Pass 42 (b1): the lazily read module of a command (jsbsim, read as the run begins) swallowing
    the signal: the run flies and writes everything, then says it was interrupted (130)."""
    (tmp_path / "s.toml").write_text(BARE)
    p = _console_with_an_import_that("swallows", "jsbsim", ["run", "--scenario", "s.toml", "--no-plots", "--out",
                                                            "o"], tmp_path)
    assert p.returncode == 130, p.stderr
    assert p.stderr.strip().splitlines()[-1] == ("acrc-jsb: interrupted as the work ended; everything was flown and "
                                                 "written")
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["complete"] is True
    p = _console_with_an_import_that("wraps", "jsbsim", ["run", "--scenario", "s.toml", "--no-plots", "--out",
                                                         "o2"], tmp_path)
    assert p.returncode == 130 and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("acrc-jsb: interrupted"), p.stderr


def test_a_record_with_a_negative_zero_or_a_zero_rms_is_dropped_or_summed_without_a_warning(tmp_path, capsys):
    """Pass 42 (b3): a record edited to "altitude_error_rms_m": -0.0 was kept, written "-0", and the
    heat map's percentage of a zero RMS leaked numpy's divide-by-zero warning with its source line."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out, "--controllers", "baseline,acrc") == 0
    cells = out / "cells.jsonl"
    lines = [json.loads(x) for x in cells.read_text().splitlines()]
    base = next(i for i, r in enumerate(lines) if r["controller"] == "baseline")
    for value, dropped in (("-0.0", True), ("0.0", False), ("1e-320", False), ("1e-307", False)):   # pass 62 (b1):
        lines[base]["altitude_error_rms_m"] = 0.0
        cells.write_text("".join(json.dumps(r).replace('"altitude_error_rms_m": 0.0,', f'"altitude_error_rms_m": {value},')
                                 + "\n" for r in lines))
        capsys.readouterr()
        with warnings.catch_warnings(record=True) as caught:      # numpy's, in process: not on stderr here
            warnings.simplefilter("always")
            assert _sweep(tmp_path, out, "--controllers", "baseline,acrc", "--resume") == 0
        assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in caught]
        err = capsys.readouterr().err
        assert "RuntimeWarning" not in err and "divide" not in err and "overflow" not in err, err   # (a tiny
        assert ("1 line(s) dropped" in err) == dropped, err          # RMS overflowed the percentage, in numpy's words)
        assert ",-0," not in (out / "sweep.csv").read_text()
        lines = [json.loads(x) for x in cells.read_text().splitlines()]
        base = next(i for i, r in enumerate(lines) if r["controller"] == "baseline")


# --- the forty-third pass ------------------------------------------------------------------------
def test_design_says_a_scenarios_element_settings_change_nothing_there(tmp_path, capsys):
    """Pass 43 (a1): design --scenario with [controllers.acrc] input_filter_radps = 0 printed the
    same design, byte for byte, without a word; a baseline gain there does change it (no warning)."""
    scen = tmp_path / "e.toml"
    scen.write_text(BARE + '[controllers]\nrun = ["baseline", "acrc"]\n[controllers.acrc]\ninput_filter_radps = 0\n')
    assert cli.main(["design", "--scenario", str(scen), "--no-check"]) == 0
    assert f"{scen}: design reads the scenario's aircraft, design point and baseline alone: its [controllers.acrc] " \
        "settings change nothing here (run flies them)" in capsys.readouterr().err
    scen.write_text(BARE + "[controllers.baseline.gains]\nk_theta = 3.0\n")
    assert cli.main(["design", "--scenario", str(scen), "--no-check"]) == 0
    said = capsys.readouterr()
    assert "change nothing" not in said.err and "k_theta" in said.out


def test_a_number_beyond_the_largest_float_in_a_file_says_why_it_is_inf(tmp_path, capsys):
    """Pass 43 (a3): k_obs = 1e400 was refused as "k_obs = inf: must be finite", a value not written."""
    line = one_line(capsys, _run_text(tmp_path, BARE + "[controllers.acrc]\nk_obs = 1e400\n"))
    assert "controllers.acrc.k_obs = inf: must be finite (inf, or a number beyond the largest float, about 1.8e+308, " \
        "which reads as inf)" in line


def test_a_record_with_a_lone_surrogate_or_a_deflection_beyond_a_turn_is_dropped(tmp_path, capsys):
    """Pass 43 (b1, b2): a record whose reason is "\\ud800" (strict JSON, no text UTF-8 can write)
    crashed --resume in the summary's CSV writer, every time; elevator_max_abs_deg = 1e6 was kept."""
    from acrc_jsb.studies import suite as SU

    assert tasks._parse('{"key": "a", "reason": "\\ud800"}') is None
    assert tasks._parse('{"key": "a", "reason": "\\u00e9"}') == {"key": "a", "reason": "\u00e9"}
    rec = {"status": "ok", "altitude_error_rms_m": 1.0, "altitude_error_max_abs_m": 2.0}
    for key, value, kept in (("elevator_max_abs_deg", 1e6, False), ("elevator_max_abs_deg", 25.0, True),
                             ("alpha_max_dev_deg", 361.0, False), ("airspeed_max_dev_kmh", 2e4, False),
                             ("altitude_error_max_abs_m", 2e5, False)):
        assert tasks.finite_or_none({**rec, key: value}, SU.METRICS) == kept, (key, value)
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    cells = out / "cells.jsonl"
    line = json.loads(cells.read_text().splitlines()[0])
    line.update(status="failed", reason="\ud800")
    cells.write_text(json.dumps(line) + "\n")             # (ensure_ascii: written as the six characters \ud800)
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert "1 line(s) dropped" in capsys.readouterr().err
    assert "\\ud800" not in cells.read_text()


# --- the forty-fourth pass -----------------------------------------------------------------------
def test_design_designs_a_design_point_on_the_envelopes_edge(tmp_path, capsys):
    """Pass 44 (a1): a profile's design point at 4500 m (the envelope's top) was refused by design
    for nominal.toml's start (0 m above it: on the edge), which design never flies."""
    ac = _users_uav(tmp_path, lambda t: t.replace("altitude_m = 200.0", "altitude_m = 4500.0", 1))
    assert cli.main(["design", "--aircraft-dir", ac, "--no-check"]) == 0
    assert "design point: 4500 m, 120 km/h" in capsys.readouterr().out
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "4600", "--speed-kmh", "120"]))
    assert "outside bwb_uav's envelope" in line      # (the envelope still stands where a flight starts)


@pytest.mark.parametrize("second,said", [
    ("a.toml", "scenarios[1].scenario = 'a.toml': is scenarios[0]'s too; list a scenario once"),
    ("b.toml", "scenarios[1].scenario = 'b.toml': is named 'same' (its name, or its file's name), as "
               "scenarios[0]'s")])
def test_a_suite_whose_scenarios_share_a_name_says_which(second, said, tmp_path, capsys):
    """Pass 44 (a2): two files named alike were refused as "scenarios = ['case1', 'case1']: names a
    scenario twice", values the suite never wrote."""
    for f in ("a.toml", "b.toml"):
        (tmp_path / f).write_text('name = "same"\n' + BARE)
    (tmp_path / "u.toml").write_text(f'name = "u"\n[[scenarios]]\nscenario = "a.toml"\nvariants = ["calm"]\n'
                                     f'[[scenarios]]\nscenario = "{second}"\nvariants = ["calm"]\n')
    line = one_line(capsys, cli.main(["evaluate", "--suite", str(tmp_path / "u.toml"), "--workers", "0",
                                      "--out", str(tmp_path / "e")]))
    assert said in line and not (tmp_path / "e").exists()


def test_the_api_says_nothing_of_force_onto_a_file_in_the_way(tmp_path):
    """Pass 44 (a3): Result.write onto an existing file with force=True warned that it "does not
    exist", then refused it as a file."""
    import warnings

    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    res = api.Flight(str(scen)).fly()
    keep = tmp_path / "keep.txt"
    keep.write_text("mine")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with pytest.raises(AcrcError, match="is a file"):
            res.write(keep, plots=False, force=True)
    assert not [str(w.message) for w in seen if "does not exist" in str(w.message)]
    assert keep.read_text() == "mine"


def test_a_sweep_counts_its_cells_and_its_flights_apart(tmp_path, capsys):
    """Pass 44 (b1): "3 cells (3 ok)" for one cell flown by three controllers."""
    assert _sweep(tmp_path, tmp_path / "sw", "--controllers", "baseline,acrc") == 0
    assert "1 cell, 2 flights (2 ok) in " in capsys.readouterr().out
    from acrc_jsb.studies import sweep
    import pandas as pd

    df = pd.DataFrame([{"altitude_m": 200.0, "speed_kmh": 120.0, "controller": "acrc", "seed": 0, "status": "failed",
                        "reason": "x", "altitude_error_rms_m": None}])
    assert "1 flight did not complete (a cell's controller and seed each):" in sweep.worst(df, ["acrc"])


# --- the forty-fifth pass ------------------------------------------------------------------------
@pytest.mark.parametrize("drop", [("altitude_m", "speed_kmh", "controller", "seed"), ("controller",), ("wall_s",),
                                  ("reason",)])
def test_a_sweep_record_without_its_tasks_fields_is_dropped(drop, tmp_path, capsys):
    """Pass 45 (b1): a record with its altitude, speed, controller and seed deleted matched its cell
    by key alone: kept, and written as a blank row ("nan m, nan km/h" in worst.md)."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    cells = out / "cells.jsonl"
    rec = json.loads(cells.read_text().splitlines()[0])
    cells.write_text(json.dumps({k: v for k, v in rec.items() if k not in drop}) + "\n")
    capsys.readouterr()
    assert _sweep(tmp_path, out, "--resume") == 0
    assert "1 line(s) dropped" in capsys.readouterr().err
    assert json.loads(cells.read_text().splitlines()[-1]).keys() == rec.keys()
    assert "nan" not in (out / "worst.md").read_text()


@pytest.mark.parametrize("drop", ["scenario", "controller", "seed", "variant", "part"])
def test_an_evaluation_record_without_its_tasks_fields_is_dropped(drop, tmp_path, capsys):
    """Pass 45 (b2, b3): without "scenario" the resumed summary's figure raised AttributeError (a
    traceback, exit 1); without "controller", "seed" or "variant" the verdict lost a flight."""
    suite = _suite(tmp_path)
    out = tmp_path / "ev"
    argv = ["evaluate", "--suite", suite, "--controllers", "acrc", "--workers", "0", "--out", str(out)]
    assert cli.main(argv) == 0
    verdict = (out / "summary.md").read_text()
    path = out / "tasks.jsonl"
    lines = path.read_text().splitlines()
    first = json.loads(lines[0])
    del first[drop]
    path.write_text("\n".join([json.dumps(first), *lines[1:]]) + "\n")
    capsys.readouterr()
    assert cli.main([*argv, "--resume"]) == 0
    assert "1 line(s) dropped" in capsys.readouterr().err
    assert (out / "summary.md").read_text() == verdict


@pytest.mark.parametrize("settings,where", [({"acrc": {"gamma": (x for x in [1.0, 1.0])}}, "acrc.gamma"),
                                            ({"acrc": {"intervals": [[0.0, 1.0], (x for x in [])]}},
                                             "acrc.intervals[1]")])
def test_the_api_names_a_setting_it_cannot_keep(settings, where):
    """Pass 45 (a1): a generator as a setting raised TypeError ("cannot pickle 'generator' object"),
    naming no setting."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=rf"api.Flight settings: {re.escape(where)} = <generator .*: cannot be kept"):
        api.Flight("case2", settings=settings)


def test_design_says_a_given_scenarios_steps_change_nothing_and_the_default_is_quiet(tmp_path, capsys):
    """Pass 45 (a2): design --scenario with a 300 m step printed the same design without a word."""
    scen = tmp_path / "c.toml"
    scen.write_text(BARE + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 300.0\n")
    assert cli.main(["design", "--scenario", str(scen), "--no-check"]) == 0
    assert "its [[commands]] steps change nothing here (run flies them)" in capsys.readouterr().err
    assert cli.main(["design", "--no-check"]) == 0          # nominal.toml's steps are not the user's
    assert "change nothing" not in capsys.readouterr().err


def test_a_profiles_name_is_the_aircrafts_or_refused(tmp_path, capsys):
    """Pass 45 (a3): name = "other" in bwb_uav's profile.toml was taken and appeared nowhere."""
    ac = _users_uav(tmp_path, lambda t: 'name = "other"\n' + t)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "profile.toml: name = 'other': this is the profile of 'bwb_uav' (the XML it is beside)" in line
    ac = _users_uav(tmp_path / "same", lambda t: 'name = "bwb_uav"\n' + t)
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


# --- the forty-sixth pass ------------------------------------------------------------------------
def test_margins_of_one_scenario_says_its_turbulence_is_not_flown_without_naming_a_suite(tmp_path, capsys):
    """Pass 46 (a2): margins --scenario with a turbulent scenario warned "the calm variant flies calm,
    the turbulent one the suite's turbulence": there is no suite and no turbulent variant there."""
    scen = tmp_path / "t.toml"
    scen.write_text(BARE + "[disturbances.turbulence]\nseverity = 4\nwindspeed_20ft_mps = 5.0\n")
    assert cli.main(["margins", "--scenario", str(scen), "--controllers", "acrc"]) == 0
    err = capsys.readouterr().err
    assert "its own turbulence is not flown: every flight here is calm" in err and "suite's" not in err, err


def test_the_readme_says_every_simulation_property_is_refused_in_engine_set(tmp_path, capsys):
    """Pass 46 (a1): the README said "simulation/* but its integrators and gravity model", read as
    "except them"; the tool refuses them on purpose (pass 35)."""
    text = " ".join((Path(__file__).parents[1] / "README.md").read_text().split())
    assert "every `simulation/*` property, its integrators and gravity model included" in text
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"simulation/gravity-model" = 0\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "engine.set.'simulation/gravity-model' = 0: is one of JSBSim's settings of the run" in line


# --- the forty-seventh pass ----------------------------------------------------------------------
@pytest.mark.parametrize("noise,gain,command", [("psi_rad = 0.01", "k_phi", "bank"),
                                                ("altitude_m = 0.5", "k_theta", "pitch"),
                                                ("climb_rate_mps = 0.5", "k_theta", "pitch")])
def test_noise_read_into_a_command_no_surface_follows_is_warned_about(noise, gain, command, tmp_path, capsys):
    """Pass 47 (a1): psi noise with k_phi = 0 (altitude or climb-rate noise with k_theta = 0) was
    flown without a word: only the logged bank (pitch) command moved, nothing flown."""
    text = BARE + f"[disturbances.sensor_noise]\n{noise}\n[controllers.baseline.gains]\n{gain} = 0.0\n"
    assert _run_text(tmp_path, text) == 0
    k = noise.split(" =")[0]
    err = capsys.readouterr().err
    assert f"disturbances.sensor_noise.{k}: nothing flown here feels it (the baseline reads it through " in err
    assert f"into a {command} command, which {gain} = 0 in the gains flown takes to no surface" in err, err


@pytest.mark.parametrize("inputs,interval", [('["Vt", "alpha"]', "[-15.0, 20.0]"), ('["Vt", "theta"]', "[-90.0, 90.0]")])
def test_an_interval_in_degrees_for_radians_is_refused(inputs, interval, tmp_path, capsys):
    """Pass 47 (a2): alpha's interval written [-15, 20] (degrees; the envelope is 0.61 rad wide) was
    flown as radians: the polynomials saw the input nearly constant."""
    text = BARE + f'[controllers]\nrun = ["acrc"]\n[controllers.acrc]\ninputs = {inputs}\nintervals = [[20.0, 45.0], ' \
        f'{interval}]\n'
    line = one_line(capsys, _run_text(tmp_path, text))
    assert f"intervals[1] = {interval.replace('.0', '')} for " in line and "times as wide as the " in line
    assert "give it in rad, about that range" in line


def test_a_scenarios_own_interval_does_not_blame_the_profiles_chebyshev(tmp_path, capsys):
    """Pass 47 (a3): a scenario's own Vt interval [21, 45] warned that the shipped profile's
    chebyshev.vt_mps changes nothing; the same interval as the profile's said nothing."""
    text = BARE + '[controllers]\nrun = ["acrc"]\n[controllers.acrc]\nintervals = [[21.0, 45.0], [-0.6, 0.6]]\n'
    assert _run_text(tmp_path, text) == 0
    assert "chebyshev" not in capsys.readouterr().err


def test_evaluate_with_the_baseline_alone_says_it_judged_no_retrofit(tmp_path, capsys):
    """Pass 47 (b1): evaluate --controllers baseline flew the baseline, judged nothing (an empty
    verdict table) and exited 0 without a word. A study of the baseline alone is one (its flights
    over the suite); it says that no retrofit was judged."""
    assert cli.main(["evaluate", "--suite", _suite(tmp_path), "--controllers", "baseline", "--workers", "0",
                     "--out", str(tmp_path / "e")]) == 0
    assert "  no retrofit judged: only the baseline flew (--controllers baseline)" in capsys.readouterr().out
    assert "No retrofit was judged: only the baseline flew." in (tmp_path / "e" / "summary.md").read_text()


@pytest.mark.parametrize("link", ["symbolic", "hard", "pipe"])
def test_run_force_keeps_a_users_link_at_a_name_the_run_wrote(link, tmp_path, capsys):
    """Pass 47 (b2): a user's link put at report.html (a symbolic one, or a hard link in place of
    metrics.json) was removed by run --force with the folder."""
    assert _run_text(tmp_path, BARE) == 0
    out = tmp_path / "o"
    keep = tmp_path / "mine.txt"
    keep.write_text("mine")
    name = "report.html" if link == "symbolic" else "metrics.json"
    (out / name).unlink()
    if link == "pipe":                   # (pass 48, b2: a named pipe, a socket: a run writes regular files)
        os.mkfifo(out / name)
    else:
        (out / name).symlink_to(keep) if link == "symbolic" else os.link(keep, out / name)
    capsys.readouterr()
    line = one_line(capsys, _run_text(tmp_path, BARE, "--force"))
    said = "a pipe" if link == "pipe" else f"a {link} link"
    assert f"holds '{name}', {said}" in line and "so it is not replaced" in line
    assert os.path.lexists(out / name) and keep.read_text() == "mine"



# --- the forty-eighth pass -----------------------------------------------------------------------
def test_a_profiles_chebyshev_vt_interval_far_wider_than_the_envelope_is_refused(tmp_path, capsys):
    """Pass 48 (a1): chebyshev.vt_mps = [0, 1000] (42 times the envelope's airspeeds) was given to a
    plug-in as its default interval without a word, where the same in a scenario was refused."""
    ac = _users_uav(tmp_path, lambda t: t.replace("vt_mps = [20.0, 45.0]", "vt_mps = [0.0, 1000.0]"))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "chebyshev.vt_mps = [0.0, 1000.0]: is 42 times as wide as the airspeeds of envelope.speed_kmh" in line


def test_a_path_too_long_for_the_file_system_is_bad_input(tmp_path, capsys):
    """Pass 48 (a2): a 300-byte scenario or aircraft name ended "File name too long (a runtime
    fault ...)", exit 3; the API raised a bare OSError."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    line = one_line(capsys, cli.main(["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft", "b" * 300]))
    assert "File name too long: a name in it is longer than the file system takes (255 bytes)" in line
    assert "runtime fault" not in line
    with pytest.raises(AcrcError, match="File name too long"):
        api.Flight(str(tmp_path / ("a" * 300)))


def test_altitude_noise_an_element_reads_is_not_said_to_change_nothing(tmp_path, capsys):
    """Pass 48 (a3): altitude noise with k_theta = 0 under acrc was said to change nothing ("the
    elements do not read it"); acrc's linear-model error reads the altitude, and its flight moved."""
    text = BARE + '[disturbances.sensor_noise]\naltitude_m = 0.5\n[controllers]\nrun = ["baseline", "acrc"]\n' \
        "[controllers.baseline.gains]\nk_theta = 0.0\n"
    assert _run_text(tmp_path, text) == 0
    assert "sensor_noise.altitude_m" not in capsys.readouterr().err
    assert _run_text(tmp_path, text.replace('["baseline", "acrc"]', '["baseline"]'), "--force") == 0
    assert "sensor_noise.altitude_m: nothing flown here feels it" in capsys.readouterr().err


def test_a_long_aircraft_name_is_told_the_real_limit(tmp_path, capsys):
    """Pass 48 (a4): aircraft = 300 characters was refused "at most 200 characters"; the rule is 64."""
    line = one_line(capsys, _run_text(tmp_path, 'aircraft = "' + "b" * 300 + '"\n' + BARE))
    assert "at most 64 characters" in line and "at most 200" not in line      # (not "200": the tmp path may hold it)


def test_margins_force_for_its_json_alone_is_not_said_to_change_nothing(tmp_path, capsys):
    """Pass 48 (b1): margins --suite ... --out NEW --json EXISTING --force replaced the JSON and
    warned that --force changes nothing (NEW did not exist)."""
    suite = _suite(tmp_path)
    base = ["margins", "--suite", suite, "--controllers", "acrc", "--workers", "0"]
    assert cli.main([*base, "--out", str(tmp_path / "m1"), "--json", str(tmp_path / "m.json")]) == 0
    capsys.readouterr()
    assert cli.main([*base, "--out", str(tmp_path / "m2"), "--json", str(tmp_path / "m.json"), "--force"]) == 0
    assert "changes nothing" not in capsys.readouterr().err
    assert cli.main([*base, "--out", str(tmp_path / "m3"), "--json", str(tmp_path / "n.json"), "--force"]) == 0
    err = capsys.readouterr().err
    assert err.count("--force: ") == 1 and "n.json does not exist, and " in err and "m3 does not exist, so" in err


# --- the forty-ninth pass ------------------------------------------------------------------------
@pytest.mark.parametrize("edit", [("mass_balance", "iyy", "-5.0"), ("mass_balance", "iyy", "0.0"),
                                  ("mass_balance", "emptywt", "-6.614"), ("metrics", "wingarea", "-1.0")])
def test_an_inertia_area_or_empty_weight_no_airframe_has_is_refused_by_name(edit, tmp_path, capsys):
    """Pass 49 (a1, a2): a negative empty weight (offset by the payload) was flown as fine; a
    negative or zero Iyy, a negative wing area, was refused as a trim "outside the flight envelope"."""
    import re as _re

    section, key, value = edit
    ac = Path(_users_uav(tmp_path))
    xml = ac / "bwb_uav" / "bwb_uav.xml"
    text, n = _re.subn(rf'(<{key} unit="[^"]*">)[^<]*', rf"\g<1>{value}", xml.read_text(), count=1)
    assert n == 1
    xml.write_text(text)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"<{section}><{key}> = {float(value):g}: " in line and "flight envelope" not in line


def test_a_sweep_resumed_with_a_controller_flown_whole_nowhere_summarises_it(tmp_path, capsys):
    """Pass 49 (b1): a one-cell sweep whose baseline record was edited to untrimmable crashed the
    resumed worst.md with KeyError: 'baseline' (a traceback, exit 1)."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out, "--controllers", "baseline,acrc") == 0
    cells = out / "cells.jsonl"
    recs = [json.loads(x) for x in cells.read_text().splitlines()]
    base = next(r for r in recs if r["controller"] == "baseline")
    base.update({k: None for k in base if k.startswith(("airspeed_", "alpha_", "altitude_error"))},
                status="untrimmable", reason="x")
    cells.write_text("".join(json.dumps(r) + "\n" for r in recs))
    assert _sweep(tmp_path, out, "--controllers", "baseline,acrc", "--resume") == 0
    assert "Where ACRC helps least" not in (out / "worst.md").read_text()


# --- the fiftieth pass ---------------------------------------------------------------------------
def test_a_margin_stable_up_to_a_declared_end_at_the_aim_meets_it():
    """Pass 50 (a5): gamma 2000 with a declared top of 1e4 allows a factor of 5 (the aim), searched
    to 4.999999995 (kept short of the end by a rounding): "at least 5 (aim 5: not known ... short
    of the aim)", aim_met null."""
    from acrc_jsb.studies import margins

    assert margins._aim([(margins.TARGET_GAIN * (1.0 - 1e-9), True)], margins.TARGET_GAIN) is True
    assert margins._aim([(margins.TARGET_GAIN * 0.99, True)], margins.TARGET_GAIN) is None
    assert margins._aim([(margins.TARGET_GAIN * 0.99, False)], margins.TARGET_GAIN) is False


def test_margins_of_a_plug_in_reads_its_table_in_the_scenario(tmp_path, monkeypatch, capsys):
    """Pass 50 (a3): margins --scenario S --controllers mod:Class refused S's own [controllers."mod:Class"]
    table as "a table for a controller that is not flown or known" (run flew it)."""
    _plugin(tmp_path, monkeypatch, "mg_plug", DECL + "    SETTINGS = {'g': Number(1.0, lo=0.0, hi=10.0)}\n"
            "    LEARNING_RATES = ('g',)\n")
    scen = tmp_path / "p.toml"
    scen.write_text(BARE + '[controllers."mg_plug:E"]\ng = 2.0\n')
    assert cli.main(["margins", "--scenario", str(scen), "--controllers", "mg_plug:E"]) == 0
    assert "not flown or known" not in capsys.readouterr().err
    scen.write_text(BARE + '[controllers."mg_plug:E"]\ng = 20.0\n')          # checked as a flown one's is
    assert "controllers.mg_plug:E.g = 20.0" in one_line(capsys, cli.main(["margins", "--scenario", str(scen),
                                                                         "--controllers", "mg_plug:E"]))


def test_a_plug_ins_own_default_is_named_as_its_declaration(tmp_path, monkeypatch, capsys):
    """Pass 50 (a4): a plug-in whose declared gamma default is 0 was refused as
    "s.toml: controllers.mod:Class.gamma = 0.0", a key the scenario never wrote."""
    _plugin(tmp_path, monkeypatch, "gz_plug", DECL + "    SETTINGS = {'gamma': Number(0.0, lo=0.0, hi=10.0)}\n"
            "    LEARNING_RATES = ('gamma',)\n")
    line = one_line(capsys, _run_text(tmp_path, BARE, "--controllers", "baseline,gz_plug:E"))
    assert "gz_plug:E's declared default (its SETTINGS, not given in " in line and ": gamma = 0" in line
    assert "s.toml: controllers.gz_plug:E.gamma" not in line


# --- the fifty-first sitting: what pass 50 left ---------------------------------------------------
@pytest.mark.parametrize("edit, said", [
    (("ixx", None), "<mass_balance> gives no <ixx>, which JSBSim reads as 0: the roll moment of inertia is nothing"),
    (("iyy", "1e-9"), "<mass_balance><iyy>: the pitch moment of inertia, 1.36e-09 kg m2 as loaded, is a radius"),
    (("wingarea", None), "<metrics> gives no <wingarea>, which JSBSim reads as 0, where a wing that flies has one"),
    (("wingarea", "1e-9"), "<metrics>: a wing area of 9.29e-11 m2 against a span of 3 m and a chord of 0.75 m"),
    (("chord", None), "<metrics> gives no <chord>, which JSBSim reads as 0, where a wing that flies has one"),
    (("ixx", "twice"), "<mass_balance><ixx> is given 2 times: JSBSim reads the first and ignores the rest")])
def test_an_inertia_or_wing_left_out_tiny_or_given_twice_is_refused_by_name(edit, said, tmp_path, capsys):
    """Pass 50 (left): an <ixx> or <wingarea> left out of the XML (JSBSim reads 0), or 1e-9, was
    refused as a trim "outside the flight envelope"; a second, negative <ixx> after the first was
    ignored in silence (JSBSim reads the first)."""
    import re as _re

    key, value = edit
    ac = Path(_users_uav(tmp_path))
    xml = ac / "bwb_uav" / "bwb_uav.xml"
    pattern = rf'<{key} unit="[^"]*">[^<]*</{key}>'
    if value is None:
        text, n = _re.subn(pattern, "", xml.read_text(), count=1)
    elif value == "twice":
        text, n = _re.subn(pattern, lambda m: m.group(0) + f'<{key} unit="SLUG*FT2">-5</{key}>', xml.read_text(),
                           count=1)
    else:
        text, n = _re.subn(rf'(<{key} unit="[^"]*">)[^<]*', rf"\g<1>{value}", xml.read_text(), count=1)
    assert n == 1
    xml.write_text(text)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"]))
    assert said in line and "flight envelope" not in line


def test_the_least_size_judges_the_loaded_model_not_its_elements():
    """A model with no <ixx> of its own whose point masses give one (JSBSim's F450, J246) is no slip;
    the bound is a thousandth of the airframe's size, far below JSBSim's own stock models."""
    from acrc_jsb.errors import AircraftError
    from acrc_jsb.sim.model_checks import LEAST_OF_REFERENCE, check_loaded

    check_loaded("m.xml", 10.0, np.eye(3), 1.0, 2.0, 0.5)                 # k = 0.32 m on a 2 m airframe
    edge = (2.0 * LEAST_OF_REFERENCE) ** 2 * 10.0                          # k exactly a thousandth of 2 m
    check_loaded("m.xml", 10.0, np.diag([edge, edge, 1.5 * edge]), 1.0, 2.0, 0.5)
    with pytest.raises(AircraftError, match="<mass_balance><izz>"):
        check_loaded("m.xml", 10.0, np.diag([1.0, 1.0, edge * 0.99]), 1.0, 2.0, 0.5)
    with pytest.raises(AircraftError, match="<metrics><wingspan>: the wing's span is 0 m"):
        check_loaded("m.xml", 10.0, np.eye(3), 1.0, 0.0, 0.5)
    check_loaded("m.xml", 10.0, np.eye(3), 1.0 * LEAST_OF_REFERENCE, 2.0, 0.5)
    with pytest.raises(AircraftError, match="of span x chord, outside 0.001 to 1000"):
        check_loaded("m.xml", 10.0, np.eye(3), 0.99 * LEAST_OF_REFERENCE, 2.0, 0.5)


def test_an_inertia_tensor_no_body_has_is_refused_or_warned(tmp_path, capsys):
    """Pass 51 (a2): an <ixz> of 1e6 slug ft2 beside an Ixx of 5.7 (a tensor that is not positive
    definite) trimmed with 22.5 deg of aileron and flew "ok"; an Izz of 100 beside Ixx + Iyy = 13
    (no rigid body) flew "ok" in silence. The first is refused; the second, which some of JSBSim's
    own models do by up to 19%, is warned about once."""
    from acrc_jsb.errors import AircraftError
    from acrc_jsb.sim import model_checks as JA

    J = np.array([[5.0, 0.0, -8.0], [0.0, 7.0, 0.0], [-8.0, 0.0, 9.0]])     # det < 0: not positive definite
    with pytest.raises(AircraftError, match=r"is not positive definite \(a principal moment of -"):
        JA.check_loaded("m.xml", 10.0, J, 1.0, 2.0, 0.5)
    JA._TRIANGLE_WARNED.discard("t.xml")
    for _ in range(2):
        JA.check_loaded("t.xml", 10.0, np.diag([1.0, 1.0, 2.0]), 1.0, 2.0, 0.5)     # a flat body: at the edge
    assert capsys.readouterr().err == ""
    for _ in range(2):
        JA.check_loaded("t.xml", 10.0, np.diag([1.0, 1.0, 3.0]), 1.0, 2.0, 0.5)
    err = capsys.readouterr().err
    assert err.count("break the triangle inequality: the largest exceeds the other two together by 50%") == 1
    ac = Path(_users_uav(tmp_path))
    xml = ac / "bwb_uav" / "bwb_uav.xml"
    text = xml.read_text()
    assert '<ixz unit="SLUG*FT2">0.0' in text
    xml.write_text(text.replace('<ixz unit="SLUG*FT2">0.0', '<ixz unit="SLUG*FT2">1e6'))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", str(ac), "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "<mass_balance>: the inertia tensor as JSBSim loads the model" in line and "not positive definite" in line


@pytest.mark.parametrize("stock", ["F450", "J246"])
def test_a_stock_model_whose_point_masses_give_its_inertia_is_not_refused_for_it(stock, capsys):
    """F450 and J246 give no <ixx>, <iyy>, <izz>: their point masses do. They trim nowhere here (a
    quadcopter, a rocket), as before; what is said is the trim, not their inertia."""
    assert cli.main(["trim", "--aircraft", stock, "--altitude-m", "200", "--speed-kmh", "120"]) == 2
    err = capsys.readouterr().err.splitlines()     # (J246's warning of no <emptywt> before it: the CLI's own)
    assert len(err) == 1 + (stock == "J246") and err[-1].startswith("acrc-jsb: error: ")
    assert "moment of inertia" not in err[-1] and "JSBSim finds no steady level flight there" in err[-1]


# --- the fifty-first pass ------------------------------------------------------------------------
ZERO_RATE = DECL + "    SETTINGS = {'gamma': Number(0.0, lo=0.0, hi=10.0)}\n    LEARNING_RATES = ('gamma',)\n"


def test_a_plug_ins_zero_default_rate_given_over_the_file_is_judged_as_given(tmp_path, monkeypatch, capsys):
    """Pass 51 (a1): with a plug-in whose declared gamma is 0, evaluate --set 'mod:E.gamma=0' was
    blamed on the scenario file (which holds no such key), and --set 'mod:E.gamma=5' was refused as
    the declaration's 0 (the file was judged before the --set was laid over it); the API's
    settings the same."""
    from acrc_jsb import api
    from acrc_jsb.errors import ScenarioError

    _plugin(tmp_path, monkeypatch, "zr_plug", ZERO_RATE)
    suite = _suite(tmp_path)
    base = ["evaluate", "--suite", suite, "--controllers", "baseline,zr_plug:E", "--workers", "0"]
    line = one_line(capsys, cli.main([*base, "--out", str(tmp_path / "e0"), "--set", "zr_plug:E.gamma=0"]))
    assert line.startswith("acrc-jsb: error: --set (over ") and "controllers.zr_plug:E.gamma = 0.0: every learning" \
        in line
    assert not (tmp_path / "e0").exists()
    assert cli.main([*base, "--out", str(tmp_path / "e5"), "--set", "zr_plug:E.gamma=5"]) in (0, 1)
    assert "declared default" not in capsys.readouterr().err
    assert "declared default (its SETTINGS" in one_line(capsys, cli.main([*base, "--out", str(tmp_path / "e9")]))
    scen = str(tmp_path / "s.toml")
    with pytest.raises(ScenarioError, match=r"^api.Flight settings \(over .*controllers.zr_plug:E.gamma = 0.0"):
        api.Flight(scen, controllers=["baseline", "zr_plug:E"], settings={"zr_plug:E": {"gamma": 0.0}})
    api.Flight(scen, controllers=["baseline", "zr_plug:E"], settings={"zr_plug:E": {"gamma": 5.0}})
    with pytest.raises(ScenarioError, match="declared default"):
        api.Flight(scen, controllers=["baseline", "zr_plug:E"])


def test_a_marker_that_is_a_folder_is_named_so(tmp_path, capsys):
    """Pass 51 (b1): a folder standing at .acrc-jsb was reported as "no .acrc-jsb in it" by
    run --force, sweep --resume and sweep --force (a link there was named as one)."""
    from acrc_jsb.outputs import results as R

    scen = _short(tmp_path)
    out = tmp_path / "r"
    assert cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(out)]) == 0
    (out / R.MARKER).unlink()
    (out / R.MARKER).mkdir()
    capsys.readouterr()
    line = one_line(capsys, cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(out), "--force"]))
    assert f"its {R.MARKER} is a folder, not the marker file this tool writes" in line
    sw = tmp_path / "sw"
    assert _sweep(tmp_path, sw) == 0
    (sw / R.MARKER).unlink()
    (sw / R.MARKER).mkdir()
    capsys.readouterr()
    for flag in ("--resume", "--force"):
        line = one_line(capsys, _sweep(tmp_path, sw, flag))
        assert f"{flag}: is a folder, not the marker file this tool writes" in line
    assert f"its {R.MARKER} is a folder, not the marker file" in one_line(capsys, _sweep(tmp_path, sw))
    assert (sw / "cells.jsonl").is_file() and (sw / R.MARKER).is_dir()


def test_a_study_whose_model_fails_in_mid_flight_exits_3_with_its_records(tmp_path, capsys):
    """Left from pass 50: a model part failing in mid-flight in a study was recorded "failed" per
    flight and the study exited 0 (or 1, as harm); run's 3 said it was the model's. A sweep and an
    evaluation now exit 3 with one line, their records and summaries written."""
    ac = _gated_uav(tmp_path, 6)
    scen = tmp_path / "s.toml"
    scen.write_text(f'aircraft_dir = "{ac}"\n' + BARE.replace("duration_s = 2.0", "duration_s = 8.0") +
                    '[controllers]\nrun = ["baseline", "acrc"]\n')
    out = tmp_path / "sw"
    status = cli.main(["sweep", "--scenario", str(scen), *GRID, "--workers", "0", "--out", str(out)])
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith("acrc-jsb: error: ")]
    assert status == 3 and len(err) == 1, err
    assert "JSBSim cannot evaluate this model as it runs" in err[0] and "flights of baseline, acrc failed so" in err[0]
    assert (out / "cells.jsonl").is_file() and (out / "worst.md").is_file()
    (tmp_path / "g.toml").write_text('name = "g"\n[[scenarios]]\nscenario = "s.toml"\nvariants = ["calm"]\n')
    ev = tmp_path / "ev"
    status = cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline,acrc",
                       "--workers", "0", "--out", str(ev)])
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith("acrc-jsb: error: ")]
    assert status == 3 and len(err) == 1 and "a fault of the aircraft model" in err[0], err
    assert (ev / "summary.md").is_file()


# --- the fifty-second pass -----------------------------------------------------------------------
def _moved_out(ac, section):
    """The UAV's ``<section>`` moved out to a file of its own (``<section file="sec"/>``)."""
    import re as _re

    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    text = xml.read_text()
    m = _re.search(rf"<{section}>.*?</{section}>", text, _re.S)
    (xml.parent / "sec.xml").write_text('<?xml version="1.0"?>\n' + m.group(0) + "\n")
    xml.write_text(text.replace(m.group(0), f'<{section} file="sec"/>'))
    return xml.parent / "sec.xml"


@pytest.mark.parametrize("section, old, new, said", [
    ("mass_balance", '<emptywt unit="LBS">', '<emptywt unit="LBS">-10" x="', "sec.xml: <mass_balance><emptywt> = -10"),
    ("mass_balance", '<ixx unit="SLUG*FT2">5.7046</ixx>', '<ixx unit="SLUG*FT2">5.7046</ixx><ixx unit="SLUG*FT2">1'
     '</ixx>', "sec.xml: <mass_balance><ixx> is given 2 times: JSBSim reads the first"),
    ("mass_balance", '<ixx unit="SLUG*FT2">5.7046', '<ixx unit="SLUG*FT2">-5.7046',
     "sec.xml: <mass_balance><ixx> = -5.7046: the roll moment of inertia must be above 0"),
    ("metrics", '<chord unit="FT">2.4606</chord>', '<chord unit="FT">2.4606</chord><chord unit="FT">0.5</chord>',
     "sec.xml: <metrics><chord> is given 2 times")])
def test_a_section_moved_out_to_its_own_file_is_checked_there(section, old, new, said, tmp_path, capsys):
    """Pass 52 (a1, a2): with <mass_balance file="mb"/>, a negative empty weight flew, an <ixx> or
    <chord> given twice changed nothing in silence, and a negative <ixx> was said to be "left out"
    in the main XML."""
    ac = _users_uav(tmp_path)
    sec = _moved_out(ac, section)
    text = sec.read_text()
    assert old in text
    if "emptywt" in old:               # -10 lbs offset by a heavier payload, as the tester flew it
        import re as _re

        text = _re.sub(r'<emptywt unit="LBS">[^<]*', '<emptywt unit="LBS">-10', text)
        text = _re.sub(r'(<weight unit="LBS">)[^<]*', r"\g<1>126.0", text)
    else:
        text = text.replace(old, new, 1)
    sec.write_text(text)
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert said in line and "left out" not in line


@pytest.mark.parametrize("old, new, said", [
    ('<ixz unit="SLUG*FT2">0.0</ixz>', '<ixz unit="SLUG*FT2">0.0</ixz><ixz unit="SLUG*FT2">3.0</ixz>',
     "<mass_balance><ixz> is given 2 times: JSBSim reads the first"),
    ('<location name="AERORP" unit="IN">', '<location name="AERORP" unit="IN"><x>60</x><y>0</y><z>0</z></location>'
     '<location name="AERORP" unit="IN">', '<metrics><location name="AERORP"> is given 2 times: JSBSim reads the last'),
    ("<pointmass name=\"payload\">", "<pointmass name=\"payload\"><weight unit=\"LBS\">60.0</weight>",
     '<mass_balance><pointmass name="payload"><weight> is given 2 times')])
def test_any_mass_or_geometry_element_given_twice_is_refused(old, new, said, tmp_path, capsys):
    """Pass 52 (a3): a second <ixz>, <ixy>, point-mass <weight>, CG <x> or AERORP changed nothing, in
    silence (byte-identical trims); only the moments, the empty weight and the wing had been judged."""
    def edit(text):
        assert old in text
        return text.replace(old, new, 1)
    assert said in _trim_line(capsys, _edited_xml(tmp_path, edit))


def test_no_stock_model_is_refused_for_an_element_given_twice_or_a_size():
    """JSBSim's own models (their sections moved out, as F450's are, included) pass the XML checks;
    J246 alone gives no <emptywt> (its point masses weigh it)."""
    import jsbsim

    from acrc_jsb.sim.model_checks import check_physical

    from acrc_jsb.errors import AircraftError

    folder = Path(jsbsim.get_default_root_dir()) / "aircraft"
    names = [n for n in sorted(p.name for p in folder.iterdir()) if n != "blank" and (folder / n / f"{n}.xml").is_file()]
    lacking = [n for n in names if "emptywt" in check_physical(folder / n / f"{n}.xml").absent]
    assert lacking == ["J246"] and len(names) > 50
    # blank, JSBSim's template in its first format (<METRICS>, <UNDERCARRIAGE>, ...), does not load
    with pytest.raises(AircraftError, match=r"<METRICS>: JSBSim reads no such element at the top of a model"):
        check_physical(folder / "blank" / "blank.xml")


def test_an_empty_weight_left_out_is_warned_about_with_the_weight_flown(tmp_path, capsys):
    """Pass 52 (a4): no <emptywt> flew the 55 kg airframe at 5 kg (its payload and fuel) in silence."""
    ac = _users_uav(tmp_path)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    import re as _re

    xml.write_text(_re.sub(r"<emptywt[^>]*>[^<]*</emptywt>", "", xml.read_text(), count=1))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    err = capsys.readouterr().err
    assert err.count("<mass_balance> gives no <emptywt>, which JSBSim reads as 0: the aircraft weighs its point "
                     "masses and fuel alone (5 kg)") == 1


@pytest.mark.parametrize("old, new, said", [
    ('<wingspan unit="FT">9.8425', '<wingspan unit="FT">5000', "a slip of units or digits in <ixx>, in "
     "<metrics><wingspan>"),
    ('<chord unit="FT">2.4606', '<chord unit="FT">0.0001', "outside 0.001 to 1000 (JSBSim's stock models have 0.047 "
     "to 9.3): a slip of units or digits in <wingarea>, <wingspan> or <chord>"),
    ('<ixx unit="SLUG*FT2">5.7046', '<ixx unit="SLUG*FT2">1e12', "<mass_balance><ixx>: the roll moment of inertia, "
     "1.36e+12 kg m2 as loaded"),
    ('<wingarea unit="FT2">23.6806', '<wingarea unit="FT2">2000', "though the profile's [envelope] holds this "
     "condition")])
def test_a_size_out_of_all_proportion_names_its_fields_or_the_model(old, new, said, tmp_path, capsys):
    """Pass 52 (a5): a span of 5000 ft was blamed on <ixx> alone; a chord of 1e-4 ft, an Ixx of 1e12,
    a wing area of 85 x span x chord were trims "outside the flight envelope", at the design point
    the profile's envelope holds."""
    def edit(text):
        assert old in text
        return text.replace(old, new, 1)
    line = _trim_line(capsys, _edited_xml(tmp_path, edit))
    assert said in line and "outside the flight envelope" not in line


def test_a_resumed_sweep_refuses_a_folder_at_a_heat_maps_name_before_flying(tmp_path, capsys):
    """Pass 52 (b1): sweep --resume with a user's folder at heatmap_rms_acrc.png flew the missing
    cell, then exited 3 naming the tool's temporary file; --force refused it before flying."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out, "--controllers", "baseline,acrc") == 0
    lines = (out / "cells.jsonl").read_text().splitlines()
    (out / "cells.jsonl").write_text(lines[0] + "\n")
    (out / "heatmap_rms_acrc.png").unlink()
    (out / "heatmap_rms_acrc.png").mkdir()
    capsys.readouterr()
    line = one_line(capsys, _sweep(tmp_path, out, "--controllers", "baseline,acrc", "--resume"))
    assert "heatmap_rms_acrc.png: --resume: is a folder, not a file this study writes" in line
    assert len((out / "cells.jsonl").read_text().splitlines()) == 1


def test_a_set_that_cannot_be_renamed_into_place_leaves_nothing_behind(tmp_path):
    """Pass 52 (b2): a folder at one name of a study's set of summaries left three .acrc-part files
    (the next --resume said a study "died"), and the error named a temporary file."""
    from acrc_jsb.outputs import results as R

    (tmp_path / "a.md").write_text("old")
    (tmp_path / "b.png").mkdir()
    with pytest.raises(IsADirectoryError) as info:
        with R.one_set():
            R.replace_text(tmp_path / "a.md", "new")
            R.replace_text(tmp_path / "b.png", "new")
    assert info.value.filename == str(tmp_path / "b.png")
    assert (tmp_path / "a.md").read_text() == "old" and (tmp_path / "b.png").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.md", "b.png"]


# --- the fifty-third pass ------------------------------------------------------------------------
def _edited_xml(tmp_path, edit):
    ac = _users_uav(tmp_path)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(edit(xml.read_text()))
    return ac


def _trim_line(capsys, ac):
    return one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))


def test_a_moved_out_section_with_inline_children_is_judged_merged(tmp_path, capsys):
    """Pass 53 (a1): <mass_balance file="mb"> that kept its inline children: JSBSim merges the two,
    reads the inline <ixx> and ignores the file's, and counts the point mass twice; nothing was said."""
    import re as _re

    def edit(text):
        m = _re.search(r"<mass_balance>.*?</mass_balance>", text, _re.S)
        (tmp_path / "ac" / "bwb_uav" / "mb.xml").write_text('<?xml version="1.0"?>\n' + m.group(0))
        return text.replace("<mass_balance>", '<mass_balance file="mb">', 1)
    line = _trim_line(capsys, _edited_xml(tmp_path, edit))
    assert "mb.xml (with the <mass_balance> children written in bwb_uav.xml itself): <mass_balance><ixx> is given " \
        "2 times" in line


@pytest.mark.parametrize("what, said", [("mass_balance", "<mass_balance> is given 2 times: JSBSim reads the first"),
                                        ("metrics", "<metrics> is given 2 times: JSBSim reads the first"),
                                        ("system", '<system file="normally_aspirated_engine"> is given 2 times')])
def test_a_section_or_a_system_file_given_twice_is_refused(what, said, tmp_path, capsys):
    """Pass 53 (a2): a second <mass_balance> or <metrics> (JSBSim reads the first), or one
    <system file> twice (byte-identical flights), was accepted in silence."""
    import re as _re

    def edit(text):
        m = _re.search(r'<system file="normally_aspirated_engine"/>' if what == "system" else
                       rf"<{what}>.*?</{what}>", text, _re.S)
        return text.replace(m.group(0), m.group(0) + "\n" + m.group(0), 1)
    assert said in _trim_line(capsys, _edited_xml(tmp_path, edit))


def test_a_loaded_check_names_the_file_the_section_is_in(tmp_path, capsys):
    """Pass 53 (a3): an <ixx> of 1e-4 in a moved-out mb.xml was refused naming bwb_uav.xml."""
    ac = _users_uav(tmp_path)
    sec = _moved_out(ac, "mass_balance")
    sec.write_text(sec.read_text().replace('<ixx unit="SLUG*FT2">5.7046', '<ixx unit="SLUG*FT2">0.0001'))
    line = _trim_line(capsys, ac)
    assert line.startswith(f"acrc-jsb: error: {sec}: <mass_balance><ixx>: the roll moment of inertia")


def test_a_moment_left_out_that_point_masses_barely_give_is_called_left_out(tmp_path, capsys):
    """Pass 53 (a4): no <izz> beside a point mass at the CG (1.79e-30 kg m2 as loaded) was called a
    slip of units or digits in <izz>, which the file does not have."""
    import re as _re

    line = _trim_line(capsys, _edited_xml(tmp_path, lambda t: _re.sub(r"<izz[^>]*>[^<]*</izz>", "", t, count=1)))
    assert "<mass_balance> gives no <izz>, which JSBSim reads as 0, and its point masses add " in line
    assert "slip of units" not in line


def test_negative_fuel_in_a_tank_is_refused(tmp_path, capsys):
    """Pass 53 (a5): <contents> = -4.409 lbs was flown (as an empty tank: JSBSim clamps it), no word."""
    ac = _edited_xml(tmp_path, lambda t: t.replace('<contents unit="LBS">4.409', '<contents unit="LBS">-4.409'))
    assert "<propulsion><tank> 0: <contents> = -4.409: no tank holds less than none" in _trim_line(capsys, ac)


def test_an_elevator_stop_within_the_trim_deflection_is_refused(tmp_path, capsys):
    """Pass 53 (a6): surfaces.limit_deg = 0.001, inside the trim's 0.083 deg, froze acrc's elevator as
    saturated from t = 0 (freeze_when_saturated): it flew as the baseline, in silence."""
    ac = _users_uav(tmp_path, lambda t: re.sub(r"(?m)^limit_deg = .*$", "limit_deg = 0.001", t))
    line = one_line(capsys, _run_text(tmp_path, f'aircraft_dir = "{ac}"\n' + BARE +
                                      '[controllers]\nrun = ["baseline", "acrc"]\n'))
    assert "profile.toml: surfaces.limit_deg = 0.001: the elevator's stop is within its trim deflection" in line
    assert _run_text(tmp_path, f'aircraft_dir = "{ac}"\n' + BARE + '[controllers]\nrun = ["baseline", "acrc"]\n'
                     "[controllers.acrc]\nfreeze_when_saturated = false\n") == 0


def test_a_gusts_parts_after_the_flight_are_warned_about(tmp_path, capsys):
    """Pass 53 (a7): a gust at 8 s rising for 60 s in a 10 s flight flew byte-identically with
    steady_s = 600, fall_s = 60 or steady_s = 2, fall_s = 1, and nothing was said."""
    gust = "[disturbances.gust]\ntime_s = 1.0\nmagnitude_mps = 2.0\nrise_s = 5\nsteady_s = 9\nfall_s = 3\n"
    assert _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n' + gust) == 0
    err = capsys.readouterr().err
    assert "disturbances.gust.steady_s = 9: the gust's steady part would begin at t = 6 s, after the flight ends " \
        "(2 s), so it changes nothing" in err and "disturbances.gust.fall_s = 3" in err
    assert _run_text(tmp_path, BARE + '[controllers]\nrun = ["baseline"]\n' +
                     gust.replace("rise_s = 5", "rise_s = 0.5"), "--force") == 0
    err = capsys.readouterr().err
    assert "steady_s" not in err and "disturbances.gust.fall_s = 3: the gust's fall would begin at t = 10.5 s" in err


def test_a_sweep_cell_whose_model_fails_as_it_starts_exits_3(tmp_path, capsys):
    """Pass 53 (b1): a part switched on above 900 ft failed the 300 m cells as their initial
    conditions were set: recorded "failed", and the sweep exited 0 in silence (in mid-flight, 3)."""
    ac = _probe_uav(tmp_path, system_extra=(
        '\n  <channel name="gatectl"><switch name="fcs/gate"><default value="0"/><test value="1">'
        'position/h-sl-ft GE 900</test></switch></channel>\n  <channel name="late" execute="fcs/gate">'
        '<fcs_function name="fcs/gated-out"><function><product><property>fcs/undefined-late</property><value>2'
        '</value></product></function></fcs_function></channel>'))
    prof = Path(ac) / "bwb_uav" / "profile.toml"
    prof.write_text(prof.read_text().replace('[engine.set]\n"fcs/probe-norm" = 1.0\n', ""))
    scen = _short(tmp_path)
    status = cli.main(["sweep", "--scenario", str(scen), "--aircraft-dir", ac, "--altitude-m", "200:300:2",
                       "--speed-kmh", "120:120:1", "--workers", "0", "--out", str(tmp_path / "sw")])
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith("acrc-jsb: error: ")]
    assert status == 3 and len(err) == 1, err
    assert "JSBSim cannot evaluate this model as it runs (as its initial conditions are set" in err[0]
    assert "a fault of the aircraft model, not of the controllers: 1 flight of baseline failed so" in err[0]


# --- the fifty-fourth pass -----------------------------------------------------------------------
@pytest.mark.parametrize("old, new, said", [
    ('<system file="normally_aspirated_engine"/>', '<system file="normally_aspirated_engine"/><system '
     'file="normally_aspirated_engine.xml"/>', "is given 2 times (as 'normally_aspirated_engine', "
     "'normally_aspirated_engine.xml'): JSBSim loads the file once for each and runs its parts that many times over"),
    ('<contents unit="LBS">4.409</contents>', '<contents unit="LBS">4.409</contents><contents unit="LBS">-100'
     '</contents>', "<propulsion><tank> 0: <contents> is given 2 times: JSBSim reads the first"),
    ("<htailarea ", "<htailareaa ", "<metrics><htailareaa>: JSBSim reads no such element there"),
    ('<ixz unit="SLUG*FT2">0.0</ixz>', '<ixz unit="SLUG*FT2">0.0</ixz><ixxx unit="SLUG*FT2">50</ixxx>',
     "<mass_balance><ixxx>: JSBSim reads no such element there"),
    ('name="AERORP"', 'name="aerorp"', '<metrics><location name="aerorp">: JSBSim reads the locations named AERORP, '
     "EYEPOINT, VRP only (case counts)"),
    ('<htailarea unit="FT2">3.2292', '<htailarea unit="FT2">-3.2292', "<metrics><htailarea> = -3.2292: the "
     "horizontal tail's area must be at least 0")])
def test_what_jsbsim_never_reads_or_reads_once_is_refused(old, new, said, tmp_path, capsys):
    """Pass 54 (a1, a3, a4): one system file under two spellings (loaded and run twice: the trim
    moved), a tank's <contents> twice (the second, -100, never judged), a misspelt <htailareaa> or
    <ixxx>, a location "aerorp", a negative tail area: each accepted in silence."""
    def edit(text):
        assert old in text
        return text.replace(old, new, 1).replace("</htailarea>", "</htailareaa>" if new == "<htailareaa " else
                                                 "</htailarea>", 1)
    line = _trim_line(capsys, _edited_xml(tmp_path, edit))
    assert said in line


def test_an_elevator_stop_within_the_starts_trim_is_refused(tmp_path, capsys):
    """Pass 54 (a5): limit_deg = 0.3 above the design trim's 0.083 deg but within the 3.3 deg a
    start at 0.75 of the design speed trims to: acrc flew held off (a 60th of its adaptation)."""
    ac = _users_uav(tmp_path, lambda t: re.sub(r"(?m)^limit_deg = .*$", "limit_deg = 0.3", t))
    slow = BARE.replace("speed_factor_of_design = 1.0", "speed_factor_of_design = 0.75")
    line = one_line(capsys, _run_text(tmp_path, f'aircraft_dir = "{ac}"\n' + slow +
                                      '[controllers]\nrun = ["baseline", "acrc"]\n'))
    assert "surfaces.limit_deg = 0.3: the elevator's stop is within its trim deflection where the flight starts" in line
    assert _run_text(tmp_path, f'aircraft_dir = "{ac}"\n' + BARE + '[controllers]\nrun = ["baseline", "acrc"]\n') == 0


@pytest.mark.parametrize("command", ["margins", "tune"])
def test_an_empty_controllers_list_is_told_an_example_the_command_takes(command, capsys):
    """Pass 54 (a6): margins --controllers '' said "such as baseline", which margins refuses."""
    line = one_line(capsys, cli.main([command, "--controllers", ""]))
    assert "such as acrc,nn" in line and "baseline" not in line


def test_a_gust_direction_part_a_billionth_of_the_largest_is_refused(tmp_path, capsys):
    """Pass 54 (a7): direction = [1e-20, 0, -1] flew byte-identically to [0, 0, -1], in silence."""
    text = BARE + "[disturbances]\ngust = { time_s = 1.0, magnitude_mps = 5.0, direction = [1e-20, 0.0, -1.0] }\n"
    line = one_line(capsys, _run_text(tmp_path, text))
    assert "disturbances.gust.direction = [1e-20, 0.0, -1.0]: direction[0] = 1e-20 is under a billionth" in line


# --- the fifty-fifth pass ------------------------------------------------------------------------
def test_one_system_file_by_an_absolute_path_or_a_hard_link_is_one(tmp_path, capsys):
    """Pass 55 (a1): normally_aspirated_engine beside its absolute path in the repository's systems/,
    or beside a hard link to it, was loaded and run twice (the flight moved), in silence."""
    from acrc_jsb.sim import airframe as AF

    absolute = str(AF.REPO_SYSTEMS / "normally_aspirated_engine.xml")
    line = _trim_line(capsys, _edited_xml(tmp_path, lambda t: t.replace(
        '<system file="normally_aspirated_engine"/>', f'<system file="normally_aspirated_engine"/><system '
        f'file="{absolute}"/>', 1)))
    assert "is given 2 times (as 'normally_aspirated_engine', " in line
    ac = tmp_path / "linked"
    shutil.copytree(tmp_path / "ac", ac)
    systems = ac / "bwb_uav" / "Systems"
    systems.mkdir()
    shutil.copy(AF.REPO_SYSTEMS / "normally_aspirated_engine.xml", systems)
    os.link(systems / "normally_aspirated_engine.xml", systems / "nae3.xml")
    xml = ac / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace(f'<system file="{absolute}"/>', '<system file="nae3"/>'))
    assert "is given 2 times (as 'normally_aspirated_engine', 'nae3')" in _trim_line(capsys, str(ac))


@pytest.mark.parametrize("old, new, said", [
    ('<location name="CG" unit="IN">', '<location name="cg" unit="IN"><x>41.34</x><y>0</y><z>0</z></location>'
     '<location name="CG" unit="IN">', '<mass_balance><location name="cg">: JSBSim reads the mass balance\'s location '
     "named CG only"),
    ('<pointmass name="payload">', '<pointmass name="payload"><colour>red</colour>',
     "<mass_balance><pointmass><colour>: JSBSim reads no such element in a point mass")])
def test_what_the_mass_balance_never_reads_is_refused(old, new, said, tmp_path, capsys):
    """Pass 55 (a2): a location "cg" beside the CG, a <colour> in a point mass: each flew
    byte-identically, in silence."""
    def edit(text):
        assert old in text
        return text.replace(old, new, 1)
    assert said in _trim_line(capsys, _edited_xml(tmp_path, edit))


def test_a_spin_up_too_small_to_trim_after_is_named(tmp_path, capsys):
    """Pass 55 (a5): engine.spin_up_throttle = 0.001 failed the trim, blamed on the XML and the
    model's weight, geometry or engine; 0.3 trims."""
    ac = _users_uav(tmp_path, lambda t: re.sub(r"(?m)^spin_up_throttle = .*$", "spin_up_throttle = 0.001", t))
    line = _trim_line(capsys, ac)
    assert "profile.toml: engine.spin_up_throttle = 0.001: the trim at altitude_m = 200, airspeed_kmh = 120 finds " \
        "no steady level flight after a spin-up at this throttle, though it finds one after a spin-up at 0.3" in line


@pytest.mark.parametrize("argv, said", [
    (["tune", "--controllers", "ACRC"], "did you mean 'acrc'? allowed: acrc, nn or both (the tuning grid"),
    (["margins", "--controllers", "Baseline"], "unknown controller; allowed: acrc, nn or module:Class of an element"),
    (["margins", "--controllers", "baseline,acrc"], "the baseline is the reference, not an adaptive element"),
    (["run", "--scenario", "nominal", "--controllers", "ACRC"], "did you mean 'acrc'? allowed: baseline, acrc, nn")])
def test_an_unknown_controller_is_told_what_the_command_takes(argv, said, capsys):
    """Pass 55 (a6): tune and margins offered "baseline" (which they refuse) among the allowed names;
    'ACRC' got no "did you mean 'acrc'"."""
    line = one_line(capsys, cli.main(argv))
    assert said in line
    if argv[0] != "run":
        assert "allowed: baseline" not in line


# --- the fifty-sixth pass ------------------------------------------------------------------------
@pytest.mark.parametrize("form, said", [
    ('<form shape="sphere"><radius unit="FT">1</radius><length unit="FT">5</length></form>',
     '<form shape="sphere"><length>: a sphere reads radius only'),
    ('<form shape="tube"><radius unit="FT">1</radius><length unit="FT">2</length><foo/></form>',
     '<form shape="tube"><foo>: a tube reads radius and length only'),
    ('<form shape="sphere"><radius unit="FT">-1</radius></form>', '<form shape="sphere"><radius> = -1: must be above 0'),
    ('<form shape="tube"></form>', '<form shape="tube"><radius> = 0 (left out, read as 0): must be above 0'),
    ('<form shape="tube"><radius unit="FT">1</radius><length unit="FT">-3</length></form>',
     '<form shape="tube"><length> = -3: must be at least 0')])
def test_a_point_mass_form_is_judged_as_jsbsim_reads_it(form, said, tmp_path, capsys):
    """Pass 56 (a1, a2): a sphere's <length>, a <foo/> in a tube, a negative radius (squared by
    JSBSim: flown as +1) and a form of no size (byte-identical to none) were accepted in silence."""
    line = _trim_line(capsys, _edited_xml(tmp_path, lambda t: t.replace("</pointmass>", form + "</pointmass>", 1)))
    assert said in line


def test_a_sphere_form_of_a_size_is_flown(tmp_path, capsys):
    ac = _edited_xml(tmp_path, lambda t: t.replace(
        "</pointmass>", '<form shape="sphere"><radius unit="FT">1</radius></form></pointmass>', 1))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0


def test_a_radius_of_gyration_a_point_mass_spoils_names_the_point_masses(tmp_path, capsys):
    """Pass 56 (a3): a payload of 1e9 lbs was blamed on <ixx> and <wingspan> alone."""
    line = _trim_line(capsys, _edited_xml(tmp_path, lambda t: re.sub(
        r'<weight unit="LBS">[^<]*</weight>', '<weight unit="LBS">1e9</weight>', t, count=1)))
    assert "a slip of units or digits in <ixx>, in <metrics><wingspan>, or in the 4.54e+08 kg it turns on: the point " \
        "masses' <weight> 4.54e+08 kg" in line


def test_two_system_files_a_link_tells_apart_are_two(tmp_path, capsys):
    """Pass 56 (a4): 'x' and 'lnk/../x', where lnk is a link into Systems/sub, are two files (JSBSim
    loads both), refused as one given twice: normpath had dropped 'lnk/..' as text."""
    from acrc_jsb.sim import airframe as AF

    ac = _edited_xml(tmp_path, lambda t: t.replace('<system file="normally_aspirated_engine"/>',
                                                   '<system file="normally_aspirated_engine"/><system '
                                                   'file="lnk/../normally_aspirated_engine"/>', 1))
    folder = Path(ac) / "bwb_uav"
    (folder / "Systems" / "sub").mkdir(parents=True)
    (folder / "lnk").symlink_to("Systems/sub")
    shutil.copy(AF.REPO_SYSTEMS / "normally_aspirated_engine.xml", folder)
    (folder / "Systems" / "normally_aspirated_engine.xml").write_text(
        '<?xml version="1.0"?>\n<system name="extra"><channel name="x"><fcs_function name="aux/extra"><function>'
        "<value>1</value></function></fcs_function></channel></system>\n")
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    assert "given 2 times" not in capsys.readouterr().err


@pytest.mark.parametrize("where", ["/dev/full", "fifo", "file/x"])
def test_reproduce_names_what_stands_at_its_out(where, tmp_path, capsys):
    """Pass 56 (b1): reproduce --out /dev/full, /dev/null or a named pipe said "is a file"."""
    if where == "fifo":
        os.mkfifo(tmp_path / "fifo")
    if where == "file/x":
        (tmp_path / "file").write_text("mine")
    out = where if where.startswith("/") else str(tmp_path / where)
    line = one_line(capsys, cli.main(["reproduce", "--out", out, "--quick"]))
    assert {"/dev/full": "is a device, not a folder", "fifo": "is a pipe, not a folder",
            "file/x": "is a file, not a folder"}[where] in line


def test_a_run_under_a_device_or_file_names_it(tmp_path, capsys):
    """Pass 56 (b, noticed): run --out /dev/null/x said "its folder cannot be created: File exists"."""
    (tmp_path / "file").write_text("mine")
    line = one_line(capsys, cli.main(["run", "--scenario", str(_short(tmp_path)), "--no-plots", "--out",
                                      str(tmp_path / "file" / "x" / "y")]))
    assert f"{tmp_path / 'file'}: --out = " in line and "is a file, not a folder, so no folder can be made in it" in line
    assert (tmp_path / "file").read_text() == "mine"


# --- the fifty-seventh pass ----------------------------------------------------------------------
def test_a_tiny_gust_direction_is_a_direction(tmp_path, capsys):
    """Pass 57 (a3): [1e-170, 0, 0] was refused as "its length is 0 in floating point" (its square
    is; its length is not), while [1e-150, 0, 0] flew as [1, 0, 0]. Any non-zero vector is a
    direction; the smallest flies as the unit one."""
    def flown(direction, name):
        text = BARE + f"[disturbances]\ngust = {{ time_s = 1.0, magnitude_mps = 5.0, direction = {direction} }}\n"
        (tmp_path / f"{name}.toml").write_text(text.replace("duration_s = 2.0", "duration_s = 3.0"))
        assert cli.main(["run", "--scenario", str(tmp_path / f"{name}.toml"), "--no-plots", "--controllers",
                         "baseline", "--out", str(tmp_path / name)]) == 0
        return (tmp_path / name / "timeseries_baseline.csv").read_bytes()
    assert flown("[5e-324, 0.0, 0.0]", "tiny") == flown("[1.0, 0.0, 0.0]", "unit")


@pytest.mark.parametrize("left,right", [
    ("fcs/elevator-left-pos-deg", "fcs/elevator-left-pos-deg"),       # pass 57 (a1): one property for both
    ("fcs/elevator-left-pos-deg", "fcs/elevator-left-pos-rad"),       # pass 58 (a2): the same, in radians
    ("fcs/elevator-right-pos-deg", "fcs/elevator-left-pos-deg"),      # the sides swapped
])
def test_a_stuck_side_the_log_could_not_show_is_refused(left, right, tmp_path, capsys):
    """Pass 57 (a1), 58 (a1, a2): the left side stuck where the profile logs both sides from one
    property showed the stuck surface moving, in silence; the refusal then advised "fault both",
    which elevator_stuck does not take, and passed the left elevator named in radians as the right.
    Judged now by what the log shows of the side stuck on a trimmed model."""
    ac = _users_uav(tmp_path, lambda t: t.replace('elevator_left = "fcs/elevator-left-pos-deg"', f'elevator_left = "{left}"')
                    .replace('elevator_right = "fcs/elevator-right-pos-deg"', f'elevator_right = "{right}"'))
    fault = '[[faults]]\nkind = "elevator_stuck"\ntime_s = 1.0\nside = "left"\n'
    line = one_line(capsys, _run_text(tmp_path, f'aircraft_dir = "{ac}"\n' + BARE + fault))
    assert "faults[0].side = 'left': the log could not show that side stuck apart from the other" in line
    assert f"surfaces.elevator_left ('{left}')" in line and "fault both" not in line


def test_a_stuck_side_each_side_logs_is_flown_and_an_effectiveness_side_on_one_property_too(tmp_path, capsys):
    """The check refuses only what the log could not show: the stock profile's stuck side flies, and
    one side's effectiveness (a change of moments, not of positions) flies on a profile that logs
    both sides from one property."""
    only = '[controllers]\nrun = ["baseline"]\n'
    (tmp_path / "a").mkdir()
    fault = '[[faults]]\nkind = "elevator_stuck"\ntime_s = 1.0\nside = "right"\n'
    assert _run_text(tmp_path / "a", BARE + fault + only) == 0
    ac = _users_uav(tmp_path, lambda t: t.replace('elevator_right = "fcs/elevator-right-pos-deg"',
                                                  'elevator_right = "fcs/elevator-left-pos-deg"'))
    (tmp_path / "b").mkdir()
    fault = '[[faults]]\nkind = "elevator_effectiveness"\ntime_s = 1.0\nside = "left"\nfactor = 0.5\n'
    assert _run_text(tmp_path / "b", f'aircraft_dir = "{ac}"\n' + BARE + fault + only) == 0
    assert "side" not in capsys.readouterr().err


@pytest.mark.parametrize("system", ['<system file=""/>', "<system/>", '<system name="x"></system>',
                                    '<system name="d"><description>x</description></system>',     # pass 58 (a3)
                                    '<system name="c"><channel name="c"></channel></system>',
                                    '<system name="c"><channel name="c"><description>y</description></channel></system>'])
def test_a_system_that_loads_nothing_is_refused(system, tmp_path, capsys):
    """Pass 57 (a2): an empty <system> (no file, no part of its own) trimmed byte-identically, in
    silence."""
    line = _trim_line(capsys, _edited_xml(tmp_path, lambda t: t.replace(
        '<system file="split_surface_actuators"/>', '<system file="split_surface_actuators"/>' + system, 1)))
    assert "loads nothing" in line


@pytest.mark.parametrize("system", ['<system name="p"><property value="2">x/declared</property></system>',
                                    '<system name="g"><channel name="g"><pure_gain name="x/y"><input>fcs/elevator-cmd-norm'
                                    '</input><gain>1</gain></pure_gain></channel></system>'])
def test_an_inline_system_with_a_part_of_its_own_trims(system, tmp_path, capsys):
    """The other side of pass 58 (a3): a system written inline that declares a property or holds a
    component loads something, and is flown."""
    xml = _edited_xml(tmp_path, lambda t: t.replace(
        '<system file="split_surface_actuators"/>', '<system file="split_surface_actuators"/>' + system, 1))
    assert cli.main(["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft-dir", xml]) == 0


def test_a_retrofit_flown_where_the_baseline_did_not_complete_has_no_nan_ratio(tmp_path, capsys):
    """Pass 57 (b, noticed): a retrofit's cell beside a baseline that diverged read "8.017 (nan)"."""
    import pandas as pd

    from acrc_jsb.studies import evaluation, suite as SU

    df = pd.DataFrame([
        {"scenario": "s", "part": "held_out", "variant": "calm", "seed": 0, "controller": "baseline",
         "status": "diverged", "reason": "x", "altitude_error_rms_m": 9.0},
        {"scenario": "s", "part": "held_out", "variant": "calm", "seed": 0, "controller": "acrc", "status": "ok",
         "reason": None, "altitude_error_rms_m": 8.017}])
    df["ratio_to_baseline"] = [float("nan"), float("nan")]
    df["second_pass_over_first_pass"] = float("nan")
    suite = SU.load(_suite(tmp_path))
    text = evaluation.markdown(df, suite, ["baseline", "acrc"])
    assert "(nan)" not in text and "8.017 (no ratio: the baseline did not complete)" in text


@pytest.mark.parametrize("wind,message", [
    ("down_mps = 20.0", "it puts the alpha at -27.8 deg, outside bwb_uav's envelope alpha_deg [-15, 20]"),
    ("north_mps = 50.0", "it puts the airspeed at 60.0 km/h, outside bwb_uav's envelope speed_kmh [75, 160]"),
])
def test_a_steady_wind_that_leaves_the_envelope_at_the_start_is_refused(wind, message, tmp_path, capsys):
    """Pass 58 (a4): a steady wind set at t = 0 that put the start outside the envelope was flown,
    exit 0, as 'diverged ... at t = 0.01 s' with every metric 0 (a start trimmed outside it is
    refused). The -27.8 deg is what JSBSim's own first step gives."""
    text = BARE + f"[disturbances]\nwind = {{ {wind} }}\n[controllers]\nrun = [\"baseline\"]\n"
    line = one_line(capsys, _run_text(tmp_path, text))
    assert "disturbances.wind = {" in line and message in line and "every flight would end at its first step" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name,evaluate,shown", [
    ("gives_generator", "return (v for v in (0.0, 0.0))",
     "returned <generator object E.evaluate.<locals>.<genexpr>> at t"),
    ("raises_object", "raise ValueError(object())", "ValueError: <object object>"),
])
def test_an_element_failure_reads_the_same_on_every_run(name, evaluate, shown, tmp_path, monkeypatch, capsys):
    """Pass 58 (a5): a plug-in returning a generator failed with its repr, memory address and all,
    in metrics.json's reason: the same inputs gave another metrics.json on every run."""
    _plugin(tmp_path, monkeypatch, name, ELEMENT_HEAD + "    SETTINGS = {'gain': Number(1.0, lo=0.0, hi=10.0)}\n"
            f"    def evaluate(self, x): {evaluate}\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"
    assert cli.main(["run", "--scenario", str(scen), "--controllers", f"baseline,{name}:E", "--out", str(out),
                     "--no-plots"]) == 0
    reason = json.loads((out / "metrics.json").read_text())["controllers"][f"{name}:E"]["reason"]
    assert shown in reason and "0x" not in reason


@pytest.mark.parametrize("radius,refused", [('1e-300', True), ('<radius unit="IN">0.01', True),
                                            ('0.3', False), ('<radius unit="M">0.05', False)])
def test_a_form_too_small_to_add_inertia_is_refused_as_one_of_no_radius(radius, refused, tmp_path, capsys):
    """Pass 58 (a6): a ball of radius 1e-300 ft flew byte-identically to no form at all, where one of
    radius 0 is refused as changing nothing. Judged as a size against the airframe's, in the unit
    the radius is given in."""
    tag = radius if radius.startswith("<") else f"<radius>{radius}"
    ac = _edited_xml(tmp_path, lambda t: t.replace('<weight unit="LBS">6.614</weight>',
                                                   f'<weight unit="LBS">6.614</weight><form shape="ball">{tag}</radius></form>', 1))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    if refused:
        line = one_line(capsys, status)
        assert '<form shape="ball"><radius> = ' in line and "below 0.001 of the airframe's" in line
        assert "changes nothing" in line
    else:
        assert status == 0


@pytest.mark.parametrize("link", ["symbolic", "hard"])
@pytest.mark.parametrize("name", ["cells.jsonl", "sweep.json", "worst.md"])
def test_a_study_force_or_resume_refuses_a_users_link_at_a_name_it_writes(link, name, tmp_path, capsys):
    """Pass 58 (b1): a study's --force removed a user's symbolic or hard link at the records' name
    (its target kept), where run --force refuses one and the README says a study's does too."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    mine = tmp_path / f"mine-{name}"
    (out / name).rename(mine)
    (out / name).symlink_to(mine) if link == "symbolic" else os.link(mine, out / name)
    before = mine.read_bytes()
    for option in ("--force", "--resume"):
        capsys.readouterr()
        line = one_line(capsys, _sweep(tmp_path, out, option))
        assert f"{name}: {option}: is a {link} link" in line and "nothing in the folder is used or removed" in line
        assert os.path.lexists(out / name) and mine.read_bytes() == before
        assert (out / name).is_symlink() == (link == "symbolic")
        assert link == "symbolic" or os.stat(mine).st_nlink == 2


def test_a_study_folder_whose_marker_names_it_but_has_lost_its_spec_is_not_called_anothers(tmp_path, capsys):
    """Pass 58 (b2): a sweep's folder without its sweep.json, whose marker says 'acrc-jsb sweep', was
    refused as "another command's"."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    (out / "sweep.json").unlink()
    for option, done in (("--force", "removed"), ("--resume", "used or rewritten")):
        capsys.readouterr()
        line = one_line(capsys, _sweep(tmp_path, out, option))
        assert f"{option}: its .acrc-jsb says 'acrc-jsb sweep', but its sweep.json" in line and "is missing" in line
        assert "another command" not in line and f"so nothing in it is {done}" in line
    assert (out / "cells.jsonl").exists()


@pytest.mark.parametrize("side", ["left", "right"])
def test_an_elevator_side_the_model_never_drives_is_named_as_that_side(side, tmp_path, capsys):
    """Pass 59 (a1, a2): one side named 'fcs/elevator-pos-deg' (declared, never driven) was refused as
    full_scale_deg moving the *other* side 15 deg (the two sides' mean); halving full_scale_deg as
    it said then flew with that side logged 0 and every degree doubled, in silence."""
    ac = _users_uav(tmp_path, lambda t: t.replace(f'elevator_{side} = "fcs/elevator-{side}-pos-deg"',
                                                  f'elevator_{side} = "fcs/elevator-pos-deg"'))
    other = "right" if side == "left" else "left"
    line = _trim_line(capsys, ac)
    assert f"surfaces.elevator_{side} = 'fcs/elevator-pos-deg': does not move with the elevator command" in line
    assert f"where fcs/elevator-{other}-pos-deg moves 30 deg per unit command" in line
    halved = _users_uav(tmp_path / "h", lambda t: t.replace(f'elevator_{side} = "fcs/elevator-{side}-pos-deg"',
                                                            f'elevator_{side} = "fcs/elevator-pos-deg"')
                        .replace("full_scale_deg = 30.0", "full_scale_deg = 15.0").replace("limit_deg = 30.0",
                                                                                          "limit_deg = 15.0"))
    assert f"surfaces.elevator_{side} = 'fcs/elevator-pos-deg': does not move" in _trim_line(capsys, halved)


def _uav_with_system(tmp_path, system, **positions):
    """The user's aircraft with ``system`` written inline after its actuators' system file, and the
    profile's surfaces named as ``positions`` gives them (``elevator_left="fcs/x-deg"``)."""
    ac = _edited_xml(tmp_path, lambda t: t.replace('<system file="split_surface_actuators"/>',
                                                   '<system file="split_surface_actuators"/>' + system, 1))
    profile = Path(ac) / "bwb_uav" / "profile.toml"
    text = profile.read_text()
    for key, name in positions.items():
        side = key.split("_")[1]
        text = text.replace(f'{key} = "fcs/elevator-{side}-pos-deg"', f'{key} = "{name}"')
    profile.write_text(text)
    return ac


def test_an_elevator_side_that_moves_otherwise_than_the_other_is_named(tmp_path, capsys):
    """One side's position at half the other's deflection: that side's property, not full_scale_deg."""
    half = ('<system name="h"><channel name="h"><pure_gain name="fcs/half-right-pos-deg"><input>'
            'fcs/elevator-right-pos-deg</input><gain>0.5</gain></pure_gain></channel></system>')
    line = _trim_line(capsys, _uav_with_system(tmp_path, half, elevator_right="fcs/half-right-pos-deg"))
    assert "surfaces.elevator_right = 'fcs/half-right-pos-deg': moves 15 deg per unit elevator command" in line
    assert "where surfaces.elevator_left (fcs/elevator-left-pos-deg) moves 30" in line


@pytest.mark.parametrize("flag,name", [("+i", "sweep.csv"), ("+a", "cells.jsonl"), ("+i", "worst.md")])
def test_a_resume_onto_a_file_that_cannot_be_renamed_over_is_refused_before_flying(flag, name, tmp_path, capsys):
    """Pass 59 (b1): --resume flew every missing cell, then failed renaming the summaries into place
    over an immutable sweep.csv (exit 3, 'Operation not permitted'); --force found it before flying."""
    out = tmp_path / "sw"
    assert _sweep(tmp_path, out) == 0
    (out / "cells.jsonl").write_text("")              # every cell to fly again
    if not _chattr(flag, out / name):
        pytest.skip("chattr needs a file system with attributes and the right to set them")
    try:
        capsys.readouterr()
        line = one_line(capsys, _sweep(tmp_path, out, "--resume"))
        assert f"{name}: --resume: is {'immutable' if flag == '+i' else 'append-only'} (chattr)" in line
        assert "(nothing was run)" in line and (out / "cells.jsonl").read_text() == ""
    finally:
        _chattr(flag.replace("+", "-"), out / name)


def test_an_elevator_side_logged_with_the_opposite_sign_is_named(tmp_path, capsys):
    """Pass 60 (a4): a left side logged as the negative of its position flew, its log the mirror of
    the right side's, in silence (the check compared sizes only)."""
    neg = ('<system name="n"><channel name="n"><pure_gain name="fcs/elev-left-neg-deg"><input>'
           'fcs/elevator-left-pos-deg</input><gain>-1.0</gain></pure_gain></channel></system>')
    line = _trim_line(capsys, _uav_with_system(tmp_path, neg, elevator_left="fcs/elev-left-neg-deg"))
    assert "surfaces.elevator_left = 'fcs/elev-left-neg-deg': moves -30 deg per unit elevator command" in line
    assert "against +30 for surfaces.elevator_right" in line and "opposite ways" in line


def test_an_elevator_side_whose_actuator_differs_names_the_actuator_too(tmp_path, capsys):
    """Pass 60 (a1): a right actuator of half the travel was refused with 'name the position the
    actuator writes', which the profile did: the cause may be the model's actuator."""
    ac = _users_uav(tmp_path)
    systems = Path(ac) / "bwb_uav" / "split_surface_actuators.xml"
    text = (airframe.REPO_ROOT / "systems" / "split_surface_actuators.xml").read_text()
    right = text.index('<actuator name="fcs/elevator-right-actuator">')
    systems.write_text(text[:right] + text[right:].replace("<min>-30</min><max>30</max>", "<min>-3</min><max>3</max>", 1))
    line = _trim_line(capsys, ac)
    assert "surfaces.elevator_right = 'fcs/elevator-right-pos-deg': moves 6 deg per unit" in line
    assert "or give the model's two elevator actuators the same gain, travel and rate" in line


def test_mass_faults_act_on_the_payload_of_a_mass_balance_moved_out(tmp_path, capsys):
    """Pass 60 (a2): with <mass_balance file="mb"/>, the faults' payload was looked for in the main
    XML alone, so a mass change came off point mass 0 (ballast) and a CG shift moved it."""
    ballast = ('<pointmass name="ballast"><weight unit="LBS">10.0</weight><location unit="IN"><x>41.34</x>'
               '<y>0.00</y><z>0.00</z></location></pointmass>')

    def move_out(t):
        t = t.replace('<pointmass name="payload"', ballast + '<pointmass name="payload"', 1)
        start, end = t.index("<mass_balance>"), t.index("</mass_balance>") + len("</mass_balance>")
        (tmp_path / "mb.xml").write_text('<?xml version="1.0"?>\n' + t[start:end])
        return t[:start] + '<mass_balance file="mb"/>' + t[end:]

    ac = _edited_xml(tmp_path, move_out)
    shutil.move(tmp_path / "mb.xml", Path(ac) / "bwb_uav" / "mb.xml")
    from acrc_jsb.sim.disturbances import payload_of

    assert payload_of(Path(ac) / "bwb_uav" / "bwb_uav.xml") == (1, ", 'payload'")
    fault = '[[faults]]\ntime_s = 1.0\nkind = "mass_change"\ndelta_kg = -3.4\n[controllers]\nrun = ["baseline"]\n'
    line = one_line(capsys, _run_text(tmp_path, f'aircraft_dir = "{ac}"\n' + BARE + fault))
    assert "takes off more than the payload (3.000059935 kg, point mass 1, 'payload')" in line


def test_list_reads_a_propulsion_moved_out_to_its_own_file():
    """Pass 60 (a3): `list --all` said 'F450: no engine'; its engines are in Propulsion.xml."""
    assert airframe.why_not_flyable("F450") == ""


def test_a_system_file_that_loads_nothing_is_refused(tmp_path, capsys):
    """Pass 60 (a5): <system file="empty_sys"/> whose file is <system name="e"/> flew byte-identically,
    where the same system written inline is refused."""
    ac = _edited_xml(tmp_path, lambda t: t.replace('<system file="split_surface_actuators"/>',
                                                   '<system file="split_surface_actuators"/><system file="empty_sys"/>', 1))
    (Path(ac) / "bwb_uav" / "empty_sys.xml").write_text('<?xml version="1.0"?>\n<system name="e"/>\n')
    line = _trim_line(capsys, ac)
    assert 'empty_sys.xml: <system name="e"> (the model\'s <system file="empty_sys">) holds no channel' in line


def test_a_model_edited_between_flights_in_one_process_is_read_as_it_is_now(tmp_path):
    """Pass 61 (a1): the payload's point mass was cached by the XML's path, so after the mass balance
    was reordered in the same process a mass change came off the ballast (or was refused as taking
    off more than 'the payload', the ballast's 0.907 kg)."""
    from acrc_jsb import api

    ballast = ('<pointmass name="ballast"><weight unit="LBS">2.0</weight><location unit="IN"><x>46.0</x>'
               '<y>0</y><z>0</z></location></pointmass>')
    ac = _edited_xml(tmp_path, lambda t: t.replace('<pointmass name="payload"', ballast + '<pointmass name="payload"', 1))
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    scen = tmp_path / "m.toml"
    scen.write_text(BARE + '[[faults]]\ntime_s = 1.0\nkind = "mass_change"\ndelta_kg = -2.5\n'
                    '[controllers]\nrun = ["baseline"]\n')

    def fly():
        return api.Flight(str(scen), aircraft_dir=ac).fly().metrics["baseline"]

    assert fly()["status"] == "ok"
    text = xml.read_text()
    xml.write_text(text.replace(ballast, "", 1).replace("</mass_balance>", ballast + "</mass_balance>", 1))
    from acrc_jsb.sim.disturbances import payload_of

    assert payload_of(xml) == (0, ", 'payload'")
    assert fly()["status"] == "ok"                  # 2.5 kg off the 3 kg payload, not off the 0.9 kg ballast


def test_a_studys_design_cache_is_keyed_on_the_files_bytes(tmp_path):
    """The other caches of pass 61 (a1): a suite's or sweep's design point and start, kept per
    process (a Dask worker lives across studies), are read again once the scenario's or the
    aircraft's files change."""
    from acrc_jsb.studies import suite as SU

    ac = _users_uav(tmp_path)
    scen = tmp_path / "k.toml"
    scen.write_text(f'aircraft_dir = "{ac}"\n' + BARE)
    before = SU.files_key(str(scen))
    assert SU.files_key(str(scen)) == before
    profile = Path(ac) / "bwb_uav" / "profile.toml"
    profile.write_text(profile.read_text() + "\n")
    assert SU.files_key(str(scen)) != before


def test_a_trim_of_a_model_without_what_the_harness_flies_with_names_what_it_lacks(capsys):
    """Noticed in pass 61: `trim --aircraft J246` (or ah1s) blamed stall or the engine's power, where
    `list --all` gives the cause: the model has no roll axis (J246: no pitch, roll or yaw axis)."""
    line = one_line(capsys, cli.main(["trim", "--aircraft", "ah1s", "--altitude-m", "300", "--speed-kmh", "150"]))
    assert "the model has not what the harness flies with (no ROLL axis" in line
    assert "too slow" not in line


def test_both_elevator_sides_logged_against_the_command_are_refused(tmp_path, capsys):
    """Pass 62 (a1): both sides logged as the negatives of their positions flew, the log's elevator
    columns against the command's sign and the deflection's (only one side so was refused)."""
    neg = ('<system name="n"><channel name="n">' + "".join(
        f'<pure_gain name="fcs/elevator-{s}-neg-deg"><input>fcs/elevator-{s}-pos-deg</input><gain>-1</gain></pure_gain>'
        for s in ("left", "right")) + '</channel></system>')
    line = _trim_line(capsys, _uav_with_system(tmp_path, neg, elevator_left="fcs/elevator-left-neg-deg",
                                               elevator_right="fcs/elevator-right-neg-deg"))
    assert ("surfaces.elevator_left = 'fcs/elevator-left-neg-deg', elevator_right = 'fcs/elevator-right-neg-deg': "
            "moves -30 deg per unit elevator command") in line and "against the command" in line


def test_an_evaluation_ratio_over_a_tiny_baseline_rms_is_no_ratio_and_no_warning():
    """Pass 62 (b1) in evaluate's table: a baseline RMS so small (a hand-edited record's) that the
    ratio overflows gave numpy's overflow warning; it is no ratio."""
    from acrc_jsb.studies import evaluation

    rec = {"scenario": "s", "part": "held_out", "variant": "calm", "seed": 0, "status": "ok", "reason": None}
    records = [{**rec, "controller": "baseline", "altitude_error_rms_m": np.float64(1e-320)},
               {**rec, "controller": "acrc", "altitude_error_rms_m": np.float64(8.0)}]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        df = evaluation.table(records)
    assert math.isnan(df.set_index("controller").loc["acrc", "ratio_to_baseline"])


def _users_systems(tmp_path, edit):
    """The user's aircraft folder with its own copy of the actuators' system file beside the XML (JSBSim
    loads that first), edited."""
    ac = _users_uav(tmp_path)
    text = (airframe.REPO_ROOT / "systems" / "split_surface_actuators.xml").read_text()
    (Path(ac) / "bwb_uav" / "split_surface_actuators.xml").write_text(edit(text))
    return ac


@pytest.mark.parametrize("rate,refused", [("6.0", False), ("0.5", True)])
def test_a_slow_elevator_is_measured_settled_or_named_too_slow(rate, refused, tmp_path, capsys):
    """Pass 63 (a2): elevators rate-limited to 6 deg/s were measured at 11.9 deg per unit command (the
    probe's 2 s cut the swing short) and full_scale_deg = 30 refused; following the advice flew every
    converted degree 2.5 times off. The probe now waits for the surfaces to settle (to 10 s)."""
    ac = _users_systems(tmp_path, lambda t: t.replace("<rate_limit>60.0</rate_limit>", f"<rate_limit>{rate}</rate_limit>"))
    status = cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"])
    if refused:
        line = one_line(capsys, status)
        assert "surfaces.elevator_left = 'fcs/elevator-left-pos-deg': still moving 0.5 deg/s" in line
        assert "too slow for its deflection per unit command to be measured" in line
    else:
        assert status == 0


def test_an_elevator_the_model_reverses_names_the_models_systems(tmp_path, capsys):
    """Pass 63 (a1): the elevator command's gain made -30 in the model's systems was refused with
    'name the actuators' <output>s, not their negatives', which the profile already did."""
    def reverse(t):
        i = t.index('<pure_gain name="fcs/elevator-cmd-deg">')
        return t[:i] + t[i:].replace("<gain>30.0</gain>", "<gain>-30.0</gain>", 1)

    line = _trim_line(capsys, _users_systems(tmp_path, reverse))
    assert "moves -30 deg per unit elevator command" in line and "against the command" in line
    assert "the model reverses the command between fcs/elevator-cmd-norm and its actuators" in line


def test_a_failed_trim_names_the_defaults_envelope_and_an_envelope_refusal_the_value_given(capsys):
    """Pass 63 (a3, a4): a stock model with no profile file was said to fail 'though the profile's
    [envelope]' holds the condition; --speed-kmh 160.00001 was refused as '160: outside ... 75 to 160'."""
    line = one_line(capsys, cli.main(["trim", "--aircraft", "737", "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "though the [envelope] of the defaults (no " in line and "the profile's [envelope]" not in line
    line = one_line(capsys, cli.main(["trim", "--altitude-m", "200", "--speed-kmh", "160.00001"]))
    assert "--speed-kmh = 160.00001: outside bwb_uav's envelope, speed_kmh from 75 to 160 km/h" in line


def test_a_faulthandler_watchdog_an_element_arms_is_cancelled_after_it(tmp_path, monkeypatch, capsys):
    """Pass 64 (a1): a plug-in that armed faulthandler.dump_traceback_later(0.05, repeat=True) in its
    __init__ had stack traces dumped onto stderr all through the writing of the results. No query
    says whether one is armed, so the harness cancels one after each element's code; here the
    cancel is watched, with the real one run."""
    import faulthandler

    calls = []
    real = faulthandler.cancel_dump_traceback_later
    monkeypatch.setattr(faulthandler, "cancel_dump_traceback_later", lambda: (calls.append(1), real())[1])
    _plugin(tmp_path, monkeypatch, "arms_watchdog", ELEMENT_HEAD.replace("from acrc_jsb.schema", "import faulthandler\nfrom acrc_jsb.schema")
            + "    SETTINGS = {'gain': Number(1.0, lo=0.0, hi=10.0)}\n    def __init__(self, *a, **k):\n"
            "        super().__init__(*a, **k)\n        faulthandler.dump_traceback_later(600.0)\n"
            "    def evaluate(self, x): return self.u\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    try:
        assert cli.main(["run", "--scenario", str(scen), "--controllers", "baseline,arms_watchdog:E", "--out",
                         str(tmp_path / "o"), "--no-plots"]) == 0
        assert calls
    finally:
        real()


@pytest.mark.parametrize("argv", [["run", "--scenario", "case1", "--out", " "], ["design", "--json", "\t", "--no-check"],
                                  ["sweep", "--scenario", "case1", *GRID, "--out", "   "]])
def test_an_output_path_of_blanks_alone_is_shown_as_given(argv, capsys, tmp_path, monkeypatch):
    """Pass 64 (b1, b2): --out ' ' was refused as "--out = ''", and --json ' ' as a folder, with an
    empty file name in front."""
    monkeypatch.chdir(tmp_path)
    value = argv[argv.index("--out") + 1] if "--out" in argv else argv[argv.index("--json") + 1]
    line = one_line(capsys, cli.main(argv))        # (the one line's runs of blanks are one: the count says them)
    n = len(value)
    assert f"({n} blank character{'s' if n > 1 else ''} alone" in line and "is no name" in line or "are no name" in line
    assert ("give a folder" in line) == ("--out" in argv) and not line.startswith("acrc-jsb: error: :")
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_controller_in_the_apis_settings_is_named_as_a_settings_key():
    """Pass 64 (a2): settings={'ACRC': ...} was blamed on 'controllers', another argument of api.Flight."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=r"api.Flight settings: controller = 'ACRC': unknown controller; did you mean"):
        api.Flight("nominal", settings={"ACRC": {"order": 4}})


def test_the_one_line_keeps_the_blanks_within_a_value_and_a_path(tmp_path, capsys):
    """Pass 65 (a1): the one line squeezed every run of blanks, so '--out = "   "' read ' ', a
    scenario 'x  y.toml' was named 'x y.toml' (another file), and a name "a  b" read 'a b'."""
    line = one_line(capsys, cli.main(["run", "--scenario", "case1", "--out", "   "]))
    assert "--out = '   ': give a folder (3 blank characters alone are no name)" in line
    scen = tmp_path / "x  y.toml"
    scen.write_text('name = "a  b"\n' + BARE)
    line = one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o")]))
    assert line.startswith(f"acrc-jsb: error: {scen}: name = 'a  b': ")
    from acrc_jsb.errors import one_line as joined

    assert joined("JSBSim says:\n   In file x.xml: line 3\n") == "JSBSim says: In file x.xml: line 3"


# --- the sixty-seventh sitting ------------------------------------------------------------------
def test_margins_whose_model_fails_in_mid_flight_exit_3_saying_it_is_the_models(tmp_path, capsys):
    """Left open since pass 50: margins (and tune) met the aircraft model failing in mid-flight,
    recorded each search "failed" with JSBSim's reason and exited 0; a fault in an element's flight
    alone read as an instability (the margin's reason "failed: ..."). They exit 3 as run and the
    studies do, and a flight the model failed in says nothing of the loop's stability."""
    from acrc_jsb.errors import ModelFault
    from acrc_jsb.studies import margins, runner

    ac = _gated_uav(tmp_path, 6)
    scen = tmp_path / "s.toml"
    scen.write_text(f'aircraft_dir = "{ac}"\n' + BARE.replace("duration_s = 2.0", "duration_s = 8.0"))
    status = cli.main(["margins", "--scenario", str(scen), "--controllers", "acrc"])
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith("acrc-jsb: error: ")]
    assert status == 3 and len(err) == 1, err
    assert "JSBSim cannot evaluate this model as it runs" in err[0]
    assert err[0].endswith("(a fault of the aircraft model, not of the controllers: 2 searches of acrc failed so)")
    faulted = runner.RunResult(controller="acrc", timeseries=runner.empty_timeseries(), status="failed",
                               reason="m.xml: JSBSim cannot evaluate this model as it runs (at t = 1 s)", model_fault=True)
    with pytest.raises(ModelFault, match="cannot evaluate this model"):
        margins.unstable(faulted, 1.0)
    import dataclasses

    assert margins.unstable(dataclasses.replace(faulted, model_fault=False), 1.0)[0] is True   # the element's own


def test_a_resume_says_what_it_keeps_and_what_it_flies(tmp_path, capsys):
    """Left open: a --resume of a whole study printed its count of flights and a time as if it had
    flown them. It says how many it found recorded and how many it flies, before it flies."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), "--altitude-m", "200:300:2", "--speed-kmh", "120:120:1",
            "--controllers", "baseline", "--workers", "0", "--out", str(out)]
    assert cli.main(argv) == 0 and "recorded already" not in capsys.readouterr().err
    assert cli.main(argv + ["--resume"]) == 0
    assert f"acrc-jsb: {out / 'cells.jsonl'}: 2 of 2 flights recorded already, kept; none to fly: the summaries " \
           "are written from the records" in capsys.readouterr().err
    lines = (out / "cells.jsonl").read_text().splitlines(keepends=True)
    (out / "cells.jsonl").write_text("".join(lines[:1]))
    assert cli.main(argv + ["--resume"]) == 0
    assert "1 of 2 flights recorded already, kept; 1 to fly" in capsys.readouterr().err
    assert len((out / "cells.jsonl").read_text().splitlines()) == 2


def _deep(path, head='{"tool": "acrc-jsb", "kind": "run", "files": ', depth=200000):
    path.write_text(head + "[" * depth + "]" * depth + "}")


def test_a_marker_or_json_file_nested_past_the_decoder_is_one_line(tmp_path, capsys):
    """Found this sitting: a folder's marker nested 200 000 lists deep gave run --force a
    RecursionError traceback (the marker's files were read without the guard its kind had); so did
    a --json file given to --force, and a sweep.json that --force reads for its heat maps."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"
    out.mkdir()
    _deep(out / ".acrc-jsb")
    line = one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", str(out), "--force"]))
    assert f"{out}: --force: its .acrc-jsb does not list the files the run wrote" in line
    assert sorted(p.name for p in out.iterdir()) == [".acrc-jsb"]
    js = tmp_path / "b.json"
    _deep(js, head='{"written_by": ')
    line = one_line(capsys, cli.main(["bench", "--quick", "--json", str(js), "--force"]))
    assert f"{js}: --json = {str(js)!r}: --force: is no --json result of acrc-jsb (it cannot be read as JSON: not " \
           "UTF-8, not JSON, or nested deeper than a decoder reaches" in line
    sw = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline", "--workers", "0", "--out", str(sw)]
    assert cli.main(argv) == 0
    _deep(sw / "sweep.json", head='{"controllers": ')
    capsys.readouterr()
    assert cli.main(argv + ["--force"]) == 0, capsys.readouterr().err
    assert (sw / "cells.jsonl").is_file()


@pytest.mark.parametrize("tag, hint", [("junk", ""), ("sytem", "did you mean 'system'? "),
                                       ("Aerodynamics", "did you mean 'aerodynamics'? ")])
def test_an_element_jsbsim_does_not_read_at_the_top_of_a_model_is_refused(tmp_path, capsys, tag, hint):
    """Found this sitting: an element FGFDMExec::LoadModel does not read at the top of a model
    (a misspelt <sytem file="..."/>, a section in capitals) flew as if it were not there, in silence."""
    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace("</fdm_config>", f'<{tag} file="x"/>\n</fdm_config>'))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert line == (f"acrc-jsb: error: {xml}: <{tag}>: JSBSim reads no such element at the top of a model, so it "
                    f"changes nothing; {hint}it reads metrics, mass_balance, aerodynamics, propulsion, ground_reactions, "
                    "flight_control, autopilot, external_reactions, buoyant_forces, fileheader, planet, system, input, "
                    "output, child")


def test_a_resumed_record_whose_reason_is_null_is_dropped(tmp_path, capsys):
    """Pass 67 (b1): a record with "reason": null, which the tool never writes (it writes ""), was
    kept by --resume, while "reason": 5 was dropped and flown again."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), "--altitude-m", "200:300:2", "--speed-kmh", "120:120:1",
            "--controllers", "baseline", "--workers", "0", "--out", str(out)]
    assert cli.main(argv) == 0
    cells = out / "cells.jsonl"
    recs = [json.loads(x) for x in cells.read_text().splitlines()]
    assert all(r["reason"] == "" for r in recs)
    recs[0]["reason"], recs[1]["reason"] = None, 5
    cells.write_text("".join(json.dumps(r) + "\n" for r in recs))
    capsys.readouterr()
    assert cli.main(argv + ["--resume"]) == 0
    assert f"{cells}: 2 line(s) dropped" in capsys.readouterr().err
    assert [json.loads(x)["reason"] for x in cells.read_text().splitlines()] == ["", ""]


@pytest.mark.parametrize("old, new, said", [
    ('<emptywt unit="LBS">110.231</emptywt>', '<emptywt unit="LBS">1e8</emptywt>',
     "or in the 4.54e+07 kg it turns on: <mass_balance><emptywt> 4.54e+07 kg, the point masses' <weight> 3 kg, "
     "the tanks' <contents> 2 kg (or a point mass's <form>); give the model's own"),
    ('<weight unit="LBS">6.614</weight>', '<weight unit="LBS">1e9</weight>',
     "or in the 4.54e+08 kg it turns on: the point masses' <weight> 4.54e+08 kg, <mass_balance><emptywt> 50 kg, "
     "the tanks' <contents> 2 kg (or a point mass's <form>)"),
])
def test_a_radius_of_gyration_out_of_proportion_names_what_the_mass_is_made_of(tmp_path, capsys, old, new, said):
    """Pass 67 (a1): an empty weight of 1e8 lb was refused as a radius of gyration out of
    proportion, naming <ixx>, <wingspan> and the point masses but not <emptywt>, the one value
    changed; a point mass of 1e9 lb gave the same words. The mass's parts are named, largest first."""
    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    assert old in xml.read_text()
    xml.write_text(xml.read_text().replace(old, new))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert "<mass_balance><ixx>: the roll moment of inertia" in line and said in line, line


@pytest.mark.parametrize("value", ["nan", " 5.7046 7 ", "0x10", "5.7046e"])
def test_text_jsbsim_takes_for_no_number_is_found_in_the_models_files(tmp_path, capsys, value):
    """Pass 67 (a2): <ixx>nan</ixx> was refused in JSBSim's words alone ("Expecting a numeric
    attribute value, but got: nan"), naming neither the element nor the line."""
    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    text = xml.read_text()
    line_no = text[:text.index("<ixx")].count("\n") + 1
    xml.write_text(re.sub(r"<ixx unit=\"SLUG\*FT2\">[^<]*</ixx>", f'<ixx unit="SLUG*FT2">{value}</ixx>', text))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert line.endswith(f"but got: {value.strip()} (<ixx> in {xml}, line {line_no} holds {value.strip()!r}; a "
                         "number is written in decimal, as 5.7 or 5.7e-1)"), line


def test_xml_and_settings_nested_thousands_deep_are_walked_or_refused_in_one_line(tmp_path, capsys):
    """Found this sitting: a <documentation> in <metrics> holding 5000 nested elements gave trim a
    RecursionError traceback (the check for an element given twice recursed), and so did a system
    file's channel holding them (the walk for the property names the model reads); the API's
    settings nested 100 000 lists deep raised RecursionError, not the project's error."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    deep = "<a>" * 5000 + "</a>" * 5000
    xml.write_text(xml.read_text().replace("</metrics>", f"<documentation>{deep}</documentation>\n</metrics>", 1))
    argv = ["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]
    assert cli.main(argv) == 0, capsys.readouterr().err
    from acrc_jsb.sim import airframe as AF

    system = Path(ac) / "bwb_uav" / "deep.xml"
    system.write_text(f'<?xml version="1.0"?>\n<system name="deep"><channel name="c"><documentation>x</documentation>'
                      f'<fcs_function name="fcs/deep"><function><value>1</value></function></fcs_function></channel>'
                      f'<documentation>{deep}</documentation><b>{deep}</b></system>\n')
    texts = AF.names_in_model(system)
    assert "1" in texts and len(texts) == 1
    x = []
    for _ in range(100000):
        x = [x]
    with pytest.raises(AcrcError, match=r"api.Flight settings: acrc.gamma(\[0\]){15}: is nested more than 16 deep"):
        api.Flight("nominal", settings={"acrc": {"gamma": x}})


@pytest.mark.parametrize("old, new, said", [
    ('<axis name="LIFT">', '<axsi name="LIFT">', "<aerodynamics><axsi name=\"LIFT\">: JSBSim reads no such element "
     "there, so it changes nothing; did you mean 'axis'? it reads alphalimits, hysteresis_limits, aero_ref_pt_shift_x, "
     "axis, and <property> and <function> as every section does"),
    ('<alphalimits unit="DEG">', '<alphalimit unit="DEG">', "<aerodynamics><alphalimit>: JSBSim reads no such element "
     "there, so it changes nothing; did you mean 'alphalimits'? "),
    ('<tank type="FUEL">', '<tanks type="FUEL">', "<propulsion><tanks>: JSBSim reads no such element there, so it "
     "changes nothing; did you mean 'tank'? it reads engine, tank, dump-rate, refuel-rate, and <property>"),
    ('<contact type="BOGEY"', '<contacts type="BOGEY"', "<ground_reactions><contacts"),
])
def test_an_element_jsbsim_does_not_read_in_a_section_is_refused(tmp_path, capsys, old, new, said):
    """Found this sitting: an element FGAerodynamics, FGPropulsion or FGGroundReactions does not
    read in its section (a misspelt <axsi name="LIFT">, <alphalimit>, <tanks>) was passed over in
    silence; words alone (a stock model's <limitation>) are still words."""
    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    text = xml.read_text()
    assert old in text, old
    close = {"<axis": ("</axis>", "</axsi>"), "<alphalimits": ("</alphalimits>", "</alphalimit>"),
             "<tank ": ("</tank>", "</tanks>"), "<contact ": ("</contact>", "</contacts>")}
    i = text.index(old)
    end = next(v for k, v in close.items() if old.startswith(k))
    j = text.index(end[0], i)
    xml.write_text(text[:i] + new + text[i + len(old):j] + end[1] + text[j + len(end[0]):])
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert f"{xml}: {said}" in line, line


def test_words_alone_in_a_section_are_words(tmp_path, capsys):
    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace("<aerodynamics>", "<aerodynamics>\n<limitation>no stall model</limitation>",
                                           1).replace('<axis name="LIFT">', '<axis name="LIFT"><note>CL</note>', 1))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    xml.write_text(xml.read_text().replace("<limitation>no stall model</limitation>", "<stall>0.5</stall>"))
    assert "<aerodynamics><stall>: JSBSim reads no such element there" in one_line(
        capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))


def test_an_empty_weight_of_0_is_warned_about_as_one_left_out_is(tmp_path, capsys):
    """Left open: an explicit <emptywt> of 0 flew the airframe at its point masses and fuel alone,
    in silence, where one left out was warned about."""
    ac = _users_uav(tmp_path, lambda t: t)
    xml = Path(ac) / "bwb_uav" / "bwb_uav.xml"
    xml.write_text(xml.read_text().replace('<emptywt unit="LBS">110.231</emptywt>', '<emptywt unit="KG"> 0.0 </emptywt>'))
    assert cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]) == 0
    err = capsys.readouterr().err
    assert err.count("<mass_balance> gives an <emptywt> of 0: the aircraft weighs its point masses and fuel alone "
                     "(5 kg)") == 1, err


def test_a_signal_once_the_runs_folder_is_in_place_says_the_whole_run_is_there(tmp_path, capsys, monkeypatch):
    """Left open (pass 64 b): a signal in the milliseconds after the folder was in place, as the
    result was printed, exited 130 saying "interrupted" alone, the folder whole. It says where the
    whole run is, from the printing to the command's return."""
    import argparse

    from acrc_jsb.outputs import results

    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    out = tmp_path / "o"

    def signalled(doc):
        raise KeyboardInterrupt
    monkeypatch.setattr(results, "comparison_table", signalled)
    status = cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 130 and f"acrc-jsb: interrupted; every flight had ended: the whole run is in {out}" in err, err
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    args = argparse.Namespace(command="run", written_run={"complete": True, "written_to": str(out)})
    assert cli._interrupted(args, KeyboardInterrupt()) == 130
    assert capsys.readouterr().err.strip() == f"acrc-jsb: interrupted; every flight had ended: the whole run is in {out}"


# --- the sixty-eighth pass -----------------------------------------------------------------------
def test_an_elements_own_exception_saying_the_model_fault_words_is_the_elements_failure(tmp_path, monkeypatch, capsys):
    """Pass 68 (a1): a plug-in whose evaluate() raised RuntimeError("...xml: JSBSim cannot evaluate
    this model as it runs ...") made margins and evaluate exit 3, "a fault of the aircraft model":
    the records' reasons were matched by the words alone. The element's failure stays its own."""
    from acrc_jsb.errors import is_model_fault_reason

    _plugin(tmp_path, monkeypatch, "mimic", PLUGIN_HEAD.replace("    def evaluate(self, x): return self.u\n", "") +
            "    n_params = 1\n    def param_norm(self): return 0.0\n    def evaluate(self, x):\n"
            "        raise RuntimeError('/m/x.xml: JSBSim cannot evaluate this model as it runs (t = 1 s): no fcs/x')\n")
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    status = cli.main(["margins", "--scenario", str(scen), "--controllers", "mimic:E"])
    err = capsys.readouterr().err
    assert status == 0 and "a fault of the aircraft model" not in err, err
    assert is_model_fault_reason("/a b/m.xml: JSBSim cannot evaluate this model as it runs (at t = 1 s; s.xml, line 3)")
    assert not is_model_fault_reason("an exception while flying: RuntimeError: /m/x.xml: JSBSim cannot evaluate this "
                                     "model as it runs (t = 1 s)")


def _edit_and_trim(tmp_path, capsys, old, new, file, said):
    """The UAV with one text of one of its files (a system file copied beside the XML first, which
    JSBSim then reads) replaced, trimmed: its one line holds ``said`` (``{f}`` the file, ``{n}`` the
    line of the text)."""
    ac = _users_uav(tmp_path, lambda t: t)
    f = Path(ac) / "bwb_uav" / file
    if not f.is_file():
        f.write_text((airframe.REPO_SYSTEMS / file).read_text())
    text = f.read_text()
    assert old in text, old
    n = text[:text.index(old)].count("\n") + 1
    f.write_text(text.replace(old, new, 1))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert said.format(f=f, n=n) in line, line


@pytest.mark.parametrize("old, new, file, said", [
    ("<roll>0.0</roll>", "<roll>5.7 7</roll>", "bwb_uav.xml", "JSBSim crashes loading it (SIGSEGV): <roll> in {f}, "
     "line {n} holds '5.7 7'; a number is written in decimal, as 5.7 or 5.7e-1; correct it"),
    ("<sense>1</sense>", "<sense>0x1</sense>", "bwb_uav.xml", "<sense> in {f}, line {n} holds '0x1'"),
    ('<ixx unit="KG*M2"> 0.04 </ixx>', '<ixx unit="KG*M2"> nan </ixx>', "Engines/bwb_uav_prop.xml",
     "<ixx> in {f}, line {n} holds 'nan'"),
    ("0.05   0.09028", "0.05   nan", "Engines/bwb_uav_prop.xml", "<tableData> in {f}, line {n} holds 'nan'"),
    ("13970.0", "nan", "Engines/bwb_uav_engine.xml", "Expecting a numeric attribute value, but got: nan; Cannot "
     "load Propulsion Model:"),
    ("13970.0", "nan", "Engines/bwb_uav_engine.xml", "(<power> in {f}, line {n} holds 'nan'; a number is written"),
    ('<ixx unit="SLUG*FT2">5.7046</ixx>', '<ixx unit="SLUG*FT2"/>', "bwb_uav.xml",
     "cannot be loaded: Expected numeric value, but got no data (<ixx> in {f}, line {n} holds no number; give it its "
     "number)"),
    ("<static_friction>0.8</static_friction>", "<static_friction></static_friction>", "bwb_uav.xml",
     "(<static_friction> in {f}, line {n} holds no number"),
    # pass 69 (a1, a2): text with letters in it, an infinity and a number beyond the largest float
    ('<diameter unit="IN"> 28 </diameter>', '<diameter unit="IN"> 0x1C </diameter>', "Engines/bwb_uav_prop.xml",
     "JSBSim crashes loading it (SIGSEGV): <diameter> in {f}, line {n} holds '0x1C'"),
    ("<sense>1</sense>", "<sense>one</sense>", "bwb_uav.xml", "<sense> in {f}, line {n} holds 'one'"),
    ("<x>96.46</x>", "<x>+inf</x>", "bwb_uav.xml", "<x> in {f}, line {n} holds '+inf'"),
    ("13970.0", "inf", "Engines/bwb_uav_engine.xml", "(<power> in {f}, line {n} holds 'inf'"),
    ("13970.0", "1e400", "Engines/bwb_uav_engine.xml", "This number is too large: 1e400; Cannot load Propulsion"),
    ("13970.0", "1e400", "Engines/bwb_uav_engine.xml", "(<power> in {f}, line {n} holds '1e400'; a number JSBSim "
     "reads is below the largest float, about 1.8e+308)"),
    ('<ixx unit="SLUG*FT2">5.7046</ixx>', '<ixx unit="SLUG*FT2">5.7abc</ixx>', "bwb_uav.xml",
     "but got: 5.7abc (<ixx> in {f}, line {n} holds '5.7abc'"),
    ("0.05   0.09028", "0.05   1e400", "Engines/bwb_uav_prop.xml", "<tableData> in {f}, line {n} holds '1e400'"),
])
def test_a_number_jsbsim_cannot_read_is_named_where_it_stands_in_every_file(tmp_path, capsys, old, new, file, said):
    """Pass 68 (a2, a3): a number JSBSim cannot read in a thruster's place or orientation, in the
    propeller's or the engine's file, crashed JSBSim ("one of its files (an engine, a propeller, a
    system)...") or named the model's XML at the line of its <propulsion>; an empty number was
    JSBSim's "got no data" alone. Each is named: the element, its file and its line."""
    _edit_and_trim(tmp_path, capsys, old, new, file, said)


def test_no_number_of_jsbsims_own_files_is_taken_for_one_it_cannot_read():
    import glob

    import jsbsim

    from acrc_jsb.sim import model_checks as MC

    root = jsbsim.get_default_root_dir()
    files = [f for d in ("aircraft/**", "engine", "systems") for f in glob.glob(os.path.join(root, d, "*.xml"),
                                                                               recursive=True)]
    assert len(files) > 300 and MC.numbers_jsbsim_cannot_read(files, empty=True) == []


def test_margins_json_of_a_scenario_holds_each_searchs_record(tmp_path, capsys):
    """Pass 68 (a4): margins --scenario --json after a model fault said "its margins are written
    to" a file holding no entry for the failed searches."""
    ac = _gated_uav(tmp_path, 6)
    scen = tmp_path / "s.toml"
    scen.write_text(f'aircraft_dir = "{ac}"\n' + BARE.replace("duration_s = 2.0", "duration_s = 8.0"))
    js = tmp_path / "m.json"
    status = cli.main(["margins", "--scenario", str(scen), "--controllers", "acrc", "--json", str(js)])
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith("acrc-jsb: error: ")]
    assert status == 3 and err[0].endswith(f"2 searches of acrc failed so; each search's record, its reason too, is "
                                           f"written to {js})"), err
    doc = json.loads(js.read_text())
    assert [(r["controller"], r["margin"], r["status"]) for r in doc["searches"]] == [("acrc", "gain", "failed"),
                                                                                      ("acrc", "delay", "failed")]
    assert all("JSBSim cannot evaluate this model as it runs" in r["reason"] for r in doc["searches"])


def test_a_study_spec_that_cannot_be_read_says_why_in_words(tmp_path, capsys):
    """Pass 68 (b, noted): a sweep.json nested 100 000 deep was "cannot be read (RecursionError)"."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    sw = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), *GRID, "--workers", "0", "--out", str(sw)]
    assert cli.main(argv) == 0
    for text, why in (("[" * 100000 + "]" * 100000, "nested deeper than a decoder reaches"), ('{"kind": ', "not JSON")):
        (sw / "sweep.json").write_text(text)
        capsys.readouterr()
        line = one_line(capsys, cli.main(argv + ["--resume"]))
        assert f"{sw / 'sweep.json'}: --resume: cannot be read as JSON ({why}" in line, line


@pytest.mark.parametrize("extra, said", [
    ('<fcs_functoin name="fcs/zzz"><function><value>1</value></function></fcs_functoin>',
     "<fcs_functoin> in a <channel>: JSBSim makes no component of it (\"Unknown FCS component\") and loads the model "
     "without it, so it changes nothing; did you mean 'fcs_function'?"),
    ("<property>fcs/qq</property>", "<property> in a <channel>: JSBSim makes no component of it (\"Unknown FCS "
     "component\") and loads the model without it, so it changes nothing; a <property> is declared at the top of its "
     "<system>, outside the channels"),
])
def test_a_channels_element_jsbsim_makes_no_component_of_is_refused(tmp_path, capsys, extra, said):
    """Found this sitting: a misspelt <fcs_functoin> in a system's channel, or a <property> declared
    inside one, was passed over by JSBSim with a line on its log ("Unknown FCS component"), which
    the harness hid, and the model flew without it; a <documentation> there is words."""
    ac = _users_uav(tmp_path, lambda t: t)
    system = Path(ac) / "bwb_uav" / "normally_aspirated_engine.xml"
    text = (airframe.REPO_SYSTEMS / "normally_aspirated_engine.xml").read_text()
    assert '<channel name="Fuel">' in text
    n = text[:text.index('<channel name="Fuel">')].count("\n") + 2      # the line after it, where the element is
    system.write_text(text.replace('<channel name="Fuel">', '<channel name="Fuel">\n<documentation>x</documentation>'
                                   + extra, 1))
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert line == f"acrc-jsb: error: {system}, line {n}: {said}", line


def test_what_jsbsim_passes_over_as_it_loads_a_users_model_is_warned_about(tmp_path, capsys):
    """Found this sitting: a <clipto> without its <max> ("Element <max> is missing, <clipto> is
    ignored."), and the like, flew without the clip: JSBSim's words went to a log the harness
    hides. They are a warning, with JSBSim's file and line, once."""
    ac = _users_uav(tmp_path, lambda t: t)
    system = Path(ac) / "bwb_uav" / "normally_aspirated_engine.xml"
    text = (airframe.REPO_SYSTEMS / "normally_aspirated_engine.xml").read_text()
    clip = "<clipto><min>0</min><max>1</max></clipto>"
    n = text[:text.index(clip)].count("\n") + 1
    system.write_text(text.replace(clip, "<clipto><min>0</min></clipto>", 1))
    argv = ["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]
    assert cli.main(argv) == 0 and cli.main(argv) == 0
    err = capsys.readouterr().err
    assert err.count(f"acrc-jsb: warning: {system}, line {n}: JSBSim, loading the model, says \"Element <max> is "
                     "missing, <clipto> is ignored.\": what it passes over changes nothing in the flight") == 1, err


def test_an_engine_set_value_beyond_the_largest_float_says_it_reads_as_inf(tmp_path, capsys):
    """Pass 69 (a3): engine.set = 1e400 was "engine.set.fault/pitch-damping-factor = inf: must be
    finite", without the reason every other field gives, and its key unquoted."""
    ac = _users_uav(tmp_path, lambda t: t + '\n[engine.set]\n"fault/pitch-damping-factor" = 1e400\n')
    line = one_line(capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))
    assert line.endswith("profile.toml: engine.set.'fault/pitch-damping-factor' = inf: must be finite (inf, or a "
                         "number beyond the largest float, about 1.8e+308, which reads as inf)"), line


def test_an_option_said_to_change_nothing_is_the_same_study_on_resume(tmp_path, capsys):
    """Pass 69 (b1): --aircraft naming the scenario's own aircraft, and a --set equal to the value
    in force, were warned to change nothing, yet the spec kept them as typed, so a --resume with the
    option left out (or added) was refused as "a different study"."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + '[controllers]\nrun = ["baseline", "acrc"]\n')
    sw = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), *GRID, "--controllers", "baseline", "--workers", "0", "--out", str(sw)]
    assert cli.main(argv + ["--aircraft", "bwb_uav"]) == 0
    assert "is the scenario's own aircraft" in capsys.readouterr().err
    assert cli.main(argv + ["--resume"]) == 0, capsys.readouterr().err
    assert json.loads((sw / "sweep.json").read_text())["aircraft"] is None
    (tmp_path / "g.toml").write_text(f'name = "g"\n[[scenarios]]\nscenario = "{scen}"\nvariants = ["calm"]\n')
    ev = tmp_path / "ev"
    argv = ["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline,acrc", "--workers", "0",
            "--out", str(ev)]
    from acrc_jsb.studies import scenario as SC, runner

    order = runner.element_settings(SC.load(str(scen)), "acrc")[1]["order"]     # the order in force
    capsys.readouterr()
    assert cli.main(argv + ["--set", f"acrc.order={order}"]) in (0, 1)
    assert f"--set acrc.order = {order}: is the value in force in every flight" in capsys.readouterr().err
    assert cli.main(argv + ["--resume"]) in (0, 1), capsys.readouterr().err
    assert json.loads((ev / "suite.json").read_text())["settings"] == {}


# --- the seventieth pass -------------------------------------------------------------------------
@pytest.mark.parametrize("old, new, file, said", [
    ("<sense>1</sense>", "<sense>\u0661</sense>", "bwb_uav.xml", "<sense> in {f}, line {n} holds '\u0661'"),
    ('<diameter unit="IN"> 28 </diameter>', '<diameter unit="IN"> \uff128 </diameter>', "Engines/bwb_uav_prop.xml",
     "<diameter> in {f}, line {n} holds '\uff128'"),
    ("0.05   0.09028", "0.05   \u0660.09028", "Engines/bwb_uav_prop.xml", "<tableData> in {f}, line {n} holds "
     "'\u0660.09028'"),
    ('<property value="1">fault/pitch-damping-factor</property>',
     '<property value="1e400">fault/pitch-damping-factor</property>', "split_surface_actuators.xml",
     "This number is too large: 1e400 (<property value=\"...\"> in {f}, line {n} holds '1e400'"),
    ('<property value="1">fault/pitch-damping-factor</property>',
     '<property value="abc">fault/pitch-damping-factor</property>', "split_surface_actuators.xml",
     "but got: abc (<property value=\"...\"> in {f}, line {n} holds 'abc'"),
    ('<property value="4.91e-4">propulsion/bsfc-lb_hp_s</property>',
     '<property value="0x1C">propulsion/bsfc-lb_hp_s</property>', "normally_aspirated_engine.xml",
     "(<property value=\"...\"> in {f}, line {n} holds '0x1C'"),
])
def test_digits_of_other_scripts_and_numbers_in_attributes_are_named_where_they_stand(tmp_path, capsys, old, new,
                                                                                     file, said):
    """Pass 70 (a1): a digit of another script (Python's float() reads '\u0661', JSBSim does not) crashed
    JSBSim with the generic line, and a number JSBSim cannot read in a value="..." attribute was
    named in JSBSim's words alone, with the model's XML, which holds none."""
    _edit_and_trim(tmp_path, capsys, old, new, file, said)


def test_a_scenarios_own_controller_list_is_judged_under_controllers(tmp_path, capsys):
    """Pass 70 (a2): with --controllers (or the API's controllers=), a scenario's own run =
    ["baseline", "bogus"], [] or a name twice flew, exit 0, in silence."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    for run, said in (('["baseline", "bogus"]', "controllers.run = 'bogus': unknown controller"),
                      ("[]", "controllers.run = []: name at least one controller"),
                      ('["baseline", "baseline"]', "controllers.run = ['baseline', 'baseline']: names a controller twice")):
        scen = tmp_path / "s.toml"
        scen.write_text(BARE + f"[controllers]\nrun = {run}\n")
        line = one_line(capsys, cli.main(["run", "--scenario", str(scen), "--controllers", "baseline", "--no-plots",
                                          "--out", str(tmp_path / "o")]))
        assert f"{scen}: {said}" in line, line
        with pytest.raises(AcrcError, match=re.escape(said)):
            api.Flight(str(scen), controllers=["baseline"])
    assert not (tmp_path / "o").exists()


def test_a_process_that_met_a_model_jsbsim_cannot_tear_down_exits_whole(tmp_path):
    """Found this sitting (CI): a model whose load failed part-way in this process (an engine
    file's <power>nan</power>: JSBSim returns False) was kept undestroyed only while the module's
    list lived; the interpreter's exit cleared it and JSBSim's destructor crashed the process
    (SIGSEGV, status 139) after every test had passed. A script using the API that caught the
    error exits as it means to."""
    import subprocess
    import sys

    ac = _users_uav(tmp_path, lambda t: t)
    engine = Path(ac) / "bwb_uav" / "Engines" / "bwb_uav_engine.xml"
    engine.write_text(engine.read_text().replace("13970.0", "nan", 1))
    code = ("import sys\nfrom acrc_jsb.errors import AcrcError\nfrom acrc_jsb.sim.jsbsim_adapter import Simulator\n"
            f"try:\n    Simulator('bwb_uav', {str(ac)!r}, 0.01)\nexcept AcrcError as exc:\n"
            "    print('refused:', str(exc)[:60])\nsys.exit(0)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "refused: " in p.stdout, (p.returncode, p.stdout, p.stderr[-500:])


# --- the seventy-first pass ----------------------------------------------------------------------
DAMPING = '<property value="1">fault/pitch-damping-factor</property>'


@pytest.mark.parametrize("new, said", [
    ('<property value="">fault/pitch-damping-factor</property>', "{f}, line {n}: <property value=\"\">: an empty "
     "value, which JSBSim reads as 0, in silence; give the property's number, or leave value out for 0"),
    ('<property Value="1">fault/pitch-damping-factor</property>', "{f}, line {n}: <property Value=\"1\">: JSBSim reads "
     "no such attribute of a <property> (it reads value, persistent), so it changes nothing, as if it were not there"),
    ('<property value="1e-400">fault/pitch-damping-factor</property>', "{f}, line {n}: <property value=\"1e-400\">: a "
     "number so small that it reads as 0"),
    ('<property value="1\u00a0">fault/pitch-damping-factor</property>', "but got: 1 (<property value=\"...\"> in {f}, "
     "line {n} holds '1\\xa0'"),
    ('<property value=" ">fault/pitch-damping-factor</property>', "but only got spaces (<property value=\"...\"> in "
     "{f}, line {n} holds ' '"),
])
def test_what_jsbsim_reads_in_silence_as_other_than_written_is_named(tmp_path, capsys, new, said):
    """Pass 71 (a1-a3): a <property value=""> flew as 0 (the pitch damping lost), exit 0, in silence,
    as did a misspelt Value="1" and a value="1e-400"; a value with a no-break space was blamed on
    every "1" of the model ('<sense> in bwb_uav.xml, line 122'), since Python's strip() drops it and
    JSBSim's does not; a value of blanks was JSBSim's "only got spaces" alone."""
    _edit_and_trim(tmp_path, capsys, DAMPING, new, "split_surface_actuators.xml", said)


@pytest.mark.parametrize("argv, said", [
    (["design", "--json", "/proc/version", "--force", "--no-check"], "/proc: --json = '/proc/version': its folder "
     "cannot be written: no file can be made in this folder (a virtual file system, such as /proc;"),
    (["run", "--scenario", "case1", "--duration-s", "2", "--out", "/proc/self/x"], "/proc/self: --out = "
     "'/proc/self/x': cannot write there: no file can be made in this folder (a virtual file system, such as /proc;"),
])
def test_a_folder_no_file_can_be_made_in_is_not_said_to_be_missing(argv, said, capsys):
    """Pass 71 (b1): /proc and /proc/self were refused as "No such file or directory" (the kernel's
    ENOENT, passed on as it is), though both are there."""
    if not Path("/proc/self").is_dir():
        pytest.skip("no /proc here")
    assert said in one_line(capsys, cli.main(argv))


# --- the seventy-second pass ---------------------------------------------------------------------
@pytest.mark.parametrize("where, argv, said", [
    ("scenario", None, "{s}, line 6: 1e-400: a number so small that it reads as 0 (below the smallest float, about "
     "4.9e-324); give it as 0, or the number meant"),
    ("trim", ["trim", "--altitude-m", "1e-400", "--speed-kmh", "120"], "argument --altitude-m: invalid float value: "
     "'1e-400' (so small that it reads as 0: below the smallest float, about 4.9e-324)"),
    ("duration", ["run", "--scenario", "case1", "--duration-s", "1e-400"], "argument --duration-s: invalid float value: "
     "'1e-400' (so small that it reads as 0"),
])
def test_a_number_below_the_smallest_float_is_refused_as_written(tmp_path, capsys, where, argv, said):
    """Pass 72 (a1): k_theta = 1e-400 in a scenario flew as 0 (the pitch loop switched off) in
    silence, where 1e-300 was refused; so did --set's and trim's 1e-400 (trim "at 0 m"), and the
    refusals that came named the value as read (--duration-s = 0.0)."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + "[controllers.baseline.gains]\nk_theta = 1e-400\n")
    if argv:                                     # argparse's own error: status 2 by SystemExit
        with pytest.raises(SystemExit) as exit_:
            cli.main(argv)
        assert exit_.value.code == 2 and said in capsys.readouterr().err
        return
    line = one_line(capsys, cli.main(["run", "--scenario", str(scen), "--no-plots", "--out", str(tmp_path / "o")]))
    assert said.format(s=scen) in line, line
    if where == "scenario":
        (tmp_path / "g.toml").write_text(f'name = "g"\n[[scenarios]]\nscenario = "{scen}"\nvariants = ["calm"]\n')
        scen.write_text(BARE)
        line = one_line(capsys, cli.main(["evaluate", "--suite", str(tmp_path / "g.toml"), "--controllers", "baseline",
                                          "--set", "baseline.gains={k_theta = 1e-400}", "--out", str(tmp_path / "e")]))
        assert "--set = 'baseline.gains={k_theta = 1e-400}': 1e-400: a number so small that it reads as 0" in line
    from acrc_jsb.errors import reads_as_zero

    assert reads_as_zero("1e-400") and reads_as_zero("-0.1e-330") and not reads_as_zero("0e5")
    assert not reads_as_zero("-0.0") and not reads_as_zero("5e-324")


GAIN = "<gain>30.0</gain>"


@pytest.mark.parametrize("old, new, said", [
    (GAIN, "<gain></gain>", "The element <gain> must either contain a value number or a property name. (<gain> in {f}, "
     "line {n} holds no number; give it its number)"),
    (GAIN, "<gain>28abc</gain>", "name must begin with alpha or '_' in '28abc'"),
    (GAIN, "<gain>28abc</gain>", "(<gain> in {f}, line {n} holds '28abc'"),
    (GAIN, "<gain>\u00a030.0</gain>", "(<gain> in {f}, line {n} holds '\\xa030.0'"),
    ('<property value="1">fault/engine-power-factor</property>',
     '<property value="1" value2="3">fault/engine-power-factor</property>', "{f}, line {n}: <property value2=\"3\">: "
     "JSBSim reads no such attribute of a <property> (it reads value, persistent), so it changes nothing"),
])
def test_a_components_empty_or_unreadable_number_is_named_where_it_stands(tmp_path, capsys, old, new, said):
    """Pass 72 (a2-a4): an empty <gain> of a component was JSBSim's words alone, naming the model's
    XML; a <gain>28abc</gain> or one with a no-break space was JSBSim's "name must begin with alpha"
    at the component's line; a <property value="1" value2="3"> was said to start at 0."""
    _edit_and_trim(tmp_path, capsys, old, new, "split_surface_actuators.xml", said)


@pytest.mark.parametrize("argv, said", [
    (["reproduce", "--quick", "--out", "/proc/rr"], "/proc: --out = '/proc/rr': cannot be written: no file can be made "
     "in this folder (a virtual file system"),
    (["run", "--scenario", "case1", "--duration-s", "2", "--out", "/proc/a/b/c"], "/proc/a/b: --out = '/proc/a/b/c': "
     "its folder cannot be created: no folder can be made in /proc (a virtual file system"),
])
def test_a_folder_under_a_virtual_file_system_is_not_said_to_be_missing(argv, said, capsys):
    """Pass 72 (b1): reproduce --out /proc/rr, and run --out /proc/a/b/c, were "No such file or
    directory"."""
    if not Path("/proc/self").is_dir():
        pytest.skip("no /proc here")
    assert said in one_line(capsys, cli.main(argv))


def test_an_out_link_to_no_folder_is_not_advised_as_a_folder(tmp_path, capsys):
    """Pass 72 (b2): run --out at a link to a file (or to nothing) said "give the folder it names"."""
    (tmp_path / "afile").write_text("hi\n")
    for target, what in ((tmp_path / "afile", "a file"), (tmp_path / "gone", "nothing")):
        link = tmp_path / f"ln_{target.name}"
        link.symlink_to(target)
        line = one_line(capsys, cli.main(["run", "--scenario", "case1", "--duration-s", "2", "--out", str(link)]))
        assert f"is a symbolic link; it names {str(target)!r}, which is {what}, no folder; give another --out" in line
    assert (tmp_path / "afile").read_text() == "hi\n"


@pytest.mark.parametrize("name", ["ACRC_JSB_CACHE_DIR", "NUMBA_CACHE_DIR"])
def test_a_cache_folder_of_blanks_alone_is_refused_before_it_is_made(tmp_path, name):
    """Pass 72 (b3): ACRC_JSB_CACHE_DIR='  ' made a folder named '  ' in the working folder."""
    import subprocess
    import sys

    env = {**os.environ, name: "  ", "HOME": str(tmp_path)}
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "list"], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 2 and p.stderr.strip() == (f"acrc-jsb: error: environment: {name} = '  ': blanks alone are "
                                                      "no folder's name; give a folder, or unset it"), p.stderr
    assert list(tmp_path.iterdir()) == []


# --- the seventy-third pass ----------------------------------------------------------------------
def test_an_aircraft_folder_that_cannot_be_read_is_bad_input(tmp_path, capsys):
    """Pass 73 (a1): --aircraft-dir /proc/1 (a subfolder this user may not enter) ended in exit 3, "a
    runtime fault" (Path.is_file raised PermissionError), and the API in a bare PermissionError."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    locked = next((p for p in (Path("/proc/1/fdinfo"), Path("/proc/1/fd")) if p.is_dir() and not os.access(p, os.R_OK)
                   or _unreadable(p)), None)
    if locked is None:
        pytest.skip("no folder here this user cannot read")
    line = one_line(capsys, cli.main(["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft-dir",
                                      str(locked)]))
    assert f"{locked}: --aircraft-dir = {str(locked)!r}: cannot be read (Permission denied)" in line
    assert "holds no bwb_uav/bwb_uav.xml" in one_line(capsys, cli.main(
        ["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft-dir", str(locked.parent)]))
    with pytest.raises(AcrcError):
        api.Flight("nominal", aircraft_dir=str(locked.parent))


def _unreadable(path):
    try:
        list(path.iterdir())
        return False
    except PermissionError:
        return True
    except OSError:
        return False


def test_study_and_reproduce_outs_through_links_to_nothing_are_said_so(tmp_path, capsys):
    """Pass 73 (b2-b4): sweep, evaluate and reproduce told a user to "give the folder itself" of a
    link to a file or to nothing; an --out under a link to nothing was "File exists"; reproduce
    --out /proc/self/x gave no reason."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    dang = tmp_path / "dang"
    dang.symlink_to(tmp_path / "nothing")
    sweep = ["sweep", "--scenario", str(scen), *GRID, "--workers", "0", "--out"]
    for argv in (sweep + [str(dang)], ["reproduce", "--quick", "--no-plots", "--out", str(dang)]):
        assert f"is a symbolic link; it names {str(tmp_path / 'nothing')!r}, which is nothing, no folder; give another " \
               "--out" in one_line(capsys, cli.main(argv))
    for argv in (sweep + [str(dang / "x")], ["reproduce", "--quick", "--out", str(dang / "x")],
                 ["run", "--scenario", str(scen), "--no-plots", "--out", str(dang / "x" / "y")]):
        line = one_line(capsys, cli.main(argv))
        assert f"{dang}: --out = " in line and "is a symbolic link to nothing" in line, line
    assert not (tmp_path / "nothing").exists()
    if Path("/proc/self").is_dir():
        assert "/proc/self: --out = '/proc/self/x': cannot be written: no file can be made in this folder" in one_line(
            capsys, cli.main(["reproduce", "--quick", "--no-plots", "--out", "/proc/self/x"]))


def test_a_sweep_grid_below_the_smallest_float_and_a_resume_with_no_records_are_said(tmp_path, capsys):
    """Pass 73 (b1, b5): --altitude-m 1e-400:200:2 was flown, or refused, as 0; a --resume whose
    records were gone flew every flight again saying nothing of it."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE)
    line = one_line(capsys, cli.main(["sweep", "--scenario", str(scen), "--altitude-m", "1e-400:200:2", "--speed-kmh",
                                      "120:120:1", "--out", str(tmp_path / "z")]))
    assert "--altitude-m = '1e-400:200:2': 1e-400 is so small that it reads as 0" in line
    sw = tmp_path / "sw"
    argv = ["sweep", "--scenario", str(scen), "--altitude-m", "200:300:2", "--speed-kmh", "120:120:1", "--workers", "0",
            "--out", str(sw)]
    assert cli.main(argv) == 0
    (sw / "cells.jsonl").unlink()
    capsys.readouterr()
    assert cli.main(argv + ["--resume"]) == 0
    assert f"acrc-jsb: {sw / 'cells.jsonl'}: no flights recorded (no such file); all 2 to fly" in capsys.readouterr().err


# --- the seventy-fourth pass ---------------------------------------------------------------------
def test_an_aircraft_folder_or_model_file_that_cannot_be_looked_at_is_bad_input(tmp_path, capsys):
    """Pass 74 (a1, a2): --aircraft-dir /proc/1/root (os.stat refused), a scenario's aircraft_dir
    there, a link to it as the aircraft's folder, and an Engines folder linked there were exit 3,
    "a runtime fault" (a bare PermissionError in the API)."""
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    locked = Path("/proc/1/root")
    try:
        locked.is_dir()
        pytest.skip("nothing here this user may not look at")
    except PermissionError:
        pass
    trim = ["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft-dir"]
    assert "/proc/1/root: --aircraft-dir = '/proc/1/root': cannot be read (Permission denied)" in one_line(
        capsys, cli.main(trim + [str(locked)]))
    (tmp_path / "pd").mkdir()
    (tmp_path / "pd" / "bwb_uav").symlink_to(locked)
    assert "its bwb_uav cannot be read (Permission denied)" in one_line(capsys, cli.main(trim + [str(tmp_path / "pd")]))
    ac = tmp_path / "pd2" / "bwb_uav"
    ac.mkdir(parents=True)
    for name in ("bwb_uav.xml", "profile.toml"):
        shutil.copy(airframe.REPO_AIRCRAFT / "bwb_uav" / name, ac / name)
    (ac / "Engines").symlink_to(locked)
    line = one_line(capsys, cli.main(trim + [str(tmp_path / "pd2")]))
    assert f"{ac / 'Engines' / 'bwb_uav_engine'}: cannot be looked at (Permission denied), where JSBSim would look " \
           f"for a file {ac / 'bwb_uav.xml'} refers to" in line, line
    scen = tmp_path / "s.toml"
    scen.write_text(f'aircraft_dir = "{locked}"\n' + BARE)
    assert one_line(capsys, cli.main(["run", "--scenario", str(scen), "--no-plots", "--out",
                                      str(tmp_path / "o")])).startswith(f"acrc-jsb: error: {scen}: ")
    with pytest.raises(AcrcError, match="cannot be read"):
        api.Flight("nominal", aircraft_dir=str(locked))



def test_a_compile_cache_through_a_link_to_nothing_is_said_so(tmp_path):
    """Pass 74 (b1): ACRC_JSB_CACHE_DIR under a link to nothing warned "the compile cache cannot be
    written (File exists)"."""
    import subprocess
    import sys

    dang = tmp_path / "dang"
    dang.symlink_to(tmp_path / "nothing")
    env = {**os.environ, "ACRC_JSB_CACHE_DIR": str(dang / "sub"), "HOME": str(tmp_path)}
    env.pop("NUMBA_CACHE_DIR", None)
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.launch", "list"], env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0 and f"the compile cache cannot be written ({dang} is a symbolic link to nothing " \
        f"({str(tmp_path / 'nothing')!r})" in p.stderr and "File exists" not in p.stderr, p.stderr
    assert not (tmp_path / "nothing").exists()


def test_a_time_further_from_a_step_than_a_floats_rounding_is_refused_not_flown_as_the_step(tmp_path, capsys):
    """Pass 75 (a1): a duration or an event time within a millionth of a step of one
    (10.000000001 s at 100 Hz) was flown as that step, with no word, and a --duration-s written so
    escaped the warning that it changes nothing. Within a float's own rounding (0.1 * 3) it is the step."""
    from acrc_jsb import api, schema
    from acrc_jsb.errors import AcrcError

    assert schema.whole_steps(0.1 * 3, 10) == 3 and schema.whole_steps(2.0, 100.0) == 200
    assert schema.whole_steps(10.000000001, 100) is None and schema.whole_steps(10.0000000000001, 100) is None
    assert all(schema.whole_steps(float(schema.step_time(n, 7)), 7) == n for n in range(200))
    out = str(tmp_path / "o")
    for text, said in ((BARE.replace("duration_s = 2.0", "duration_s = 2.000000001"),
                        "duration_s = 2.000000001: must be a whole number of simulation steps (1/sim_hz = 0.01 s): "
                        "2 or 2.01"),
                       (BARE + "[[commands]]\ntime_s = 1.000000001\naltitude_change_m = 10.0\n",
                        "commands[0].time_s = 1.000000001: must be a whole number of control steps"),
                       (SHORT + "[controllers.acrc]\ndelay_s = 0.010000001\n",
                        "controllers.acrc.delay_s = 0.010000001: must be a whole number of control steps")):
        scen = tmp_path / "s.toml"
        scen.write_text(text)
        assert said in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", out, "--no-plots"]))
    scen.write_text(BARE)
    assert "--duration-s = 2.000000001: must be a whole number of simulation steps" in one_line(
        capsys, cli.main(["run", "--scenario", str(scen), "--out", out, "--no-plots", "--duration-s", "2.000000001"]))
    with pytest.raises(AcrcError, match="must be a whole number of simulation steps"):
        api.Flight(str(scen), duration_s=2.000000001, controllers=["baseline"]).fly()
    assert not (tmp_path / "o").exists()


def test_a_numba_cache_dir_that_is_a_file_is_said_to_be_no_folder(tmp_path, monkeypatch, capsys):
    """Pass 75 (a2): NUMBA_CACHE_DIR naming a file or a device warned '(File exists)', where
    ACRC_JSB_CACHE_DIR naming the same said '(Not a directory)'."""
    from acrc_jsb.control import jit

    (tmp_path / "f").write_text("mine")
    for variable in ("NUMBA_CACHE_DIR", "ACRC_JSB_CACHE_DIR"):
        for path in (str(tmp_path / "f"), os.devnull):
            monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
            monkeypatch.setenv(variable, path)
            capsys.readouterr()
            assert jit._writable_cache() is None
            err = capsys.readouterr().err
            assert f"{path} (from {variable}): the compile cache cannot be written (Not a directory)" in err and \
                "File exists" not in err, err
    assert (tmp_path / "f").read_text() == "mine"


def test_a_control_rate_further_from_a_divisor_than_a_floats_rounding_is_refused(tmp_path, capsys):
    """Pass 76 (a1): control_hz = 50.0000000001 was taken as half of 100 Hz by a tolerance of a
    billionth, and then 5.0 s, a control step, was refused by pass 75's check, and 4.99999999999 s,
    none, flown as one. It is refused, with the rates that would be, written to read back as them."""
    from acrc_jsb import schema

    assert schema.whole_multiple(100.0, 50.0) == 2 and schema.whole_multiple(100.0, 100 / 3) == 3
    assert schema.whole_multiple(100.0, 50.0000000001) is None and schema.whole_multiple(100.0, 150.0) is None
    head = "duration_s = 2.0\n[rates]\nsim_hz = 100\ncontrol_hz = {}\n" + BARE.replace("duration_s = 2.0\n", "")
    scen, out = tmp_path / "s.toml", str(tmp_path / "o")
    for hz, said in (("50.0000000001", "rates.control_hz = 50.0000000001: sim_hz (100) must be a whole multiple of "
                                       "control_hz: 100 or 50 would be"),
                     ("33.3333333333", "control_hz: 33.333333333333336 or 25 would be")):
        scen.write_text(head.format(hz) + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 5.0\n")
        assert said in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", out, "--no-plots"]))
    scen.write_text(head.format("33.333333333333336") + "[[commands]]\ntime_s = 0.99\naltitude_change_m = 5.0\n")
    assert cli.main(["run", "--scenario", str(scen), "--out", out, "--no-plots", "--controllers", "baseline"]) == 0
    capsys.readouterr()


def test_an_increment_a_float_cannot_hold_fails_the_element(tmp_path, monkeypatch):
    """Pass 76 (a2): an evaluate() of long doubles beyond the largest float (1e400) passed the
    finiteness check as long doubles, and was flown as inf: the full authority, with status ok."""
    from acrc_jsb.control.element import checked_increment
    from acrc_jsb.errors import ElementError

    if np.finfo(np.longdouble).max <= np.finfo(np.float64).max:
        pytest.skip("this platform's long double is a double")
    with pytest.raises(ElementError, match="must be two finite real numbers"):
        checked_increment(np.array([np.longdouble("1e400"), 0], dtype=np.longdouble), 0.0)
    got = checked_increment(np.array([np.longdouble("0.5"), 1], dtype=np.longdouble), 0.0)
    assert got.dtype == np.float64 and list(got) == [0.5, 1.0]
    _plugin(tmp_path, monkeypatch, "long_inc", PLAIN + "    def evaluate(self, x):\n        import numpy as np\n"
            "        return np.array([np.longdouble('1e400'), 0], dtype=np.longdouble)\n")
    assert _run_text(tmp_path, BARE, "--controllers", "baseline,long_inc:E") == 0
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["controllers"]["long_inc:E"]["status"] == "failed" and \
        "it must be two finite real numbers" in doc["controllers"]["long_inc:E"]["reason"]


@pytest.mark.parametrize("events,said", [
    ("[[commands]]\ntime_s = 1.0\naltitude_change_m = 10.0\n[[commands]]\ntime_s = 1.0000000000000002\n"
     "altitude_change_m = -10.0\n", "commands[1].time_s = 1.0000000000000002: commands[0] sets the altitude command at "
                                    "the same time"),
    ("[[faults]]\ntime_s = 1.0000000000000002\nkind = 'engine_power'\nfactor = 0.2\n"
     "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\nfactor = 0.9\n",
     "faults[1].time_s = 1.0: faults[0] is a engine_power fault at the same time"),
])
def test_two_events_on_one_step_written_a_float_apart_are_at_the_same_time(events, said, tmp_path, capsys):
    """Two events on one control step written a unit in the last place apart (both are step 100,
    whole_steps) passed the exact == of the 'same time' checks, and the later replaced the earlier unseen."""
    scen = tmp_path / "s.toml"
    scen.write_text(BARE + events)
    assert said in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"),
                                              "--no-plots"]))


@pytest.mark.parametrize("initial,said", [
    ("altitude_m = 4499.999999999999\nspeed_factor_of_design = 1.0\n",
     "initial.altitude_m = 4499.999999999999: on the edge of bwb_uav's envelope, altitude_m from 0 to 4500 m (its "
     "profile's [envelope]; a flight starts inside its edges, not on them (within 4.5e-06 m of one, a billionth of "
     "its scale))"),
    ("altitude_above_design_m = 0.0\nspeed_kmh = 159.9999999\n", "initial.speed_kmh = 159.9999999: on the edge of"),
    ("altitude_above_design_m = 0.0\nspeed_kmh = 160.0\n", "initial.speed_kmh = 160: on the edge of"),
])
def test_a_start_within_the_resolution_of_the_envelopes_edge_is_on_it(initial, said, tmp_path, capsys):
    """Pass 77 (a1): a start a float's step (or 1e-7) inside the envelope's edge passed the exact
    test of 'on it', and every controller left the envelope in its first step, exit 0, with no word."""
    scen = tmp_path / "s.toml"
    scen.write_text("duration_s = 2.0\n[initial]\n" + initial)
    assert said in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"),
                                              "--no-plots"]))
    assert not (tmp_path / "o").exists()


def test_bounds_and_rates_in_a_refusal_are_shown_as_written(tmp_path, capsys):
    """Pass 77 (a2, a3): a refusal showed sim_hz 99.99999999 as 100, and an envelope of
    [0, 1234.567] as 'from 0 to 1234.57', beside 1234.568, which then looked inside it."""
    scen = tmp_path / "s.toml"
    scen.write_text("duration_s = 2.0\n[rates]\nsim_hz = 99.99999999\ncontrol_hz = 50\n" +
                    BARE.replace("duration_s = 2.0\n", ""))
    assert "rates.control_hz = 50.0: sim_hz (99.99999999) must be a whole multiple of control_hz: 99.99999999 or " \
           "49.999999995 would be" in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out",
                                                                 str(tmp_path / "o"), "--no-plots"]))
    ac = _users_uav(tmp_path, lambda t: t.replace("altitude_m = [0.0, 4500.0]", "altitude_m = [0.0, 1234.567]"))
    assert "--altitude-m = 1234.568: outside bwb_uav's envelope, altitude_m from 0 to 1234.567 m" in one_line(
        capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "1234.568", "--speed-kmh", "120"]))
    prof = Path(ac) / "bwb_uav" / "profile.toml"
    text = prof.read_text()
    assert "# the paper's nominal trim\naltitude_m = 200.0" in text
    prof.write_text(text.replace("# the paper's nominal trim\naltitude_m = 200.0", "altitude_m = 1234.568"))
    assert "design_point.altitude_m = 1234.568: must lie in envelope.altitude_m = [0, 1234.567]" in one_line(
        capsys, cli.main(["trim", "--aircraft-dir", ac, "--altitude-m", "200", "--speed-kmh", "120"]))


def test_a_grid_spacing_is_judged_as_written_and_its_cells_are_told_apart_in_every_summary(tmp_path, capsys):
    """Pass 77 (b1, b2): 200:200.001:2 flew and 1000:1000.001:2, points as far apart as written, was
    refused as 'points 0.001 apart; they must be at least 0.001 apart' (1000.001 - 1000 is
    0.00099999999997 in floats); and sweep.csv, worst.md and the heat maps' ticks showed 1000 and
    1000.002 m, two cells, as 1000 both."""
    from acrc_jsb.errors import AcrcError
    from acrc_jsb.studies import sweep

    assert sweep.parse_grid("1000:1000.001:2", "--altitude-m") == [1000.0, 1000.001]
    assert sweep.parse_grid("200:200.001:2", "--altitude-m") == [200.0, 200.001]
    with pytest.raises(AcrcError, match="points 0.0009 apart; they must be at least 0.001 apart"):
        sweep.parse_grid("1000:1000.0009:2", "--altitude-m")
    assert sweep.distinct_labels([200.0, 671.428571, 1142.857143]) == ["200", "671", "1143"]
    assert sweep.distinct_labels([1000.0, 1000.002]) == ["1000.000", "1000.002"]
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--scenario", str(_short(tmp_path)), "--altitude-m", "1000:1000.002:2", "--speed-kmh",
                     "120:120:1", "--workers", "0", "--out", str(out)]) == 0
    rows = (out / "sweep.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["1000", "1000.002"], rows
    assert "| 1000.002 | 120 | 0 |" in (out / "worst.md").read_text()
    capsys.readouterr()


def test_a_gust_fall_shorter_than_two_simulation_steps_is_refused(tmp_path, capsys):
    """Pass 78 (a1): fall_s of 0.015 or 0.019 s flew byte for byte as 0.02 s (JSBSim samples the
    fall at the steps), recorded as written, with no word."""
    scen = tmp_path / "s.toml"
    head = "duration_s = 3.0\n[initial]\naltitude_above_design_m = 0.0\nspeed_factor_of_design = 1.0\n[disturbances]\n"
    for fall in ("0.01", "0.019"):
        scen.write_text(head + f"gust = {{ time_s = 1.0, magnitude_mps = 5.0, rise_s = 0.5, steady_s = 0.2, "
                               f"fall_s = {fall} }}\n")
        assert f"disturbances.gust.fall_s = {fall}: shorter than 2 simulation steps (1/sim_hz = 0.01 s): JSBSim " \
               "samples the fall at the steps, so it is a drop, not a 1-cos fall" in one_line(
                   capsys, cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"]))
    scen.write_text(head.replace("[initial]", "[rates]\nsim_hz = 50\n[initial]", 1) +
                    "gust = { time_s = 1.0, magnitude_mps = 5.0, fall_s = 0.03 }\n")
    assert "give at least 0.04" in one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out",
                                                              str(tmp_path / "o"), "--no-plots"]))
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("initial,said", [
    ("altitude_above_design_m = 0.0\nspeed_kmh = 170.0\n", "initial.speed_kmh = 170: outside bwb_uav's envelope, "
     "speed_kmh from 75 to 160 km/h (its profile's [envelope]; a flight starts inside its edges, not on them)"),
    ("altitude_m = 4500.0\nspeed_factor_of_design = 1.0\n", "initial.altitude_m = 4500: on the edge of bwb_uav's "
     "envelope, altitude_m from 0 to 4500 m (its profile's [envelope]; a flight starts inside its edges, not on them)"),
])
def test_an_envelope_refusal_says_within_a_billionth_only_where_it_is(initial, said, tmp_path, capsys):
    """Pass 78 (a2): a start 10 km/h outside was told 'within 1.6e-07 km/h of one' (of an edge).
    (The value is shown as read, exactly: 170.0 is 170, as the envelope's own bounds are shown.)"""
    scen = tmp_path / "s.toml"
    scen.write_text("duration_s = 2.0\n[initial]\n" + initial)
    line = one_line(capsys, cli.main(["run", "--scenario", str(scen), "--out", str(tmp_path / "o"), "--no-plots"]))
    assert line.endswith(said) and "billionth" not in line, line


def test_a_grid_end_finer_than_a_point_is_flown_is_refused_not_rounded(tmp_path):
    """Pass 78 (b1, b2): --speed-kmh 120.0000004:120.0000004:1 flew the 120 km/h cell and recorded it
    so, and 75.0000004, inside the envelope as written, was refused as on its edge, named '75'."""
    from acrc_jsb.errors import AcrcError
    from acrc_jsb.studies import sweep

    for text in ("120.0000004:120.0000004:1", "75.0000004:120:2", "75:120.0000000001:2"):
        with pytest.raises(AcrcError, match=r"is finer than a grid point is flown \(6 decimals\)"):
            sweep.parse_grid(text, "--speed-kmh")
    assert sweep.parse_grid("75.000001:75.002001:3", "--speed-kmh") == [75.000001, 75.001001, 75.002001]
    assert sweep.parse_grid("200:3500:8", "--altitude-m")[1] == 671.428571


def test_trims_refusal_of_its_aircraft_folder_names_the_option(tmp_path, capsys):
    """Pass 79 (a1): trim --aircraft-dir named the folder 'aircraft_dir = ...' and told the user to
    'leave aircraft_dir out', where run names the option it was given."""
    (tmp_path / "empty").mkdir()
    for argv in (["trim", "--altitude-m", "200", "--speed-kmh", "120"], ["run", "--scenario", "nominal", "--out",
                                                                         str(tmp_path / "o"), "--no-plots"]):
        line = one_line(capsys, cli.main(argv + ["--aircraft-dir", str(tmp_path / "empty")]))
        assert f"--aircraft-dir = {str(tmp_path / 'empty')!r}: holds no bwb_uav/bwb_uav.xml (it holds no aircraft); " \
               "give the folder that holds the aircraft, or leave --aircraft-dir out" in line, line
        assert " aircraft_dir" not in line
