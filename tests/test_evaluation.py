"""The evaluation suite and its verdicts; do no harm at the shipped defaults (the quick suite in CI,
the whole default suite with `acrc-jsb evaluate`)."""
import json

import pandas as pd
import pytest

from acrc_jsb import cli
from acrc_jsb.errors import ScenarioError
from acrc_jsb.studies import evaluation, suite


def rec(scenario, controller, rms, status="ok", variant="calm", seed=0):
    return {"key": f"{scenario}/{variant}/{seed}/{controller}", "scenario": scenario, "part": "tuning",
            "variant": variant, "seed": seed, "controller": controller, "status": status, "reason": "",
            "altitude_error_rms_m": rms}


def test_verdicts_judge_only_where_the_baseline_completes():
    records = [rec("a", "baseline", 2.0), rec("a", "acrc", 1.0), rec("a", "nn", 2.2),
               rec("b", "baseline", 1.0, status="diverged"), rec("b", "acrc", 5.0, status="diverged"),
               rec("b", "nn", 0.5),
               rec("c", "baseline", 1.0), rec("c", "acrc", 1.04), rec("c", "nn", 1.0, status="diverged")]
    v = evaluation.verdicts(evaluation.table(records))
    assert not v["acrc"]["harm"] and v["acrc"]["flights"] == 2 and v["acrc"]["worst_ratio"] == pytest.approx(1.04)
    assert v["nn"]["harm"] and v["nn"]["diverged"] == 1 and v["nn"]["worst_ratio"] == pytest.approx(1.1)


def test_a_suite_expands_into_every_variant_seed_and_controller():
    s = suite.load("default")
    t = suite.tasks_of(s, ["baseline", "acrc"])
    n_turb = sum("turbulent" in e["variants"] for e in s.entries)
    n_calm = sum("calm" in e["variants"] for e in s.entries)
    assert len(t) == 2 * (n_calm + n_turb * len(s.seeds))
    assert len({x["key"] for x in t}) == len(t)
    assert {e["part"] for e in s.entries} == {"tuning", "held_out"}


@pytest.mark.parametrize("text,message", [
    ("[[scenarios]]\nscenario = 'nosuch'\n", "scenarios[0].scenario = 'nosuch'"),
    ("seeds = [1, 1]\n[[scenarios]]\nscenario = 'case1'\n", "names an item twice"),
    ("[[scenarios]]\nscenario = 'case1'\npart = 'train'\n", "allowed: tuning, held_out"),
    ("[[scenarios]]\nscenario = 'case1'\npasses = [[0, 10], [10, 500]]\n", "ends after the flight"),
    ("scenarios = []\n", "must have 1 to 200 items"),
])
def test_bad_suites_are_one_line_errors(tmp_path, text, message):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("]", r"\]")):
        suite.load(str(p))


@pytest.mark.slow
def test_the_shipped_defaults_do_no_harm_on_the_quick_suite(tmp_path):
    out = tmp_path / "ev"
    code = cli.main(["evaluate", "--suite", "quick", "--out", str(out), "--workers", "0"])
    assert code == 0                                     # 1 where a retrofit does harm
    df = pd.read_csv(out / "summary.csv")
    for col in ("scenario", "controller", "seed", "status", "altitude_error_rms_m", "altitude_error_max_abs_m",
                "airspeed_max_dev_kmh", "alpha_max_dev_deg", "elevator_max_abs_deg", "second_pass_over_first_pass"):
        assert col in df.columns
    assert set(df.status) == {"ok"} and len(df) == 15
    assert (df[df.controller != "baseline"].ratio_to_baseline <= evaluation.HARM_RATIO).all()
    md = (out / "summary.md").read_text()
    assert "| acrc | no harm |" in md and "| nn | no harm |" in md
    assert (out / "suite.png").stat().st_size > 10000
    spec = json.loads((out / "suite.json").read_text())
    assert spec["kind"] == "acrc-jsb evaluate"


@pytest.mark.slow
def test_the_paper_settings_do_harm_where_the_defaults_do_not(tmp_path):
    # the paper's element (order 5, gamma 3, no protections, no authority bound, output injection 0.1)
    paper = ["--set", "acrc.order=5", "--set", "acrc.k_obs=0.1", "--set", "acrc.authority_deg=30.0",
             "--set", "acrc.input_filter_radps=0.0", "--set", "acrc.alpha_protection_deg=[-90.0, 90.0]",
             "--set", "acrc.airspeed_protection_kmh=[1.0, 0.5]"]     # (its throttle does not adapt here)
    out = tmp_path / "paper"
    code = cli.main(["evaluate", "--suite", "quick", "--out", str(out), "--workers", "0", "--controllers", "acrc",
                     *paper])
    assert code == 1
    df = pd.read_csv(out / "summary.csv")
    acrc = df[df.controller == "acrc"].set_index("scenario")
    assert acrc.loc["suite_cg_aft", "status"] == "diverged"
