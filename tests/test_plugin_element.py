"""An adaptive element from outside the package (examples/rbf_element) flies like the built-in ones.

Every flight goes through the command line in a subprocess that finds the element only through
PYTHONPATH: by ``module:Class``, and by the short name its pyproject.toml registers (the example
made to look installed by the dist-info folder pip would write, so nothing is installed here).
"""
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from acrc_jsb.control.element import KIND_PYTHON, element_class

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "rbf_element"
ELEMENT = "rbf_element:RBFElement"
CASE2_SHORT = """name = "case2_short"
duration_s = 10.0
[initial]
altitude_above_design_m = 2800.0
speed_factor_of_design = 0.791666666666667
[controllers]
run = ["baseline", "rbf_element:RBFElement"]
[controllers."rbf_element:RBFElement"]
centers = 3
"""


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """A folder that makes the example look installed: its dist-info, with the entry points of its
    pyproject.toml, as pip writes them."""
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    folder = tmp_path_factory.mktemp("site")
    info = folder / f"{project['name'].replace('-', '_')}-{project['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project['name']}\nVersion: {project['version']}\n")
    groups = project["entry-points"]
    (info / "entry_points.txt").write_text("".join(
        f"[{group}]\n" + "".join(f"{name} = {target}\n" for name, target in eps.items()) for group, eps in groups.items()))
    return folder


