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
    ("[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\n", [], "duration_s = (not given): is required"),
    ("duration_s = 5.0\n", [], "initial = (not given): is required"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\n", [], "initial.speed_kmh = (not given): is required (or speed_factor_of_design)"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 120.0\nspeed_factor_of_design = 1.0\n", [],
     "initial.speed_factor_of_design = 1.0: give speed_kmh or speed_factor_of_design, not both"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_factor = 1.0\n", [],
     "initial.speed_factor = 1.0: renamed: use speed_factor_of_design"),
    (GOOD + "[[commands]]\ntime_s = 1.0\naltitude_offset_m = 20.0\n", [],
     "commands[0].altitude_offset_m = 20.0: renamed: use altitude_change_m (relative to the initial altitude)"),
    (GOOD + "[rates]\nsim_hz = 100\ncontrol_hz = 33\n", [], "rates.control_hz = 33.0: sim_hz (100) must be a whole multiple"),
    (GOOD + "[rates]\nsim_hz = 5\n", [], "rates.sim_hz = 5: allowed 20 to 1000"),
    (GOOD + "[[commands]]\ntime_s = 9.0\naltitude_change_m = 20.0\n", [], "commands[0].time_s = 9.0: must be at least 2 control steps"),
    (GOOD + "[[commands]]\ntime_s = 1.0\nheading = 30.0\n", [], "commands[0].heading = 30.0: unknown key; did you mean 'heading_deg'?"),
    (GOOD + "[controllers]\nrun = ['baseline', 'acrc', 'lqr']\n", [], "controllers.run = 'lqr': unknown controller"),
    (GOOD + "[controllers]\nrun = ['baseline', 'baseline']\n", [], "names a controller twice"),
    (GOOD + "[controllers.acrc]\norder = 2.5\n", [], "controllers.acrc.order = 2.5: must be a whole number"),
    (GOOD + "[controllers.acrc]\nchannels = ['aileron']\n", [], "controllers.acrc.channels = ['aileron']: item 0 ('aileron') allowed: elevator, throttle"),
    (GOOD + "[controllers.acrc]\nintervals = [[45.0, 20.0], [-1.0, 1.0]]\n", [], "controllers.acrc.intervals = [[45.0, 20.0], [-1.0, 1.0]]: item 0 ([45.0, 20.0]) must increase"),
    (GOOD + "[controllers.nn]\nhiden = 8\n", [], "controllers.nn.hiden = 8: unknown key; did you mean 'hidden'?"),
    (GOOD + "[controllers.baseline.gains]\nk_thetaa = 2.0\n", [], "controllers.baseline.gains.k_thetaa = 2.0: unknown key; did you mean 'k_theta'?"),
    (GOOD + "[controllers.baseline.gains]\nwashout_tau_s = 0.0\n", [], "controllers.baseline.gains.washout_tau_s = 0.0: allowed above 0 up to 1000"),
    (GOOD + "[controllers.baseline.gains]\nk_theta = 1e6\n", [], "controllers.baseline.gains.k_theta = 1000000.0: allowed -1000 to 1000"),
    (GOOD + "[controllers.baseline.gains]\naltitude_integrator = 1\n", [], "altitude_integrator = 1: must be true or false"),
    (GOOD + "[controllers.baseline.gains]\nphi_cmd_limit_rad = 2.0\n", [], "phi_cmd_limit_rad = 2.0: allowed above 0 up to 1.5707963267948966"),
    (GOOD + "[disturbances]\nturbulence = { severity = 12 }\n", [], "disturbances.turbulence.severity = 12: allowed 1 to 7"),
    (GOOD + "[[faults]]\ntime_s = 1.0\nkind = 'engine_power'\n", [], "faults[0].factor = (not given): is required"),
    ("aircraft = 'c173'\n" + GOOD, [], "aircraft = 'c173': "),
    ("duration_s = 5.0\n[initial]\naltitude_m = 200.0\nspeed_kmh = 60.0\n", [],
     "initial.speed_kmh = 60: outside bwb_uav's envelope, speed_kmh from 75 to 160 km/h"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 4400.0\nspeed_kmh = 80.0\n", [],
     "trim at altitude_m = 4400, airspeed_kmh = 80: JSBSim finds no steady level flight there"),
    ("duration_s = = 5\n", [], "not valid TOML"),
    (GOOD, ["--duration-s", "-3"], "--duration-s = -3.0: allowed 0.1 to 36000"),
    (GOOD, ["--controllers", ","], "--controllers = ',': give a comma-separated list"),
    # classes found by the adversarial passes: names that are paths, nesting, types inside lists,
    # sizes, the envelope, the rate, empty or missing command-line values
    ('name = "../../x"\n' + GOOD, [], "name = '../../x': "),
    ('name = "/some/folder"\n' + GOOD, [], "name = '/some/folder': "),
    ("x = " + "[" * 2000 + "]" * 2000 + "\n", [], "not valid TOML"),
    (GOOD + "[controllers.acrc]\nintervals = [['a', 1.0], [-1.0, 1.0]]\n", [], "item 0 (['a', 1.0]) item 0 ('a') must be a number"),
    (GOOD + "[controllers.acrc]\ninputs = [1, 2]\n", [], "controllers.acrc.inputs = [1, 2]: item 0 (1) must be a string"),
    (GOOD + "[controllers.acrc]\nintervals = [[20.0, 45.0]]\n", [], "controllers.acrc.intervals = [[20.0, 45.0]]: one [low, high] pair per input"),
    (GOOD + "[controllers.acrc]\norder = 1000\n", [], "controllers.acrc.order = 1000: allowed 1 to 16"),
    (GOOD + "[controllers.nn]\nhidden = 100000\n", [], "controllers.nn.hidden = 100000: allowed 1 to 64"),
    (GOOD + "[controllers.acrc]\ngamma = ['3', 3.0]\n", [], "controllers.acrc.gamma = ['3', 3.0]: item 0 ('3') must be a number"),
    (GOOD + "[controllers.baseline.gains]\nk_theta = 'two'\n", [], "k_theta = 'two'"),
    ("duration_s = 5.0\n[initial]\naltitude_m = -3000.0\nspeed_kmh = 120.0\n", [], "initial.altitude_m = -3000.0: allowed"),
    ("duration_s = 5.0\n[initial]\naltitude_m = 4400.0\nspeed_kmh = 200.0\n", [],
     "initial.speed_kmh = 200: outside bwb_uav's envelope"),
    (GOOD + "[rates]\nsim_hz = 20\n", [], "at 20 Hz: JSBSim's trimmer finds no steady state at this rate, though it finds one at 100 Hz: the rate is the cause"),
    (GOOD, ["--controllers", ""], "--controllers = '': give a comma-separated list"),
    (GOOD, ["--duration-s", "nan"], "--duration-s = nan: must be finite"),
    (GOOD, ["--aircraft-dir", "surely/not/here"], "--aircraft-dir = 'surely/not/here': does not exist"),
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


