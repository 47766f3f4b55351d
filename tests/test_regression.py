"""The CI gate: case 1 and case 2 against committed reference metrics (tests/reference/).

Regenerate on purpose with `acrc-jsb regression --update`, and say why in the commit message.
"""
import pytest

from acrc_jsb.studies import regression


@pytest.mark.slow
@pytest.mark.parametrize("case", regression.CASES)
def test_altitude_error_metrics_match_the_reference(case):
    problems, table = regression.compare(case, regression.load_reference(case), regression.current_metrics(case))
    assert not problems, "\n".join(problems) + "\n\n" + table


def test_compare_flags_a_moved_metric_and_a_retrofit_that_loses():
    ref = {"controllers": {"baseline": {k: 2.0 for k in regression.KEYS}, "acrc": {k: 1.0 for k in regression.KEYS}}}
    cur = {"controllers": {"baseline": {k: 2.0 for k in regression.KEYS},
                           "acrc": {**{k: 1.0 for k in regression.KEYS}, "altitude_error_rms_m": 2.5}}}
    problems, table = regression.compare("caseX", ref, cur)
    assert any("acrc altitude_error_rms_m moved from 1.0000 to 2.5000" in p for p in problems)
    assert any("is not below the baseline's" in p for p in problems)
    assert "MOVED" in table
    same, _ = regression.compare("caseX", ref, ref)
    assert same == []
