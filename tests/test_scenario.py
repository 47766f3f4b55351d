"""Scenario loading and validation: each problem is one line naming file, field, value, allowed."""
import pytest

from acrc_jsb.studies import scenario
from acrc_jsb.errors import ScenarioError

BASE = {"duration_s": 10.0, "design_point": {"altitude_m": 200.0, "speed_kmh": 120.0},
        "initial": {"altitude_m": 200.0, "speed_kmh": 120.0}}


def doc(**changes):
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for k, v in changes.items():
        if "." in k:
            t, f = k.split(".")
            d.setdefault(t, {})[f] = v
        else:
            d[k] = v
    return d


@pytest.mark.parametrize("name", ["nominal", "case1", "case2"])
def test_shipped_scenarios_load(name):
    sc = scenario.load(name)
    assert sc.name == name and sc.sim_hz == 100 and sc.design_point.altitude_m == 200


def test_shipped_scenarios_open_with_a_comment_saying_what_they_verify():
    for p in scenario.SCENARIO_DIR.glob("*.toml"):
        first = p.read_text().splitlines()[0]
        assert first.startswith(f"# {p.stem}:"), p
        assert "Verifies:" in p.read_text()


def test_cases_are_flown_at_the_changed_condition_with_the_nominal_design():
    c1, c2 = scenario.load("case1"), scenario.load("case2")
    assert (c1.initial.altitude_m, c1.initial.speed_kmh) == (1000, 100)
    assert (c2.initial.altitude_m, c2.initial.speed_kmh) == (3000, 95)
    assert c1.design_point == c2.design_point == scenario.FlightPoint(200.0, 120.0, 0.0)
    assert c1.duration_s == c2.duration_s == 80


@pytest.mark.parametrize("changes,message", [
    ({"duraton_s": 5}, r"duraton_s = 5: unknown key; did you mean 'duration_s'"),
    ({"duration_s": "long"}, r"duration_s = 'long': must be a number"),
    ({"duration_s": -1}, r"duration_s = -1: allowed 0.1 to 36000"),
    ({"initial.speed_kmh": True}, r"initial.speed_kmh = True: must be a number"),
    ({"initial.altitud_m": 3}, r"initial.altitud_m = 3: unknown key; did you mean 'altitude_m'"),
    ({"rates.sim_hz": 100, "rates.control_hz": 30}, r"rates.control_hz = 30.0: sim_hz \(100\) must be a whole multiple"),
    ({"commands": [{"time_s": 50}]}, r"commands\[0\].time_s = 50(.0)?: must be at least 2 control steps"),
    ({"commands": [{"time_s": 5, "altitude_change_m": 1.0}, {"time_s": 2, "altitude_change_m": 2.0}]},
     r"commands = \[5.0, 2.0\]: time_s must not decrease"),
    ({"controllers": {"run": ["baselin"]}}, r"controllers.run = 'baselin': unknown controller; did you mean 'baseline'"),
    ({"controllers": {"run": []}}, r"controllers.run = \[\]: name at least one"),
    ({"design_point": {"speed_kmh": 100}}, r"design_point.altitude_m = \(not given\): is required"),
])
def test_bad_documents_get_one_line_errors(changes, message):
    with pytest.raises(ScenarioError, match=message) as info:
        scenario.from_document(doc(**changes), "bad.toml")
    assert str(info.value).startswith("bad.toml: ")
    assert "\n" not in str(info.value)


def test_unknown_scenario_name_suggests_the_nearest(tmp_path):
    with pytest.raises(ScenarioError, match=r"scenario = 'nominl': no such scenario; did you mean 'nominal'"):
        scenario.load("nominl")


def test_invalid_toml_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("duration_s = = 3\n")
    with pytest.raises(ScenarioError, match=r"broken.toml: not valid TOML"):
        scenario.load(str(p))


def test_command_line_controllers_override_the_file():
    sc = scenario.load("case2", controllers=["baseline"])
    assert sc.controllers == ("baseline",)
    with pytest.raises(ScenarioError, match=r"--controllers = 'pid'"):
        scenario.load("case2", controllers=["pid"])


# --- generated documents: the loader raises nothing but the project's own error -----------------
import os  # noqa: E402

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                     st.text(max_size=8))
_keys = st.sampled_from(["duration_s", "rates", "design_point", "initial", "commands", "controllers", "name",
                         "altitude_m", "speed_kmh", "time_s", "sim_hz", "control_hz", "run", "baseline", "gains",
                         "heading_deg", "bogus"])
# derandomized, as in tests/test_schema_generated.py: the same documents every run; fresh ones with
# ACRC_JSB_HYPOTHESIS_RANDOM=1
_values = st.recursive(_scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                         st.dictionaries(_keys, inner, max_size=4)), max_leaves=12)


@settings(max_examples=300, deadline=None, derandomize=not os.environ.get("ACRC_JSB_HYPOTHESIS_RANDOM"))
@given(st.dictionaries(_keys, _values, max_size=6))
def test_generated_documents_raise_only_scenario_errors(document):
    try:
        scenario.from_document(document, "generated.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("generated.toml") and "\n" not in str(exc)


@settings(max_examples=200, deadline=None, derandomize=not os.environ.get("ACRC_JSB_HYPOTHESIS_RANDOM"))
@given(st.dictionaries(_keys, _values, max_size=4))
def test_generated_variations_of_a_valid_document(extra):
    d = doc()
    d.update(extra)
    try:
        scenario.from_document(d, "generated.toml")
    except ScenarioError:
        pass


def test_bad_baseline_gain_is_caught_when_the_scenario_loads():
    d = doc(controllers={"baseline": {"gains": {"washout_tau_s": -1.0}}})
    with pytest.raises(ScenarioError, match=r"controllers.baseline.gains.washout_tau_s = -1.0: allowed above 0"):
        scenario.from_document(d, "bad.toml")
