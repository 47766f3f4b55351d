"""Adaptive-loop margins by bisection in simulation (acrc_jsb.studies.margins)."""
import math

import pandas as pd
import pytest

from acrc_jsb.control.element import element_class
from acrc_jsb.studies import margins, suite


def test_learning_rates_are_scaled_by_the_element_s_declaration():
    acrc, nn = element_class("acrc"), element_class("nn")
    assert margins.scaled({"gamma": [1.0, 2.0], "order": 5}, acrc, 3.0) == {"gamma": [3.0, 6.0], "order": 5}
    assert margins.scaled({"gamma_w": 1.0, "gamma_v": 2.0, "hidden": 5}, nn, 2.0) == \
        {"gamma_w": 2.0, "gamma_v": 4.0, "hidden": 5}


class Run:
    def __init__(self, status, q):
        self.status, self.reason, self.model_fault = status, "why", False
        self.timeseries = pd.DataFrame({"pitch_rate_degps": q})


def test_a_limit_cycle_counts_as_unstable():
    calm = [0.1] * 100
    assert margins.unstable(Run("ok", calm), 0.1) == (False, "")
    bad, why = margins.unstable(Run("ok", [0.0] * 75 + [8.0, -8.0] * 12 + [0.0]), 0.1)
    assert bad and "limit cycle" in why
    assert margins.unstable(Run("diverged", calm), 0.1)[0]


@pytest.mark.slow
def test_the_defaults_meet_the_margin_aims_in_case_2():
    s = suite.single("case2")
    recs = [margins.search(t) for t in margins.tasks_of(s, ["acrc", "nn"])]
    per, verdict = margins.summary(recs)
    for c in ("acrc", "nn"):
        assert verdict[c]["gain_aim_met"] and verdict[c]["delay_aim_met"], (c, per[c])


@pytest.mark.slow
def test_the_bisection_finds_a_finite_margin_where_the_paper_settings_go_unstable():
    # the paper's element without the protections: unstable within the searched range in the CG case
    s = suite.single("suite_cg_aft")
    t = [dict(x, settings={"order": 5, "k_obs": 0.1, "authority_deg": 30.0, "input_filter_radps": 0.0,
                           "alpha_protection_deg": [-90.0, 90.0], "airspeed_protection_kmh": [1.0, 0.5],
                           "channel_rates": [0.1, 0.1]})
         for x in margins.tasks_of(s, ["acrc"], margins=("gain",))]
    r = margins.search(t[0])
    assert r["status"] == "ok" and not r["bounded"]
    assert 1.0 < r["margin_value"] < margins.GAIN_MAX and math.isfinite(r["margin_value"])
    assert r["flights"] >= 4
