"""The Python API (acrc_jsb.api) as docs/api.md shows it: its python blocks run as written, in order."""
import json
import re
from pathlib import Path

import pandas as pd
import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def python_blocks(text):
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


@pytest.mark.slow
def test_the_documented_examples_run_as_written(tmp_path, monkeypatch, capsys):
    blocks = python_blocks(DOC.read_text(encoding="utf-8"))
    assert len(blocks) >= 4
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for k, block in enumerate(blocks):
        exec(compile(block, f"{DOC.name}, python block {k + 1}", "exec"), namespace)
    printed = capsys.readouterr().out
    result = namespace["result"]
    assert [r.controller for r in result.runs] == ["baseline", "acrc"]
    assert all(isinstance(ts, pd.DataFrame) for ts in result.timeseries.values())
    assert result.timeseries["acrc"]["time_s"].iloc[-1] == pytest.approx(20.0)
    written = json.loads((tmp_path / "runs" / "case2_order5" / "metrics.json").read_text())
    assert written["controllers"]["acrc"]["altitude_error_rms_m"] == pytest.approx(
        result.metrics["acrc"]["altitude_error_rms_m"])
    assert result.metrics["acrc"]["adaptive_parameters"] == 2 * (1 + 2 * 5)     # order 5 reached the flight
    assert "api.Flight settings: acrc.ordr = 5: unknown key; did you mean 'order'?" in printed


def test_settings_of_a_controller_that_is_not_known_are_refused():
    from acrc_jsb import api
    from acrc_jsb.errors import AcrcError

    with pytest.raises(AcrcError, match=r"settings: controller = 'acrcc': unknown controller; did you mean 'acrc'"):
        api.Flight("case2", settings={"acrcc": {"order": 5}})
    with pytest.raises(AcrcError, match=r"baseline.gain = .*unknown key; did you mean 'gains'"):
        api.Flight("case2", settings={"baseline": {"gain": {"k_theta": 3.0}}})
