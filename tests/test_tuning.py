"""The tuning protocol (acrc_jsb.studies.tuning): the same grid and budget for both elements, the choice."""
import math

from acrc_jsb.studies import tuning


def test_both_elements_get_the_same_budget():
    a, n = tuning.candidates("acrc"), tuning.candidates("nn")
    assert len(a) == len(n) == 24
    assert {x[1]["k_obs"] for x in a} == {x[1]["k_obs"] for x in n}
    assert sorted(x[1]["gamma"][0] for x in a) == sorted(x[1]["gamma_w"] for x in n)


def test_the_choice_is_the_best_feasible_candidate():
    labels = [c[0] for c in tuning.candidates("acrc")]
    base = {"key": "b", "scenario": "s", "variant": "calm", "seed": 0, "candidate": "baseline", "check": None,
            "status": "ok", "altitude_error_rms_m": 2.0}
    records = [base]
    for i, label in enumerate(labels):
        rms = 2.0 * (0.5 + 0.01 * i)                  # the first candidates fly best ...
        records.append({"key": label, "scenario": "s", "variant": "calm", "seed": 0, "candidate": label, "check": None,
                        "status": "ok", "altitude_error_rms_m": rms})
        # ... but the first one fails its margin check, the second does harm elsewhere
        records.append({"key": label + "/g", "scenario": "s", "candidate": label, "check": "gain",
                        "status": "unstable" if i == 0 else "ok"})
    records.append({"key": "x", "scenario": "s", "variant": "calm", "seed": 0, "candidate": labels[1], "check": None,
                    "status": "diverged", "altitude_error_rms_m": math.nan})
    df, best, how = tuning.choose(records, "acrc")
    assert best["candidate"] == labels[2] and "feasible" in how
    assert not df.set_index("candidate").loc[labels[0], "feasible"]


def test_the_shipped_defaults_are_the_tunings_result():
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    tuned = tomllib.loads((root / "docs" / "tuning" / "tuned.toml").read_text())["retrofit"]
    profile = tomllib.loads((root / "aircraft" / "bwb_uav" / "profile.toml").read_text())["retrofit"]
    assert profile == tuned


def test_tune_flies_the_baselines_reference_and_judges_every_candidate(tmp_path):
    """A whole `acrc-jsb tune` on a one-scenario suite flown 2 s: the baseline's reference flights
    complete (a candidate's element settings are not laid on the baseline) and every candidate
    gets a finite ratio."""
    import json

    from acrc_jsb import cli

    (tmp_path / "s.toml").write_text("duration_s = 2.0\n[initial]\naltitude_above_design_m = 0.0\n"
                                     "speed_factor_of_design = 1.0\n")
    (tmp_path / "t.toml").write_text('name = "t"\n[[scenarios]]\nscenario = "s.toml"\n'
                                     'variants = ["calm"]\npart = "tuning"\n')
    out = tmp_path / "tu"
    assert cli.main(["tune", "--suite", str(tmp_path / "t.toml"), "--controllers", "acrc", "--workers", "0",
                     "--out", str(out)]) == 0
    recs = [json.loads(line) for line in (out / "tasks.jsonl").read_text().splitlines()]
    base = [r for r in recs if r["candidate"] == "baseline"]
    assert base and all(r["status"] == "ok" for r in base), base
    import pandas as pd

    df = pd.read_csv(out / "candidates.csv")
    assert len(df) == 24 and df["mean_ratio"].map(math.isfinite).all()


def test_no_choice_without_a_baseline_to_judge_by():
    import pytest

    from acrc_jsb.errors import RuntimeFault

    records = [{"key": "b", "scenario": "s", "variant": "calm", "seed": 0, "candidate": "baseline", "check": None,
                "status": "failed", "reason": "x"}]
    with pytest.raises(RuntimeFault, match="completed in no tuning scenario"):
        tuning.choose(records, "acrc")


def test_a_tuning_scenarios_own_value_of_a_tuned_key_is_refused_before_anything_flies(tmp_path, capsys):
    """The candidates set the element's learning rates, size, intervals, inputs and k_obs: a tuning
    scenario that sets one of them itself would have it replaced without a word, so `tune` refuses
    it in one line (exit 2, no folder); a held-out scenario, and an own setting the tuning does not
    choose, are taken."""
    from acrc_jsb import cli
    from acrc_jsb.studies import suite as SU

    (tmp_path / "own.toml").write_text("duration_s = 2.0\n[initial]\naltitude_above_design_m = 0.0\n"
                                       "speed_factor_of_design = 1.0\n[controllers.nn]\nhidden = 7\n"
                                       "authority_deg = 6.0\n")
    (tmp_path / "other.toml").write_text("duration_s = 2.0\n[initial]\naltitude_above_design_m = 0.0\n"
                                         "speed_factor_of_design = 1.0\n[controllers.acrc]\nauthority_deg = 6.0\n")
    (tmp_path / "t.toml").write_text('name = "t"\n[[scenarios]]\nscenario = "other.toml"\npart = "tuning"\n'
                                     '[[scenarios]]\nscenario = "own.toml"\npart = "tuning"\n')
    out = tmp_path / "tu"
    capsys.readouterr()
    assert cli.main(["tune", "--suite", str(tmp_path / "t.toml"), "--workers", "0",      # (acrc,nn: its default)
                     "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "own.toml: controllers.nn.hidden = 7" in err and "held_out" in err, err
    assert not out.exists()
    # the same file held out, and an own setting that is not tuned, are taken
    (tmp_path / "h.toml").write_text('name = "h"\n[[scenarios]]\nscenario = "other.toml"\npart = "tuning"\n'
                                     '[[scenarios]]\nscenario = "own.toml"\npart = "held_out"\n')
    tuning.check_own_settings(SU.load(str(tmp_path / "h.toml")), ["acrc", "nn"])
    # the keys refused are exactly those a candidate's flight sets
    assert tuning.tuned_keys("acrc") == ["gamma", "inputs", "intervals", "k_obs", "order"]
    assert tuning.tuned_keys("nn") == ["gamma_v", "gamma_w", "hidden", "inputs", "intervals", "k_obs"]
    for e in ("acrc", "nn"):
        flown = tuning._settings_for({"source": str(tmp_path / "own.toml")}, tuning.candidates(e)[0][1])
        assert sorted(flown) == tuning.tuned_keys(e)
