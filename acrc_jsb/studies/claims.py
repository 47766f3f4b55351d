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


def case_claims(case, runs):
    """Claims on one case; ``runs`` maps controller to its timeseries DataFrame."""
    m = {c: summarize(df) for c, df in runs.items()}
    out = []
    rms = {c: m[c]["altitude_error_rms_m"] for c in runs}
    out.append(_smallest(case, "ACRC has the smallest altitude error", "altitude-error RMS: " + _fmt(rms, "m"),
                         rms, "acrc"))
    settle = {c: m[c]["altitude_settling_time_1m_s"] for c in runs}
    if case == "case1":
        out.append(Claim(case, "ACRC's altitude error converges fastest; the baseline's slowest",
                         "last time abs(error) > 1 m: " + _fmt(settle, "s", 1),
                         _best(settle) == "acrc" and _best(settle, "max") == "baseline"))
        first = {c: float(np.max(np.abs(df.altitude_error_m[df.time_s <= 10]))) for c, df in runs.items()}
        after = {c: float(np.mean(np.abs(df.altitude_error_m[(df.time_s > 10) & (df.time_s <= 20)])))
                 for c, df in runs.items()}
        out.append(Claim(case, "the network starts with the largest altitude error, which falls rapidly after about 10 s",
                         "max abs(error) in 0-10 s: " + _fmt(first, "m") + "; mean abs(error) in 10-20 s: " + _fmt(after, "m"),
                         _best(first, "max") == "nn" and after["nn"] < first["nn"] * 0.5))
    else:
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
    little = max(_spread(q), _spread(th), _spread(thr))
    out.append(Claim(case, f"pitch rate, pitch angle and throttle differ little (spread of the maxima < {LITTLE:.0%})",
                     f"max abs(q): {_fmt(q, 'deg/s', 2)}; max abs(theta - theta(0)): {_fmt(th, 'deg', 2)}; "
                     f"max abs(throttle - throttle(0)): {_fmt(thr, '', 3)}; largest spread {little:.0%}",
                     little < LITTLE))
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
    return out


def order_claim(case, rms_by_order):
    ref = rms_by_order[5]
    above = {n: v for n, v in rms_by_order.items() if n > 5}
    worst = max(abs(v - ref) / ref for v in above.values())
    text = ", ".join(f"{n}: {v:.3f}" for n, v in sorted(rms_by_order.items()))
    return Claim(case, f"Chebyshev orders above 5 perform about the same as 5 (within {SAME:.0%})",
                 f"altitude-error RMS [m] by order: {text}; largest change above 5: {worst:.1%}", worst < SAME)


def speed_claim(costs):
    ratio = costs["network"] / costs["chebyshev"]
    return Claim("both", "the Chebyshev element computes about 1.7 times faster than the network",
                 f"one evaluation plus one update, median: Chebyshev {costs['chebyshev'] * 1e6:.2f} us, "
                 f"network {costs['network'] * 1e6:.2f} us; ratio {ratio:.2f}", ratio >= 1.7)


def markdown(claims, header=""):
    lines = [header, "", "| case | the paper's claim | measured here | verdict |", "| --- | --- | --- | --- |"]
    for c in claims:
        lines.append(f"| {c.case} | {_cell(c.paper)} | {_cell(c.measured)} | **{c.verdict}** |")
    held = sum(1 for c in claims if c.holds)
    lines += ["", f"{held} of {len(claims)} claims hold."]
    return "\n".join(lines) + "\n"
