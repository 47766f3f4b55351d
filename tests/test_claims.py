"""The claims table: pure functions on synthetic timeseries, and `acrc-jsb reproduce --quick`."""
import subprocess
import sys

import numpy as np
import pandas as pd

from acrc_jsb.studies import claims


def series(err_peak, dv, alpha_dev, el_dev, u_el=None, u_thr=None, tau=10.0):
    t = np.arange(0, 80.01, 0.01)
    e = err_peak * (t / tau) * np.exp(1 - t / tau)
    df = pd.DataFrame({"time_s": t, "altitude_error_m": e, "airspeed_kmh": 95 + dv * np.exp(-t / 5),
                       "airspeed_cmd_kmh": 95.0, "alpha_deg": 9 + alpha_dev * np.exp(-t / 5),
                       "pitch_rate_degps": np.sin(t), "pitch_deg": 9 + np.sin(t),
                       "throttle_norm": 0.15 + 0.01 * np.sin(t), "elevator_left_deg": -4 - el_dev * np.exp(-t / 5)})
    if u_el is not None:
        df["u_ad_elevator_deg"] = u_el(t)
        df["u_ad_throttle_norm"] = u_thr(t)
    return df


def test_claims_follow_the_numbers():
    runs = {"baseline": series(10, 5, 3, 6), "acrc": series(5, 4, 1, 5, lambda t: 2 * (1 - np.exp(-t)), lambda t: 0.02 + 0 * t),
            "nn": series(7, 3, 2, 4)}
    got = {c.paper: c for c in claims.case_claims("case1", runs)}
    assert got["ACRC has the smallest altitude error"].holds is True
    assert got["the network has the smallest velocity deviation, the baseline the largest"].holds is True
    assert got["ACRC has the smallest angle-of-attack deviation from the trim"].holds is True
    assert got["the network uses the least elevator"].holds is True
    assert got["ACRC's elevator adaptive signal moves actively while its throttle signal stays nearly constant"].holds


def test_a_lead_under_one_percent_is_a_tie():
    runs = {"baseline": series(10, 5, 3, 6), "acrc": series(5.0, 4, 1, 5), "nn": series(5.02, 3, 2, 4)}
    c = claims.case_claims("case2", runs)[0]
    assert c.verdict == "does not hold: tied" and not c.holds


def test_order_and_speed_claims():
    assert claims.order_claim("case1", {n: 1.0 + (0.001 * n if n > 5 else 0.1 * (5 - n)) for n in range(1, 11)}).holds
    assert not claims.order_claim("case1", {1: 2.0, 5: 1.0, 6: 1.5}).holds
    assert claims.speed_claim({"chebyshev": 1.0, "network": 1.8}).holds
    assert not claims.speed_claim({"chebyshev": 1.0, "network": 1.2}).holds


def test_markdown_keeps_the_table_columns():
    text = claims.markdown([claims.Claim("case1", "a | b", "x | y", True)], "# t")
    row = [line for line in text.splitlines() if line.startswith("| case1")][0]
    assert row.count("|") == 6           # case, configuration, claim, measured, verdict


def test_suite_claims_on_par_and_improvement():
    import pandas as pd

    rows = [{"scenario": "s", "variant": "calm", "seed": k, "controller": c, "altitude_error_rms_m": v}
            for k in range(3) for c, v in (("acrc", 1.0), ("nn", 1.005))]
    v = {"acrc": {"harm": False, "median_ratio": 0.9, "better_than_baseline": 3, "flights": 3, "worst_ratio": 0.95,
                  "worst_flight": "s"},
         "nn": {"harm": True, "median_ratio": 0.9, "better_than_baseline": 3, "flights": 3, "worst_ratio": 1.2,
                "worst_flight": "s"}}
    got = claims.suite_claims(v, pd.DataFrame(rows), "t")
    assert not got[0].holds                  # on par in RMS, but only one of them does harm
    assert got[1].holds and not got[2].holds


def test_reproduce_quick_writes_claims(tmp_path):
    p = subprocess.run([sys.executable, "-m", "acrc_jsb.cli", "reproduce", "--quick", "--no-plots", "--out", str(tmp_path), "--force"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "claims.md").read_text()
    assert "1.7 times faster" in text and "orders above 5" in text
    assert (tmp_path / "case1" / "metrics.json").is_file() and (tmp_path / "case2" / "metrics.json").is_file()
    assert (tmp_path / "paper_case2" / "metrics.json").is_file()
    assert "| paper |" in text and "on par with the network" in text and "116.24" in text
