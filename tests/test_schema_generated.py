"""Documents drawn from the declared schemas themselves (acrc_jsb.schema): every table a user can
write (scenario, suite, profile, the elements' settings). Valid draws load; draws with one value
broken (wrong type, out of range, not finite, unknown key) are refused with the project's one-line
error naming the file; nothing else is ever raised."""
import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acrc_jsb import schema as S
from acrc_jsb.control import element as EL
from acrc_jsb.errors import AcrcError
from acrc_jsb.sim import airframe
from acrc_jsb.studies import scenario, suite


def valid(f):
    """A strategy of values the field accepts."""
    if isinstance(f, S.Number):
        lo = -1e6 if f.lo is None else f.lo
        hi = 1e6 if f.hi is None else f.hi
        if f.integer:
            return st.integers(int(math.ceil(lo + (1 if f.above else 0))), int(math.floor(hi)))
        floats = st.floats(lo, hi, exclude_min=f.above, allow_nan=False, allow_infinity=False)
        return floats.filter(lambda v: not f.finest or v == 0 or abs(v) >= f.finest)   # finer: refused
    if isinstance(f, S.Boolean):
        return st.booleans()
    if isinstance(f, S.Text):
        if f.choices:
            return st.sampled_from(f.choices)
        if f.pattern:
            return st.from_regex(f.pattern, fullmatch=True).filter(
                lambda t: len(t) <= f.max_len and (f.pattern != S.ONE_LINE or t.isprintable()))
        return st.text(max_size=min(f.max_len, 20))
    if isinstance(f, S.ListOf):
        items = st.lists(valid(f.item), min_size=f.min_len, max_size=min(f.max_len, f.min_len + 3))
        if f.increasing:
            items = items.map(sorted).filter(lambda v: all(b > a for a, b in zip(v, v[1:])))
        if f.unique:
            items = items.filter(lambda v: len(set(map(repr, v))) == len(v))
        return items
    if isinstance(f, S.Table):
        return table(f)
    raise TypeError(f)


def table(t, keep=None):
    """A strategy of tables: required fields always, optional ones sometimes."""
    need = {k: valid(f) for k, f in t.fields.items() if f.required}
    optional = {k: valid(f) for k, f in t.fields.items() if not f.required and (keep is None or k in keep)}
    return st.fixed_dictionaries(need, optional=optional)


def invalid(f):
    """A strategy of values the field refuses."""
    wrong = {S.Number: [[1, 2, 3], {"a": 1}, "text", True], S.Text: [1.5, [1], True], S.Boolean: [1.5, "text", 0],
             S.ListOf: [{"a": 1}, "text", True, 1.5]}
    options = [st.sampled_from(wrong[type(f)])]
    if isinstance(f, S.Number):
        options.append(st.sampled_from([math.nan, math.inf, -math.inf]))
        if f.hi is not None:
            options.append(st.just(f.hi * 2 + 10))
        if f.lo is not None:
            options.append(st.just(f.lo - abs(f.lo) - 10))
        if f.finest and (f.lo is None or f.lo < f.finest / 2) and (f.hi is None or f.hi > f.finest / 2):
            options.append(st.just(f.finest / 2))          # finer than it resolves: acts as nothing
    if isinstance(f, S.Text) and f.choices:
        options.append(st.just("no-such-choice"))
    return st.one_of(*options)


def broken(t):
    """A valid table of ``t`` with one leaf broken, or an unknown key added."""
    leaves = [k for k, f in t.fields.items() if not isinstance(f, S.Table)]

    @st.composite
    def draw(d):
        doc = d(table(t))
        if leaves and d(st.booleans()):
            k = d(st.sampled_from(leaves))
            doc[k] = d(invalid(t.fields[k]))
        elif not t.open_keys:
            doc["zz_not_a_key"] = 1.0
        else:
            k = d(st.sampled_from(leaves)) if leaves else None
            if k is None:
                return doc
            doc[k] = d(invalid(t.fields[k]))
        return doc
    return draw()