def cli(site, cwd, *args):
    path = os.pathsep.join([str(EXAMPLE), str(site), *filter(None, [os.environ.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, "-m", "acrc_jsb.cli", *args], capture_output=True, text=True, timeout=600,
                          cwd=cwd, env=dict(os.environ, PYTHONPATH=path))


def test_the_example_registers_its_short_name():
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["entry-points"]["acrc_jsb.elements"] == {"rbf": ELEMENT}


@pytest.mark.slow
def test_run_flies_it_beside_acrc_and_nn(site, tmp_path):
    out = tmp_path / "case2"
    p = cli(site, tmp_path, "run", "--scenario", "case2", "--controllers", f"baseline,acrc,nn,{ELEMENT}",
            "--duration-s", "10", "--no-plots", "--out", str(out))
    assert p.returncode == 0, p.stderr
    doc = json.loads((out / "metrics.json").read_text())
    assert list(doc["controllers"]) == ["baseline", "acrc", "nn", ELEMENT]
    m = doc["controllers"][ELEMENT]
    assert m["status"] == "ok" and m["adaptive_parameters"] == 2 * (1 + 5 * 5)
    assert m["altitude_error_rms_m"] < doc["controllers"]["baseline"]["altitude_error_rms_m"]
    ts = pd.read_csv(out / f"timeseries_{ELEMENT}.csv")
    assert list(ts.columns) == list(pd.read_csv(out / "timeseries_acrc.csv").columns)
    assert ts.u_ad_elevator_deg.abs().max() > 0.1 and (ts.u_ad_throttle_norm == 0).all()   # elevator only
    assert ts.adaptive_param_norm.iloc[-1] == pytest.approx(m["adaptive_param_norm_final"], rel=1e-6)
    assert ELEMENT in p.stdout


@pytest.mark.slow
def test_evaluate_flies_it_by_both_names_with_its_settings(site, tmp_path):
    (tmp_path / "tiny.toml").write_text('name = "tiny"\n\n[[scenarios]]\nscenario = "case2"\n'
                                        'variants = ["calm"]\nduration_s = 10.0\n')
    out = tmp_path / "evaluate"
    p = cli(site, tmp_path, "evaluate", "--suite", str(tmp_path / "tiny.toml"), "--controllers",
            f"baseline,acrc,nn,{ELEMENT},rbf", "--set", "rbf.gamma=0.001", "--workers", "1", "--out", str(out))
    assert p.returncode == 0, p.stderr
    df = pd.read_csv(out / "summary.csv").set_index("controller")
    assert set(df.index) == {"baseline", "acrc", "nn", ELEMENT, "rbf"} and (df.status == "ok").all()
    # the setting reaches it: a rate a thousandth of the default's adapts far less, so flies nearly as the baseline
    assert df.loc[ELEMENT, "ratio_to_baseline"] < 1.0         # the same element at its defaults adapts
    assert abs(df.loc["rbf", "ratio_to_baseline"] - 1.0) < 0.2 * abs(df.loc[ELEMENT, "ratio_to_baseline"] - 1.0)
    assert df.loc["rbf", "ratio_to_baseline"] != 1.0
    assert f"{ELEMENT}: no harm" in p.stdout


@pytest.mark.slow
def test_margins_and_sweep_fly_it(site, tmp_path):
    scenario = tmp_path / "case2_short.toml"
    scenario.write_text(CASE2_SHORT)
    p = cli(site, tmp_path, "margins", "--scenario", str(scenario), "--controllers", ELEMENT, "--json",
            str(tmp_path / "margins.json"))
    assert p.returncode == 0, p.stderr
    margins = json.loads((tmp_path / "margins.json").read_text())["margins"][ELEMENT]["case2_short"]
    assert margins["gain"] > 1.0 and margins["delay_s"] > 0.0
    out = tmp_path / "sweep"
    p = cli(site, tmp_path, "sweep", "--scenario", str(scenario), "--altitude-m", "3000:3000:1", "--speed-kmh",
            "95:95:1", "--controllers", f"baseline,{ELEMENT}", "--workers", "0", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert (pd.read_csv(out / "sweep.csv").status == "ok").all()


BAD = [
    (("run", "--scenario", "SCENARIO", "--controllers", f"baseline,{ELEMENT}"), "widht = 0.5",
     f"controllers.{ELEMENT}.widht = 0.5: unknown key; did you mean 'width'?"),
    (("run", "--scenario", "SCENARIO", "--controllers", "baseline,rbf_elemnt:RBFElement"), "",
     "= 'rbf_elemnt:RBFElement': cannot import module 'rbf_elemnt'"),
    (("evaluate", "--suite", "quick", "--controllers", "baseline,rbf", "--set", "rbf.centers=9"), "",
     "--set: rbf.centers = 9: allowed 2 to 7"),
    (("evaluate", "--suite", "quick", "--controllers", "baseline,rbf", "--set", "rbff.gamma=1.0"), "",
     "--set rbff.KEY: 'rbff' is not flown; did you mean 'rbf'?"),
]


@pytest.mark.parametrize("args, setting, message", BAD)
def test_a_bad_setting_or_name_is_the_one_line_error(site, tmp_path, args, setting, message):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(CASE2_SHORT.replace("centers = 3", setting))
    out = tmp_path / "out"
    p = cli(site, tmp_path, *[str(scenario) if a == "SCENARIO" else a for a in args], "--out", str(out))
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert len(p.stderr.strip().splitlines()) == 1 and message in p.stderr, p.stderr
    assert not out.exists()


class InterpretedChebyshev(element_class("acrc")):
    """The built-in Chebyshev element called from Python, as an element without a compiled kernel is."""

    KIND = KIND_PYTHON


@pytest.mark.slow
def test_the_interpreted_path_flies_the_compiled_element_s_numbers():
    from acrc_jsb.studies import runner, scenario

    name = f"{__name__}:InterpretedChebyshev"
    sc = scenario.with_duration(scenario.load("case2", controllers=["acrc", name]), 10.0)
    sc = runner.with_settings(sc, {name: sc.settings["acrc"]})
    dp = runner.design_point(sc)
    compiled, interpreted = (runner.fly(sc, c, dp=dp).timeseries for c in ("acrc", name))
    assert interpreted.u_ad_elevator_deg.abs().max() > 0.1
    pd.testing.assert_frame_equal(interpreted.drop(columns="adaptive_param_norm"),
                                  compiled.drop(columns="adaptive_param_norm"), check_exact=True)
    assert interpreted.adaptive_param_norm.to_numpy() == pytest.approx(compiled.adaptive_param_norm.to_numpy(), rel=1e-12)
