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