PROFILE = airframe.find("bwb_uav").profile
# derandomized: the same documents every run (CI's verdict does not depend on a draw); more of them,
# and fresh ones, with ACRC_JSB_HYPOTHESIS_EXAMPLES=1500 ACRC_JSB_HYPOTHESIS_RANDOM=1
SETTINGS = dict(max_examples=int(os.environ.get("ACRC_JSB_HYPOTHESIS_EXAMPLES", 100)),
                derandomize=not os.environ.get("ACRC_JSB_HYPOTHESIS_RANDOM"), deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("name", ["acrc", "nn"])
@settings(**SETTINGS)
@given(data=st.data())
def test_element_settings_drawn_from_their_schema(name, data):
    schema = EL.schema_for(EL.element_class(name))
    profile = PROFILE
    doc = data.draw(table(schema))
    try:
        EL.settings(EL.element_class(name), "drawn.toml", f"controllers.{name}.", doc, profile, 120.0)
    except AcrcError as exc:           # consistent in each value, not together (an interval per input)
        assert str(exc).startswith("drawn.toml: ") and "\n" not in str(exc)
    bad = data.draw(broken(schema))
    with pytest.raises(AcrcError) as caught:
        EL.settings(EL.element_class(name), "drawn.toml", f"controllers.{name}.", bad, profile, 120.0)
    assert str(caught.value).startswith("drawn.toml: ") and "\n" not in str(caught.value)


@settings(**SETTINGS)
@given(data=st.data())
def test_profile_sections_drawn_from_their_schema(data):
    section = data.draw(st.sampled_from([k for k, f in airframe.PROFILE_SCHEMA.fields.items()
                                         if isinstance(f, S.Table) and not f.open_keys]))
    sub = airframe.PROFILE_SCHEMA.fields[section]
    good = {section: data.draw(table(sub))}
    airframe.PROFILE_SCHEMA.validate("drawn.toml", "", good, fill=False, cls=AcrcError)
    bad = {section: data.draw(broken(sub))}
    with pytest.raises(AcrcError) as caught:
        airframe.PROFILE_SCHEMA.validate("drawn.toml", "", bad, fill=False, cls=AcrcError)
    assert str(caught.value).startswith(f"drawn.toml: {section}.") and "\n" not in str(caught.value)


@settings(**SETTINGS)
@given(data=st.data())
def test_baseline_gains_drawn_from_their_schema(data):
    from acrc_jsb.control.baseline import GAIN_SCHEMA, BaselineGains

    good = data.draw(table(GAIN_SCHEMA))
    try:
        gains = BaselineGains().with_overrides(good, "drawn.toml", "controllers.baseline.gains.")
    except AcrcError as exc:          # valid each, not together: an integrator's gains with it switched off,
        assert ("switches off" in str(exc) or "whose gain" in str(exc)) and "\n" not in str(exc)   # or its gain 0
    else:
        assert all(getattr(gains, k) == v for k, v in good.items())
    bad = data.draw(broken(GAIN_SCHEMA))
    with pytest.raises(AcrcError) as caught:
        BaselineGains().with_overrides(bad, "drawn.toml", "controllers.baseline.gains.")
    assert str(caught.value).startswith("drawn.toml: controllers.baseline.gains.") and "\n" not in str(caught.value)


@settings(**SETTINGS)
@given(data=st.data())
def test_scenario_tables_drawn_from_their_schema(data):
    """A valid scenario with one of its tables redrawn from the schema: it loads, or is refused in
    one line naming the file (a drawn command may pass duration_s, a drawn rate may not divide)."""
    base = {"duration_s": 5.0, "initial": {"altitude_above_design_m": 0.0, "speed_factor_of_design": 1.0}}
    key = data.draw(st.sampled_from(["rates", "initial", "commands", "duration_s"]))
    f = scenario.TOP.fields[key]
    doc = dict(base)
    doc[key] = data.draw(valid(f) if data.draw(st.booleans()) else invalid(f) if not isinstance(f, S.Table)
                         else broken(f))
    try:
        scenario.from_document(doc, "drawn.toml")
    except AcrcError as exc:
        assert str(exc).startswith("drawn.toml") and "\n" not in str(exc)


@settings(**SETTINGS)
@given(data=st.data())
def test_suite_documents_drawn_from_their_schema(data):
    good = data.draw(table(suite.SUITE))
    suite.SUITE.validate("drawn.toml", "", good, cls=AcrcError)
    bad = data.draw(broken(suite.SUITE))
    with pytest.raises(AcrcError) as caught:
        suite.SUITE.validate("drawn.toml", "", bad, cls=AcrcError)
    assert str(caught.value).startswith("drawn.toml: ") and "\n" not in str(caught.value)
