"""The paper's claims, each checked against measured runs: pure functions of timeseries and numbers.

Each check returns a :class:`Claim` with the paper's words, what was measured here and whether it
holds. The thresholds that turn "about the same" or "differ little" into a verdict are stated in
the claim text, so the table can be read without this file.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..outputs.metrics import summarize

NAMES = {"baseline": "baseline", "acrc": "ACRC", "nn": "network"}
TIE = 0.01            # a lead of less than 1 % is a tie, not a win
LITTLE = 0.20          # "differ little": spread of the three maxima within 20 % of the largest
SAME = 0.02            # "about the same": within 2 % of order 5's RMS


@dataclass(frozen=True)
class Claim:
    case: str
    paper: str
    measured: str
    holds: bool | None          # None: cannot be decided from these runs
    note: str = ""              # replaces the verdict word where it needs qualifying ("tied")
    config: str = "defaults"    # "defaults" (the project's) or "paper" (the paper's own configuration)

    @property
    def verdict(self):
        return self.note or {True: "holds", False: "does not hold", None: "undecided"}[self.holds]


def _cell(text):
    return text.replace("|", "/")


def _fmt(d, unit, digits=3):
    return ", ".join(f"{NAMES.get(k, k)} {v:.{digits}f} {unit}" for k, v in d.items())


def _best(d, want="min"):
    return (min if want == "min" else max)(d, key=d.get)


def _smallest(case, paper, measured, d, who):
    """A 'who has the smallest' claim, with leads under TIE reported as a tie."""
    rest = {k: v for k, v in d.items() if k != who}
    other = min(rest.values())
    if abs(d[who] - other) <= TIE * max(abs(other), 1e-12):
        rival = NAMES[min(rest, key=rest.get)]
        return Claim(case, paper, measured + f" ({NAMES[who]} and {rival} within {TIE:.0%})", False,
                     note="does not hold: tied")
    return Claim(case, paper, measured, d[who] < other)


def _spread(d):
    vals = np.array(list(d.values()))
    return float((vals.max() - vals.min()) / max(abs(vals).max(), 1e-12))


def case_claims(case, runs, config="defaults"):
    """Claims on one case; ``runs`` maps controller to its timeseries DataFrame. The paper makes the
    same convergence claims in both cases, and in case 2 says the baseline is the worst in pitch
    rate, pitch angle and throttle, where in case 1 the three differ little."""
    import dataclasses

    m = {c: summarize(df) for c, df in runs.items()}
    out = []
    rms = {c: m[c]["altitude_error_rms_m"] for c in runs}
    out.append(_smallest(case, "ACRC has the smallest altitude error", "altitude-error RMS: " + _fmt(rms, "m"),
                         rms, "acrc"))
    settle = {c: m[c]["altitude_settling_time_1m_s"] for c in runs}
    settle_txt = {c: (v if v == v else float("inf")) for c, v in settle.items()}     # NaN: never settles
    out.append(Claim(case, "ACRC's altitude error converges fastest; the baseline's slowest",
                     "last time abs(error) > 1 m (inf: still outside at the end): " + _fmt(settle_txt, "s", 1),
                     _best(settle_txt) == "acrc" and _best(settle_txt, "max") == "baseline"))
    first = {c: float(np.max(np.abs(df.altitude_error_m[df.time_s <= 10]))) for c, df in runs.items()}
    after = {c: float(np.mean(np.abs(df.altitude_error_m[(df.time_s > 10) & (df.time_s <= 20)])))
             for c, df in runs.items()}
    out.append(Claim(case, "the network starts with the largest altitude error, which falls rapidly after about 10 s",
                     "max abs(error) in 0-10 s: " + _fmt(first, "m") + "; mean abs(error) in 10-20 s: " + _fmt(after, "m"),
                     _best(first, "max") == "nn" and after["nn"] < first["nn"] * 0.5))
    if case != "case1":
        fin = {c: m[c]["altitude_error_final_abs_m"] for c in runs}
        out.append(Claim(case, "the baseline's altitude error is large and does not converge",
                         "mean abs(error) over the last 10 s: " + _fmt(fin, "m"), fin["baseline"] > 1.0))
    dv = {c: m[c]["airspeed_max_dev_kmh"] for c in runs}
    out.append(Claim(case, "the network has the smallest velocity deviation, the baseline the largest",
                     "max abs(airspeed - command): " + _fmt(dv, "km/h", 2),
                     _best(dv) == "nn" and _best(dv, "max") == "baseline"))
    da = {c: m[c]["alpha_max_dev_deg"] for c in runs}
    out.append(Claim(case, "ACRC has the smallest angle-of-attack deviation from the trim",
                     "max abs(alpha - alpha(0)): " + _fmt(da, "deg", 2), _best(da) == "acrc"))
    q = {c: float(np.max(np.abs(df.pitch_rate_degps))) for c, df in runs.items()}
    th = {c: float(np.max(np.abs(df.pitch_deg - df.pitch_deg.iloc[0]))) for c, df in runs.items()}
    thr = {c: float(np.max(np.abs(df.throttle_norm - df.throttle_norm.iloc[0]))) for c, df in runs.items()}
    measured = (f"max abs(q): {_fmt(q, 'deg/s', 2)}; max abs(theta - theta(0)): {_fmt(th, 'deg', 2)}; "
                f"max abs(throttle - throttle(0)): {_fmt(thr, '', 3)}")
    if case == "case1":
        little = max(_spread(q), _spread(th), _spread(thr))
        out.append(Claim(case, f"pitch rate, pitch angle and throttle differ little (spread of the maxima < {LITTLE:.0%})",
                         measured + f"; largest spread {little:.0%}", little < LITTLE))
    else:
        worst = all(_best(d, "max") == "baseline" for d in (q, th, thr))
        retro = {k: v for k, v in q.items() if k != "baseline"}, {k: v for k, v in th.items() if k != "baseline"}
        little = max(_spread(retro[0]), _spread(retro[1]))
        out.append(Claim(case, "the baseline is worst in pitch rate, pitch angle and throttle; ACRC and the network "
                               f"differ little (spread < {LITTLE:.0%})", measured + f"; ACRC-network spread {little:.0%}",
                         worst and little < LITTLE))
    de = {c: m[c]["elevator_max_dev_deg"] for c in runs}
    if case == "case1":
        out.append(Claim(case, "the network uses the least elevator", "max abs(elevator - elevator(0)): " + _fmt(de, "deg", 2),
                         _best(de) == "nn"))
    else:
        out.append(Claim(case, "the baseline uses the largest elevator angles",
                         "max abs(elevator - elevator(0)): " + _fmt(de, "deg", 2), _best(de, "max") == "baseline"))
    if "acrc" in runs and "u_ad_elevator_deg" in runs["acrc"]:
        df = runs["acrc"]
        el = df.u_ad_elevator_deg.to_numpy()
        tq = df.u_ad_throttle_norm.to_numpy()
        late = df.time_s.to_numpy() >= df.time_s.iloc[-1] - 20
        if case == "case1":
            off = not np.any(tq)
            out.append(Claim(case, "ACRC's elevator adaptive signal moves actively while its throttle signal "
                                   "stays nearly constant",
                             f"range of u_ad: elevator {np.ptp(el):.3f} deg, throttle {np.ptp(tq):.4f}"
                             + (" (the throttle channel is off by default, see README: undecided)" if off else ""),
                             None if off else (np.ptp(el) > 0.1 and np.ptp(tq) < 0.01)))
        else:
            out.append(Claim(case, "ACRC's adaptive signals converge (change over the last 20 s < 5 % of their range)",
                             f"change of u_ad over the last 20 s: elevator {np.ptp(el[late]):.4f} deg of a "
                             f"{np.ptp(el):.3f} deg range, throttle {np.ptp(tq[late]):.4f}",
                             np.ptp(el[late]) < 0.05 * max(np.ptp(el), 1e-9) and np.ptp(tq[late]) < 0.01))
    return [dataclasses.replace(c, config=config) for c in out]


def order_claim(case, rms_by_order, status_by_order=None):
    """Orders above 5 about the same as 5: within SAME of order 5's RMS, and none of them diverging."""
    status_by_order = status_by_order or {n: "ok" for n in rms_by_order}
    ref = rms_by_order[5]
    above = {n: v for n, v in rms_by_order.items() if n > 5}
    worst = max(abs(v - ref) / ref for v in above.values())
    bad = [n for n, st in status_by_order.items() if st != "ok"]
    text = ", ".join(f"{n}: {v:.3f}" if status_by_order.get(n) == "ok" else f"{n}: {status_by_order[n]}"
                     for n, v in sorted(rms_by_order.items()))
    return Claim(case, f"Chebyshev orders above 5 perform about the same as 5 (within {SAME:.0%})",
                 f"altitude-error RMS [m] by order: {text}; largest change above 5: {worst:.1%}",
                 worst < SAME and not [n for n in bad if n >= 5])


