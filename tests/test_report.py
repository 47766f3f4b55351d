"""report.html: self-contained (inline figures, nothing fetched), every controller's status and
metrics, escaped text, versions, command line and time. A synthetic metrics document and the real
case-2 scenario; one short flight end to end (slow)."""
import base64
import dataclasses
import importlib.metadata
from datetime import datetime, timezone
from html.parser import HTMLParser

import pytest

import acrc_jsb
from acrc_jsb.outputs import report
from acrc_jsb.studies import scenario as S

# a 1 x 1 PNG: the report embeds bytes, it does not read them
PNG = base64.b64decode("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==")
WHEN = datetime(2024, 5, 1, 12, 30, 0, tzinfo=timezone.utc)
COMMAND = ["acrc-jsb", "run", "--scenario", "case2", "--out", "runs/my case2"]


class Page(HTMLParser):
    """The tags and attributes of a page, its text, and the summary table's rows by controller."""

    def __init__(self, text):
        super().__init__()
        self.tags, self.text, self.rows = [], [], {}
        self._row = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append((tag, attrs))
        if tag == "tr" and "data-controller" in attrs:
            self._row = self.rows.setdefault(attrs["data-controller"], [])

    def handle_endtag(self, tag):
        if tag == "tr":
            self._row = None

    def handle_data(self, data):
        self.text.append(data)
        if self._row is not None and data.strip():
            self._row.append(data.strip())

    @property
    def all_text(self):
        return "".join(self.text)


@pytest.fixture(scope="module")
def case2():
    return S.load("case2")


def metrics_doc(complete=True):
    ok = {"altitude_error_rms_m": 4.359811, "altitude_error_max_abs_m": 9.97, "altitude_error_final_abs_m": 0.036,
          "airspeed_max_dev_kmh": 3.27, "alpha_max_dev_deg": 5.258}
    return {"scenario": "case2", "source": "case2.toml", "aircraft": "bwb_uav", "complete": complete,
            "controllers": {
                "baseline": {"status": "ok", **ok},
                "acrc": {"status": "ok", **ok, "altitude_error_rms_m": 3.366244, "adaptive_parameters": 14},
                "nn": {"status": "diverged", "reason": "alpha 21 deg > 18 deg <at> t = 24.6 s", **ok,
                       "ended_at_s": 24.6}}}


def render(scenario, doc=None, figures=None, command=COMMAND):
    return report.render(doc or metrics_doc(), scenario, command,
                         {"overview.png": PNG, "altitude.png": PNG} if figures is None else figures, generated=WHEN)


def test_condition_text(case2):
    assert report.condition_text(case2) == "3000 m, 95 km/h (designed at 200 m, 120 km/h)"
    turned = dataclasses.replace(case2, initial=dataclasses.replace(case2.initial, heading_deg=90.0))
    assert report.condition_text(turned) == "3000 m, 95 km/h, heading 90 deg (designed at 200 m, 120 km/h)"


def test_one_row_per_controller_with_its_status_and_reason(case2):
    page = Page(render(case2))
    assert list(page.rows) == ["baseline", "acrc", "nn"]
    assert page.rows["baseline"][:3] == ["baseline", "ok", "4.360"]
    assert page.rows["acrc"][:3] == ["acrc", "ok", "3.366"]
    assert page.rows["nn"][:3] == ["nn", "diverged", "alpha 21 deg > 18 deg <at> t = 24.6 s"]
    text = page.all_text
    assert "ended_at_s" in text and "adaptive_parameters" in text         # the full metrics table


def test_the_page_names_the_scenario_and_the_condition(case2):
    page = Page(render(case2))
    text = page.all_text
    assert "case2" in text and case2.description in text
    assert "3000 m, 95 km/h (designed at 200 m, 120 km/h)" in text
    assert "Partial run" not in text
    assert "Partial run" in Page(render(case2, metrics_doc(complete=False))).all_text


def test_figures_are_inline_and_nothing_is_fetched(case2):
    text = render(case2)
    page = Page(text)
    images = [a["src"] for tag, a in page.tags if tag == "img"]
    assert len(images) == 2
    for src in images:
        assert src.startswith("data:image/png;base64,") and base64.b64decode(src.split(",", 1)[1]) == PNG
    refs = [v for _, a in page.tags for k, v in a.items() if k in ("src", "href", "srcset", "action", "poster")]
    assert not [r for r in refs if not r.startswith("data:")]
    assert not [tag for tag, _ in page.tags if tag in ("script", "link", "iframe", "object", "embed")]
    assert "http://" not in text and "https://" not in text and "url(" not in text and "@import" not in text
    csp = [a["content"] for tag, a in page.tags if tag == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp == ["default-src 'none'; img-src data:; style-src 'unsafe-inline'"]


def test_every_text_is_escaped(case2):
    hostile = dataclasses.replace(case2, description='<script>alert("x")</script> & more')
    doc = metrics_doc()
    doc["controllers"]["nn"]["reason"] = "<img src=x onerror=alert(1)>"
    text = report.render(doc, hostile, "acrc-jsb run --scenario '<b>'", {"a<b>.png": PNG}, generated=WHEN)
    page = Page(text)
    assert not [tag for tag, _ in page.tags if tag in ("script", "b")]
    assert [a["src"][:5] for tag, a in page.tags if tag == "img"] == ["data:"]
    assert '<script>alert("x")</script> & more' in page.all_text           # shown as text
    assert "&lt;script&gt;" in text and "<img src=x" in page.all_text


def test_versions_command_line_and_time(case2):
    text = Page(render(case2)).all_text
    assert f"acrc-jsb{acrc_jsb.__version__}" in text.replace("\n", "")
    assert importlib.metadata.version("jsbsim") in text
    assert "acrc-jsb run --scenario case2 --out 'runs/my case2'" in text         # the argument list, quoted
    assert "2024-05-01 12:30:00 UTC" in text
    assert "acrc-jsb run --scenario x" in Page(render(case2, command="acrc-jsb run --scenario x")).all_text


def test_no_figures_says_so(case2):
    page = Page(render(case2, figures={}))
    assert "No figures" in page.all_text and not [t for t, _ in page.tags if t == "img"]


def test_write_report_reads_the_figures_from_the_folder(case2, tmp_path):
    (tmp_path / "overview.png").write_bytes(PNG)
    path = report.write_report(tmp_path, metrics_doc(), case2, COMMAND, ["overview.png"])
    assert path == tmp_path / "report.html"
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.count("data:image/png;base64,") == 1


@pytest.mark.slow
def test_a_short_flight_end_to_end(case2, tmp_path):
    from acrc_jsb.outputs import plotting
    from acrc_jsb.outputs.results import metrics_document
    from acrc_jsb.studies import runner

    sc = S.with_duration(case2, 5.0)
    dp = runner.design_point(sc)
    results = [runner.fly(sc, c, dp) for c in ("baseline", "acrc")]
    doc = metrics_document(sc, results)
    runs = {r.controller: r.timeseries for r in results}
    figures = plotting.save_all(runs, tmp_path, sc.name, condition=report.condition_text(sc))
    assert "adaptive_throttle.png" not in figures              # case 2 adapts the elevator channel only
    page = Page(report.write_report(tmp_path, doc, sc, COMMAND, figures).read_text(encoding="utf-8"))
    assert list(page.rows) == ["baseline", "acrc"] and all(r[1] == "ok" for r in page.rows.values())
    assert len([a for t, a in page.tags if t == "img" and a["src"].startswith("data:image/png;base64,")]) == len(figures)