def test_debug_shows_the_traceback_and_keeps_the_status(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text("duraton_s = 1\n")
    assert cli.main(["--debug", "run", "--scenario", str(p)]) == 2
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and err.strip().splitlines()[-1].startswith("acrc-jsb: error: ")
    assert "duraton_s" in err.strip().splitlines()[-1]


def test_what_a_relative_key_resolves_to_is_checked(tmp_path, capsys):
    """A step written relative to the start is held to the absolute key's range; a gust after the
    flight, a design point outside the envelope are refused."""
    cases = {
        GOOD.replace("altitude_above_design_m = 0.0", "altitude_above_design_m = 3000.0")
        + "[[commands]]\ntime_s = 1.0\naltitude_change_m = 19000.0\n":
            "commands[0].altitude_change_m = 19000.0: resolves to altitude_m = 22200",
        GOOD + "[disturbances]\ngust = { time_s = 5000.0, magnitude_mps = 3.0 }\n":
            "disturbances.gust.time_s = 5000.0: must be at least 2 control steps (1/control_hz = 0.01 s) before duration_s (5)",
        GOOD + "[design_point]\naltitude_m = 15000.0\nspeed_kmh = 120.0\n":
            "design_point.altitude_m = 15000: outside bwb_uav's envelope",
    }
    for text, message in cases.items():
        path = tmp_path / "bad.toml"
        path.write_text(text)
        code = cli.main(["run", "--scenario", str(path), "--out", str(tmp_path / "out"), "--no-plots"])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and message in err[0], err