def suite_claims(verdicts, df, suite_name):
    """The claims the suite decides: ACRC on par with the network, both improving on the baseline."""
    out = []
    a, n = verdicts["acrc"], verdicts["nn"]
    both = df[df.controller.isin(["acrc", "nn"])].pivot_table(index=["scenario", "variant", "seed"],
                                                            columns="controller", values="altitude_error_rms_m")
    both = both.dropna()
    rel = (both["acrc"] / both["nn"] - 1.0).abs()
    out.append(Claim(f"suite {suite_name}", f"ACRC performs on par with the network (RMS within {2 * TIE:.0%} of each "
                     "other in most flights, neither doing harm where the other does not)",
                     f"{len(both)} flights: median |ACRC/network - 1| {rel.median():.1%}, largest {rel.max():.1%}; "
                     f"harm: ACRC {'yes' if a['harm'] else 'no'}, network {'yes' if n['harm'] else 'no'}",
                     bool(rel.median() < 2 * TIE and a["harm"] == n["harm"])))
    for c, v in (("acrc", a), ("nn", n)):
        out.append(Claim(f"suite {suite_name}", f"{NAMES[c]} improves on the baseline (median RMS ratio below 1, "
                         "and no harm)", f"median ratio {v['median_ratio']:.3f}, better in {v['better_than_baseline']} of "
                         f"{v['flights']} flights, worst {v['worst_ratio']:.3f} ({v['worst_flight']})",
                         bool(v["median_ratio"] < 1.0 and not v["harm"])))
    return out


def speed_claim(costs):
    ratio = costs["network"] / costs["chebyshev"]
    return Claim("both", "the Chebyshev element computes about 1.7 times faster than the network (the paper's own "
                         "Table 2 gives 116.24 s / 91.0 s = 1.28)",
                 f"one evaluation plus one update, median: Chebyshev {costs['chebyshev'] * 1e6:.3f} us, "
                 f"network {costs['network'] * 1e6:.3f} us; ratio {ratio:.2f}", ratio >= 1.7)


def markdown(claims, header=""):
    lines = [header, "", "| case | configuration | the paper's claim | measured here | verdict |",
             "| --- | --- | --- | --- | --- |"]
    for c in claims:
        lines.append(f"| {c.case} | {c.config} | {_cell(c.paper)} | {_cell(c.measured)} | **{c.verdict}** |")
    held = sum(1 for c in claims if c.holds)
    lines += ["", f"{held} of {len(claims)} claims hold."]
    return "\n".join(lines) + "\n"
