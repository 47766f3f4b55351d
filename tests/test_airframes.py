"""Other airframes: stock JSBSim aircraft of different layouts flown with their profiles and an
automatically designed baseline (acrc_jsb.control.design.auto_gains)."""
import numpy as np
import pytest

from acrc_jsb.sim import airframe
from acrc_jsb.outputs import metrics
from acrc_jsb.studies import runner, scenario
from acrc_jsb.errors import AircraftError, ScenarioError
from acrc_jsb.sim.jsbsim_adapter import Simulator

STOCK = ["c172x", "J3Cub"]      # tricycle / tailwheel, both high-wing singles with piston engines


@pytest.fixture(scope="module", params=STOCK)
def stock(request):
    sc = scenario.load("nominal", aircraft=request.param)
    return request.param, sc, runner.design_point(sc)


def test_profiles_resolve_from_jsbsim_with_their_design_point():
    af = airframe.find("c172x")
    assert af.source == "jsbsim" and af.profile_source.startswith("the built-in profile of c172x (no ")
    assert af.design_point == {"altitude_m": 1000.0, "speed_kmh": 180.0}
    own = airframe.find("bwb_uav")
    assert own.source == "repository" and own.profile["baseline"]["design"] == "fixed"


def test_trim_at_the_design_point(stock):
    name, sc, dp = stock
    d = dp.trim.as_dict()
    assert d["altitude_m"] == pytest.approx(sc.design_point.altitude_m, abs=0.5)
    assert d["airspeed_kmh"] == pytest.approx(sc.design_point.speed_kmh, abs=0.5)
    assert 0.05 < d["throttle_norm"] < 1.0 and -5 < d["alpha_deg"] < 12


def test_auto_designed_baseline_holds_and_tracks(stock):
    name, sc, dp = stock
    df = runner.fly(sc, "baseline", dp=dp).timeseries
    hold = df[df.time_s < 9.99]
    assert np.abs(hold.altitude_error_m).max() < 1.0
    assert np.abs(hold.airspeed_kmh - hold.airspeed_cmd_kmh).max() < 1.0
    w = df[(df.time_s >= 10) & (df.time_s < 60)]
    step = metrics.step_response(w.time_s, w.altitude_m, 10.0, sc.design_point.altitude_m, sc.design_point.altitude_m + 20)
    assert step["overshoot"] < 0.25
    last = df[df.time_s > 110]
    assert np.abs(last.altitude_error_m).max() < 1.0
    assert abs(last.heading_deg.iloc[-1] - 30.0) < 2.0


def test_case1_with_the_three_controllers(stock):
    name, _, _ = stock
    sc = scenario.load("case1", aircraft=name)
    dp = runner.design_point(sc)
    res = {c: runner.fly(sc, c, dp=dp) for c in ("baseline", "acrc", "nn")}
    m = {c: metrics.summarize(r.timeseries) for c, r in res.items()}
    assert all(r.status == "ok" for r in res.values())
    assert m["acrc"]["altitude_error_rms_m"] <= m["baseline"]["altitude_error_rms_m"]
    assert all(m[c]["altitude_error_final_abs_m"] < 1.5 for c in m)


def test_a_users_folder_with_a_profile(tmp_path):
    import shutil

    src = airframe.REPO_AIRCRAFT / "bwb_uav"
    dst = tmp_path / "my_uav"
    shutil.copytree(src, dst)
    (dst / "bwb_uav.xml").rename(dst / "my_uav.xml")
    (dst / "profile.toml").write_text((dst / "profile.toml").read_text().replace(
        "altitude_m = 200.0\nspeed_kmh = 120.0", "altitude_m = 500.0\nspeed_kmh = 110.0"))
    sim = Simulator("my_uav", tmp_path)
    assert sim.airframe.source == "user"
    tp = sim.trim(500.0, 110.0)
    assert tp.airspeed_kmh == pytest.approx(110.0, abs=0.1)
    sc = scenario.load("case1", aircraft="my_uav", aircraft_dir=str(tmp_path))
    assert (sc.design_point.altitude_m, sc.initial.altitude_m) == (500.0, 1300.0)


