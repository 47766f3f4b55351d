"""What the adversarial passes found, each class kept as a test: one line and exit 2 for a bad
input, nothing written or lost, nothing accepted and then ignored."""
import json
import math
import shutil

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
    (["margins", "--scenario", "case2", "--out", "x", "--workers", "0"], "--out, --workers = given with --scenario"),
    (["margins", "--controllers", "baseline"], "the baseline is the reference, not an adaptive element"),
    (["tune", "--controllers", "baseline"], "--controllers = 'baseline': the tuning grid covers acrc, nn only"),
    (["tune", "--controllers", "zzz"], "--controllers = 'zzz': the tuning grid covers"),
    (["run", "--scenario", "case1", "--scenario", "case2"], "--scenario given twice"),
    (["run", "--scenario", "case1", "--duration-s", "abc"], "invalid float value: 'abc'"),
    (["run", "--scenario", "case1", "--bogus"], "unrecognized arguments: --bogus"),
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
    """A --resume started while the first sweep still writes the same folder: the folder's lock
    holds the first one's process id (here: a process that is alive, this test's parent)."""
    import os

    out = tmp_path / "sw"
    (tmp_path / ".sw.lock").write_text(f"{os.getppid()}\n")
    status = cli.main(["sweep", "--scenario", "case1", *GRID, "--workers", "0", "--out", str(out)])
    assert f"another acrc-jsb process ({os.getppid()}) is writing this folder" in one_line(capsys, status)
    assert not out.exists()
