"""docs/scenarios.md, the scenario reference: generated from the declared schemas
(acrc_jsb.studies.reference), so it cannot drift; every key of every table is in it; its worked
example loads, resolves to what it says and flies as intended."""
import dataclasses
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from acrc_jsb import schema as S
from acrc_jsb.control import element as EL
from acrc_jsb.control.baseline import BaselineGains
from acrc_jsb.sim import disturbances as D
from acrc_jsb.studies import reference, runner, scenario, suite

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "scenarios.md"


@pytest.fixture(scope="module")
def text():
    return reference.scenario_reference()


def rows_under(doc, heading):
    """The keys of the Markdown table under the ``#### `heading` `` heading, in order."""
    marker = f"#### `{heading}`\n"
    assert doc.count(marker) == 1, f"no single heading {heading!r}"
    section = doc.split(marker, 1)[1].split("\n#", 1)[0]
    return re.findall(r"^\| `([^`]+)` \|", section, flags=re.MULTILINE)


def leaves(table):
    return [k for k, f in table.fields.items() if not isinstance(f, S.Table)]


def example_block(doc):
    m = re.search(r"^## Worked example\n.*?^```toml\n(.*?)^```", doc, flags=re.MULTILINE | re.DOTALL)
    assert m, "no toml block in the worked example"
    return m.group(1)


# --- (a) the file is what the code generates --------------------------------------------------------------------

def test_docs_scenarios_md_is_generated_from_the_schemas(text):
    assert DOC.is_file(), f"docs/scenarios.md is missing; generate it: {reference.REGENERATE}"
    assert DOC.read_text(encoding="utf-8") == text, (
        f"docs/scenarios.md is out of date with the schemas; regenerate it: {reference.REGENERATE}")


