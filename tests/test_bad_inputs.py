"""The corpus of bad inputs: each gives one line naming the file, the field, the value and what is
allowed, exit status 2, no traceback, and nothing written."""
import pytest

from acrc_jsb import cli

GOOD = '''duration_s = 5.0
[initial]
altitude_above_design_m = 0.0
speed_factor_of_design = 1.0
'''

# (scenario text, extra command-line arguments, expected fragment of the one-line message)
CORPUS = [
    ("duraton_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n", [],
     "duraton_s = 5.0: unknown key; did you mean 'duration_s'?"),
    ("duration_s = 'five'\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n", [], "duration_s = 'five': must be a number"),
    ("duration_s = -5.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n", [], "duration_s = -5.0: allowed 0.1 to 36000"),
    ("[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n", [], "duration_s = None: is required"),
    ("duration_s = 5.0\n", [], "initial = None: is required"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\n", [], "initial.speed_kmh = None: is required (or speed_factor_of_design)"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\nspeed_factor_of_design = 1.0\n", [],
     "initial.speed_factor_of_design = 1.0: give speed_kmh or speed_factor_of_design, not both"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_factor = 1.0\n", [],
     "initial.speed_factor = 1.0: renamed: use speed_factor_of_design"),
    (GOOD + "[[commands]]\ntime_s = 1.0\naltitude_offset_m = 20.0\n", [],
     "commands[0].altitude_offset_m = 20.0: renamed: use altitude_change_m (relative to the initial altitude)"),
    (GOOD + "[rates]\nsim_hz = 100\ncontrol_hz = 33\n", [], "rates.control_hz = 33.0: sim_hz (100) must be a whole multiple"),
    (GOOD + "[rates]\nsim_hz = 5\n", [], "rates.sim_hz = 5: allowed 20 to 1000"),
    (GOOD + "[[commands]]\ntime_s = 9.0\naltitude_change_m = 20.0\n", [], "commands[0].time_s = 9.0: must not exceed duration_s"),
    (GOOD + "[[commands]]\ntime_s = 1.0\nheading = 30.0\n", [], "commands[0].heading = 30.0: unknown key; did you mean 'heading_deg'?"),
    (GOOD + "[controllers]\nrun = ['baseline', 'acrc', 'lqr']\n", [], "controllers.run = 'lqr': unknown controller"),
    (GOOD + "[controllers]\nrun = ['baseline', 'baseline']\n", [], "names a controller twice"),
    (GOOD + "[controllers.acrc]\norder = 2.5\n", [], "controllers.acrc.order = 2.5: must be a whole number"),
    (GOOD + "[controllers.acrc]\nchannels = ['aileron']\n", [], "controllers.acrc.channels = ['aileron']: item 0 ('aileron') allowed: elevator, throttle"),
    (GOOD + "[controllers.acrc]\nintervals = [[45.0, 20.0], [-1.0, 1.0]]\n", [], "controllers.acrc.intervals = [[45.0, 20.0], [-1.0, 1.0]]: item 0 ([45.0, 20.0]) must increase"),
    (GOOD + "[controllers.nn]\nhiden = 8\n", [], "controllers.nn.hiden = 8: unknown key; did you mean 'hidden'?"),
    (GOOD + "[controllers.baseline.gains]\nk_thetaa = 2.0\n", [], "k_thetaa = 2.0: unknown baseline gain (did you mean 'k_theta'?)"),
    (GOOD + "[controllers.baseline.gains]\nwashout_tau_s = 0.0\n", [], "washout_tau_s = 0.0: must be positive"),
    (GOOD + "[disturbances]\nturbulence = { severity = 12 }\n", [], "disturbances.turbulence.severity = 12: allowed 1 to 7"),
    (GOOD + "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\n", [], "faults[0].factor = None: is required"),
    ("aircraft = 'c173'\n" + GOOD, [], "aircraft = 'c173': "),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 60.0\n", [],
     "trim at altitude_m = 200, airspeed_kmh = 60: JSBSim finds no steady level flight there"),
    ("duration_s = = 5\n", [], "not valid TOML"),
    (GOOD, ["--duration-s", "-3"], "--duration-s = -3.0: allowed 0.1 to 36000"),
    (GOOD, ["--controllers", ","], "--controllers = ',': give a comma-separated list"),
]


@pytest.mark.parametrize("text,extra,message", CORPUS, ids=[f"bad{k:02d}" for k in range(len(CORPUS))])
def test_bad_input_corpus(tmp_path, capsys, text, extra, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code = cli.main(["run", "--scenario", str(path), "--out", str(out), "--no-plots", *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("acrc-jsb: error: "), err
    assert message in err[0], err[0]
    assert not out.exists()


def test_unreadable_aircraft_xml(tmp_path, capsys):
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "broken.xml").write_text("<fdm_config name='broken'><metrics>")
    code = cli.main(["trim", "--altitude-m", "200", "--speed-kmh", "120", "--aircraft", "broken",
                     "--aircraft-dir", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "broken.xml" in err[0] and "Traceback" not in err[0]


def test_output_path_that_is_a_file(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    p = tmp_path / "s.toml"
    p.write_text(GOOD)
    code = cli.main(["run", "--scenario", str(p), "--out", str(tmp_path / "file"), "--force"])
    err = capsys.readouterr().err
    assert code == 2 and "is a file; give a folder" in err


def test_debug_shows_the_traceback(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("duraton_s = 1\n")
    with pytest.raises(Exception, match="duraton_s"):
        cli.main(["--debug", "run", "--scenario", str(p)])