def test_bad_profile_key_is_reported(tmp_path):
    d = tmp_path / "x"
    d.mkdir()
    (d / "x.xml").write_text("<fdm_config/>")
    (d / "profile.toml").write_text("[design_pont]\naltitude_m = 1\n")
    with pytest.raises(AircraftError, match=r"profile.toml: design_pont = .*did you mean 'design_point'"):
        airframe.find("x", tmp_path)


def test_unknown_aircraft_in_a_scenario_names_the_scenario(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('aircraft = "c173"\nduration_s = 2.0\n[initial]\naltitude_above_design_m = 0.0\n'
                 'speed_factor_of_design = 1.0\n')
    with pytest.raises(ScenarioError, match=r"s.toml: aircraft = 'c173': .*did you mean 'c172"):
        scenario.load(str(p))
    with pytest.raises(ScenarioError, match=r"^the command line: --aircraft = 'c173': .*did you mean 'c172"):
        scenario.load("case1", aircraft="c173")


def test_a_relative_users_folder_and_a_missing_one(tmp_path, monkeypatch):
    import shutil

    shutil.copytree(airframe.REPO_AIRCRAFT / "bwb_uav", tmp_path / "mine" / "bwb_uav")
    monkeypatch.chdir(tmp_path)                 # JSBSim alone would read "mine" from its own root
    assert Simulator("bwb_uav", "mine").trim(200.0, 120.0).airspeed_kmh == pytest.approx(120.0, abs=0.1)
    with pytest.raises(AircraftError, match=r"aircraft_dir = 'nowhere': does not exist"):
        airframe.find("bwb_uav", "nowhere")
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(AircraftError, match=r"aircraft_dir = 'a_file': is not a folder"):
        airframe.find("bwb_uav", "a_file")


def test_a_stock_aircraft_writes_no_file_of_its_own(tmp_path, monkeypatch):
    """The c172x's <output> element would create JSBout172B.csv in JSBSim's root (and, run from the
    repository, in the working folder); nothing may appear anywhere but the output folder."""
    import jsbsim
    from pathlib import Path

    root = Path(jsbsim.get_default_root_dir())
    before = set(root.iterdir())
    monkeypatch.chdir(tmp_path)
    sim = Simulator("c172x")
    sim.trim(1000.0, 180.0)
    for _ in range(50):
        sim.step()
    assert set(root.iterdir()) == before and list(tmp_path.iterdir()) == []


def test_profile_values_are_checked_against_the_schema(tmp_path):
    d = tmp_path / "x"
    d.mkdir()
    (d / "x.xml").write_text("<fdm_config/>")
    cases = {
        '[design_point]\naltitude_m = "200"\n': r"design_point.altitude_m = '200': must be a number",
        '[surfaces]\nrate_limit_degps = 60.0\n': r"surfaces.rate_limit_degps = 60.0: unknown key",
        '[surfaces]\nrudder = "fcs/rudder"\n': r"surfaces.rudder = 'fcs/rudder': a JSBSim property name ending -deg",
        '[engine.set]\n"fcs/mixture" = "rich"\n': r"engine.set.'fcs/mixture' = 'rich': must be a number",
        '[design_point]\naltitude_m = 9000.0\n': r"design_point.altitude_m = 9000.0: must lie in envelope.altitude_m",
        '[retrofit.acrc]\norder = 300\n': r"retrofit.acrc.order = 300: allowed 1 to 16",
        '[retrofit.nnn]\nhidden = 3\n': r"retrofit.nnn = 'nnn': unknown controller; did you mean 'nn'",
        '[envelope]\nspeed_kmh = [160.0, 75.0]\n': r"envelope.speed_kmh = \[160.0, 75.0\]: must increase",
    }
    for text, message in cases.items():
        (d / "profile.toml").write_text(text)
        with pytest.raises(AircraftError, match=message):
            airframe.find("x", tmp_path)
    (d / "profile.toml").write_bytes(b"[design_point]\naltitude_m = 1.0 # \xff\n")
    with pytest.raises(AircraftError, match="not UTF-8"):
        airframe.find("x", tmp_path)


def test_list_all_separates_what_the_harness_can_fly():
    assert airframe.why_not_flyable("c172x") == "" and airframe.why_not_flyable("bwb_uav") == ""
    for name in ("ball", "mk82", "weather-balloon"):
        assert airframe.why_not_flyable(name) == "no engine", name
    assert airframe.why_not_flyable("ah1s") == "no ROLL axis"