def test_the_module_regenerates_it_from_the_command_line():
    out = subprocess.run([sys.executable, "-m", "acrc_jsb.studies.reference"], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout
    assert out == DOC.read_text(encoding="utf-8")


# --- (b) every key of every table --------------------------------------------------------------------------------

def test_every_key_of_every_scenario_table_is_documented_in_its_section(text):
    expected = {
        "top level": leaves(scenario.TOP),
        "[rates]": list(scenario.RATES.fields),
        "[design_point]": list(scenario.POINT.fields),
        "[initial]": list(scenario.INITIAL.fields),
        "[[commands]]": list(scenario.COMMAND.fields),
        "[controllers]": list(scenario.CONTROLLERS_TABLE.fields),
        "[controllers.baseline.gains]": [f.name for f in dataclasses.fields(BaselineGains)],
        **{f"[disturbances.{k}]": list(t.fields) for k, t in D.DISTURBANCES.fields.items()},
        **{f'[[faults]] kind = "{k}"': list(t.fields) for k, t in D.FAULTS.items()},
        "suite: top level": leaves(suite.SUITE),
        "suite: [turbulence]": list(suite.TURBULENCE.fields),
        "[[scenarios]]": list(suite.ENTRY.fields),
    }
    for heading, keys in expected.items():
        assert rows_under(text, heading) == keys, heading
    # the tables the top level nests are the ones documented above
    assert scenario.TOP.fields["rates"].fields == scenario.RATES.fields
    assert scenario.TOP.fields["design_point"].fields == scenario.POINT.fields
    assert scenario.TOP.fields["initial"].fields == scenario.INITIAL.fields
    assert scenario.TOP.fields["commands"].item is scenario.COMMAND
    assert scenario.TOP.fields["controllers"] is scenario.CONTROLLERS_TABLE
    assert suite.SUITE.fields["scenarios"].item is suite.ENTRY
    for key, f in scenario.TOP.fields.items():
        if isinstance(f, S.Table):
            assert f"`[{key}" in text, key
    assert 'kind` | one of ' + ", ".join(f"`{k}`" for k in D.FAULTS) in text


@pytest.mark.parametrize("name", ["acrc", "nn"])
def test_every_key_of_the_elements_tables_is_documented(text, name):
    full = EL.schema_for(EL.element_class(name))
    own = rows_under(text, f"[controllers.{name}]")
    machinery = rows_under(text, "[controllers.acrc] and [controllers.nn]: the machinery")
    assert own == list(EL.element_class(name).SETTINGS)
    assert machinery == list(EL.RETROFIT_SETTINGS)
    assert set(own) | set(machinery) == set(full.fields)


def test_every_baseline_gain_is_declared_with_its_default_unit_and_meaning(text):
    from acrc_jsb.control.baseline import GAIN_SCHEMA

    assert list(GAIN_SCHEMA.fields) == [f.name for f in dataclasses.fields(BaselineGains)]
    for f in dataclasses.fields(BaselineGains):
        decl = GAIN_SCHEMA.fields[f.name]
        assert decl.doc, f"baseline gain {f.name} has no meaning"
        assert decl.default == f.default
        assert decl.check(f.default) == f.default         # the hand design lies within its own bounds
        assert f"| `{f.name}` | " in text


def test_every_markdown_table_row_has_its_header_s_cells(text):
    """A '|' inside a cell (|s|, |Theta|) is escaped, so no row has more cells than its header."""
    cells = None
    for line in text.splitlines():
        if not line.startswith("|"):
            cells = None
            continue
        n = len(re.split(r"(?<!\\)\|", line)) - 2
        if cells is None:
            cells = n
        assert n == cells, line


def test_the_schema_s_markdown_still_takes_a_table_and_a_title():
    out = S.markdown(S.Table(fields={"a": S.Number(1.0, lo=0, hi=2**31 - 1, doc="x | y")}, doc="d"), "t")
    assert out.startswith("#### `t`\n\nd\n\n| key |")
    assert "| `a` | number, 0 to 2147483647 | - | `1` | x \\| y |" in out


# --- (c) the worked example ----------------------------------------------------------------------------------

def test_the_worked_example_in_the_document_is_the_module_s(text):
    assert example_block(text) == reference.EXAMPLE
    assert example_block(DOC.read_text(encoding="utf-8")) == reference.EXAMPLE


def test_the_worked_example_loads_and_resolves_to_the_intended_absolute_values(text, tmp_path):
    path = tmp_path / "example.toml"
    path.write_text(example_block(text), encoding="utf-8")
    for sc in (scenario.from_document(tomllib.loads(example_block(text)), "example.toml"), scenario.load(str(path))):
        assert (sc.initial.altitude_m, sc.initial.speed_kmh, sc.initial.heading_deg) == (2000.0, 110.0, 0.0)
        assert sc.design_point == scenario.FlightPoint(200.0, 120.0, 0.0)
        assert sc.duration_s == 60.0 and sc.controllers == ("baseline", "acrc", "nn")
        assert sc.commands == (scenario.CommandStep(10.0, altitude_m=2030.0),
                               scenario.CommandStep(30.0, heading_deg=20.0))
        assert sc.warnings == ()
        sched = runner.CommandSchedule(sc)
        for t, want in ((9.99, (2000.0, 110.0, 0.0)), (10.0, (2030.0, 110.0, 0.0)), (29.99, (2030.0, 110.0, 0.0)),
                        (30.0, (2030.0, 110.0, 20.0)), (60.0, (2030.0, 110.0, 20.0))):
            sched.update(t)
            got = (sched.altitude_m, round(sched.speed_mps * 3.6, 9), round(math.degrees(sched.heading_rad), 9))
            assert got == want, f"commands at t = {t} s"


def test_the_added_step_and_the_suite_example_load(text, tmp_path):
    step = re.search(r"To add a step.*?```toml\n(.*?)```", text, flags=re.DOTALL).group(1)
    sc = scenario.from_document(tomllib.loads(reference.EXAMPLE + "\n" + step), "example.toml")
    assert sc.commands[-1] == scenario.CommandStep(45.0, speed_kmh=104.5)
    block = re.search(r"^## Suites\n.*?```toml\n(.*?)```", text, flags=re.MULTILINE | re.DOTALL).group(1)
    assert block == reference.SUITE_EXAMPLE
    (tmp_path / "mine.toml").write_text(block, encoding="utf-8")
    s = suite.load(str(tmp_path / "mine.toml"))
    assert [e["label"] for e in s.entries] == ["case2", "suite_altitude_steps"]


def test_each_shipped_scenario_shows_how_to_add_a_step_and_the_step_loads():
    for p in sorted(scenario.SCENARIO_DIR.glob("*.toml")):
        lines = p.read_text(encoding="utf-8").split("\n")
        opening = " ".join(line[2:] for line in lines[:next(k for k, x in enumerate(lines) if not x.startswith("#"))])
        assert "docs/scenarios.md" in opening, p
        m = re.search(r"\[\[commands\]\] table with time_s = ([\d.]+) and (\w+) = (-?[\d.]+)", opening)
        assert m, f"{p}: the opening comment does not show how to add a step"
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
        before = scenario.load(str(p))
        doc.setdefault("commands", []).append({"time_s": float(m.group(1)), m.group(2): float(m.group(3))})
        after = scenario.from_document(doc, str(p))
        assert len(after.commands) == len(before.commands) + 1 and after.warnings == before.warnings, p


# --- (d) the worked example flies as intended ------------------------------------------------------------------

@pytest.mark.slow
def test_the_worked_example_flies_its_steps_away_from_the_design_point():
    """At 2000 m and 110 km/h, with the baseline designed at 200 m and 120 km/h: the 30 m climb and
    the 20 deg turn end where they were commanded."""
    sc = scenario.from_document(tomllib.loads(reference.EXAMPLE), "example.toml", controllers=["baseline"])
    r = runner.fly(sc, "baseline", dp=runner.design_point(sc))
    assert r.status == "ok", r.reason
    ts = r.timeseries
    assert ts["time_s"].iloc[-1] == pytest.approx(60.0, abs=0.05)
    assert abs(ts["altitude_m"].iloc[-1] - 2030.0) < 3.0
    heading_error = (ts["heading_deg"].iloc[-1] - 20.0 + 180.0) % 360.0 - 180.0
    assert abs(heading_error) < 3.0
    # the steps were flown, not held from the start
    assert abs(ts.loc[ts["time_s"] <= 10.0, "altitude_m"] - 2000.0).max() < 8.0
    assert abs(ts.loc[ts["time_s"] <= 30.0, "heading_deg"]).max() < 2.0
